"""Rotation matrices from Euler angles, batched over any leading shape.

Acclaim (ASF/AMC) rotations are about fixed axes applied one after the other: the order
``"XYZ"`` rotates about x first, then y, then z, so that for column vectors the matrix is
``Rz @ Ry @ Rx``. Every function here follows that reading of an order string.
"""

from __future__ import annotations

import numpy as np

from ..errors import InputError

__all__ = ["axis_rotation", "euler_matrix", "check_order", "cos_sin", "xyz_angles"]

_AXES = {"X": 0, "Y": 1, "Z": 2}


def cos_sin(angle: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Cosine and sine of ``angle`` (radians) from one tangent of the half angle.

    numpy's float64 ``tan`` is vectorised with SIMD where ``cos`` and ``sin`` are not (a
    tenfold difference on large batches); the half-angle formulas are exact to a few ulp.

    Parameters
    ----------
    angle : array_like
        Angles in radians, any shape.

    Returns
    -------
    cos, sin : ndarray
        Both of the shape of ``angle``.
    """
    # in-place steps: on cache-sized batches allocation costs more than the arithmetic
    angle = np.asarray(angle, dtype=np.float64)
    t = np.multiply(angle.reshape(-1), 0.5)       # a 1-d array even for a scalar
    np.tan(t, out=t)
    # h = 2 / (1 + t^2): cos = h - 1 and sin = h t
    h = np.multiply(t, t)
    h += 1.0
    np.divide(2.0, h, out=h)
    t *= h
    h -= 1.0
    return h.reshape(angle.shape), t.reshape(angle.shape)


def check_order(order: str, what: str = "order") -> str:
    """Return ``order`` upper-cased after checking it is a permutation of ``"XYZ"``.

    Parameters
    ----------
    order : str
        Rotation order such as ``"xyz"`` or ``"ZYX"``.
    what : str
        Name of the field, for the error message.
    """
    upper = str(order).upper()
    if sorted(upper) != ["X", "Y", "Z"]:
        raise InputError(f"{what} must be a permutation of 'XYZ', got {order!r}")
    return upper


def axis_rotation(axis: int, angle: np.ndarray) -> np.ndarray:
    """Rotation matrices about one coordinate axis.

    Parameters
    ----------
    axis : {0, 1, 2}
        x, y or z.
    angle : array_like, shape (...)
        Angles in radians (right-handed: positive turns y towards z about x, z towards x
        about y, x towards y about z).

    Returns
    -------
    ndarray, shape (..., 3, 3)
    """
    angle = np.asarray(angle, dtype=np.float64)
    c, s = cos_sin(angle)
    out = np.zeros(angle.shape + (3, 3))
    i, j = [(1, 2), (2, 0), (0, 1)][axis]
    out[..., axis, axis] = 1.0
    out[..., i, i] = c
    out[..., j, j] = c
    out[..., i, j] = -s
    out[..., j, i] = s
    return out


def euler_matrix(angles: np.ndarray, order: str = "XYZ") -> np.ndarray:
    """Rotation matrix of Euler angles about fixed axes, applied in ``order``.

    Parameters
    ----------
    angles : array_like, shape (..., 3)
        Angles in radians about x, y and z (always in that column order, whatever the
        order of application).
    order : str
        Order of application, a permutation of ``"XYZ"``; ``"XYZ"`` gives
        ``Rz(z) @ Ry(y) @ Rx(x)``.

    Returns
    -------
    ndarray, shape (..., 3, 3)

    Examples
    --------
    >>> R = euler_matrix([0.0, 0.0, np.pi / 2])
    >>> np.round(R @ [1.0, 0.0, 0.0], 12) + 0.0
    array([0., 1., 0.])
    """
    angles = np.asarray(angles, dtype=np.float64)
    if angles.shape[-1:] != (3,):
        raise InputError(f"Euler angles must have a last axis of length 3, got {angles.shape}")
    order = check_order(order)
    if order == "XYZ":
        return _rz_ry_rx(angles)
    first, second, third = (_AXES[a] for a in order)
    return (axis_rotation(third, angles[..., third])
            @ axis_rotation(second, angles[..., second])
            @ axis_rotation(first, angles[..., first]))


def _rz_ry_rx(angles: np.ndarray) -> np.ndarray:
    """Closed form of ``Rz @ Ry @ Rx`` (the order of every CMU joint), without matmuls."""
    c, s = cos_sin(angles)
    cx, cy, cz = np.moveaxis(c, -1, 0)
    sx, sy, sz = np.moveaxis(s, -1, 0)
    out = np.empty(angles.shape[:-1] + (3, 3))
    out[..., 0, 0] = cz * cy
    out[..., 0, 1] = cz * sy * sx - sz * cx
    out[..., 0, 2] = cz * sy * cx + sz * sx
    out[..., 1, 0] = sz * cy
    out[..., 1, 1] = sz * sy * sx + cz * cx
    out[..., 1, 2] = sz * sy * cx - cz * sx
    out[..., 2, 0] = -sy
    out[..., 2, 1] = cy * sx
    out[..., 2, 2] = cy * cx
    return out


def xyz_angles(matrix: np.ndarray, near: np.ndarray | None = None) -> np.ndarray:
    """Euler angles of the order ``"XYZ"`` of rotation matrices: the inverse of
    ``euler_matrix(angles, "XYZ")``.

    Parameters
    ----------
    matrix : array_like, shape (..., 3, 3)
        Rotation matrices ``Rz @ Ry @ Rx``.
    near : array_like, shape (..., 3), optional
        Reference angles: of the angle triples of each rotation, the one nearest these is
        returned (so that a sequence of nearby rotations gets continuous angles).

    Returns
    -------
    ndarray, shape (..., 3)
        Angles about x, y and z in radians. Without ``near``: the y angle in
        [-pi/2, pi/2], the others in [-pi, pi] (at y = +-pi/2, gimbal lock, only x - z or
        x + z is defined and z = 0 is returned). With ``near``: the triple among
        (x, y, z) and (x + pi, pi - y, z + pi), each angle shifted by a multiple of 2 pi,
        closest to ``near`` in Euclidean distance.
    """
    R = np.asarray(matrix, dtype=np.float64)
    if R.shape[-2:] != (3, 3):
        raise InputError(f"rotation matrices must have shape (..., 3, 3), got {R.shape}")
    # Rz Ry Rx has -sin(y) at (2, 0), cos(y) sin(x) and cos(y) cos(x) at (2, 1) and
    # (2, 2), sin(z) cos(y) and cos(z) cos(y) at (1, 0) and (0, 0); arctan2 keeps y
    # accurate near the lock, where arcsin(-R[2, 0]) loses half the digits
    cos_y = np.hypot(R[..., 2, 1], R[..., 2, 2])
    y = np.arctan2(-R[..., 2, 0], cos_y)
    x = np.arctan2(R[..., 2, 1], R[..., 2, 2])
    z = np.arctan2(R[..., 1, 0], R[..., 0, 0])
    # At the lock the (2, 1), (2, 2), (1, 0) and (0, 0) entries vanish; with z = 0 row 0
    # holds sin(y) sin(x) and sin(y) cos(x) at (0, 1) and (0, 2).
    locked = cos_y < 1e-9
    if np.any(locked):
        sign = np.sign(-R[..., 2, 0])
        x = np.where(locked, np.arctan2(sign * R[..., 0, 1], sign * R[..., 0, 2]), x)
        z = np.where(locked, 0.0, z)
    angles = np.stack([x, y, z], axis=-1)
    if near is None:
        return angles
    near = np.broadcast_to(np.asarray(near, dtype=np.float64), angles.shape)
    other = np.stack([x + np.pi, np.pi - y, z + np.pi], axis=-1)
    candidates = [near + np.mod(c - near + np.pi, 2 * np.pi) - np.pi for c in (angles, other)]
    closer = (np.sum((candidates[1] - near) ** 2, axis=-1)
              < np.sum((candidates[0] - near) ** 2, axis=-1))
    return np.where(closer[..., None], candidates[1], candidates[0])
