"""Points spread uniformly over the lateral surface of each limb, with outward normals."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._random import as_generator
from ..errors import InputError

__all__ = ["SurfaceSamples", "sample_cone_surface", "cone_normals"]


@dataclass(frozen=True, eq=False)
class SurfaceSamples:
    """Fixed surface points of every limb, in limb coordinates.

    Attributes
    ----------
    points : ndarray, shape (L, n, 3)
        Metres, limb frame (axis +z from 0 to the limb length).
    normals : ndarray, shape (L, n, 3)
        Outward unit normals of the lateral surface at ``points``, limb frame.
    heights : ndarray, shape (L, n)
        ``points[..., 2]`` divided by the limb length (0 proximal, 1 distal).
    angles : ndarray, shape (L, n)
        Angle around the limb axis in radians, in [-pi, pi), from local +x towards +y.
    """

    points: np.ndarray
    normals: np.ndarray
    heights: np.ndarray
    angles: np.ndarray

    @property
    def n_limbs(self) -> int:
        return self.points.shape[0]

    @property
    def n_per_limb(self) -> int:
        return self.points.shape[1]


def cone_normals(angle: np.ndarray, r0: np.ndarray, r1: np.ndarray,
                 length: np.ndarray) -> np.ndarray:
    """Outward unit normals of a truncated cone's lateral surface.

    Parameters
    ----------
    angle : ndarray, shape (...)
        Angle around the axis (radians).
    r0, r1, length : ndarray, broadcastable to ``angle``
        Proximal and distal radius and length (metres).

    Returns
    -------
    ndarray, shape (..., 3)
        ``(cos a, sin a, -k) / sqrt(1 + k^2)`` with slope ``k = (r1 - r0) / length``.
    """
    k = (np.asarray(r1) - np.asarray(r0)) / np.asarray(length)
    scale = 1.0 / np.sqrt(1.0 + k * k)
    return np.stack(np.broadcast_arrays(np.cos(angle) * scale, np.sin(angle) * scale,
                                        -k * scale), axis=-1)


def sample_cone_surface(n: int, r0: np.ndarray, r1: np.ndarray, length: np.ndarray,
                        rng: np.random.Generator | int | None = None) -> SurfaceSamples:
    """Points uniform in area on the lateral surfaces of truncated cones.

    The area element of a cone of radius ``r(z) = r0 + k z`` is proportional to ``r(z)``,
    so heights are drawn by inverting the cumulative area ``r0 z + k z^2 / 2`` and the
    angle around the axis uniformly.

    Parameters
    ----------
    n : int
        Points per limb, >= 1.
    r0, r1, length : array_like, shape (L,)
        Proximal radius, distal radius and length of each limb (metres, > 0).
    rng : numpy.random.Generator, int or None
        Random source; the same seed gives the same pattern.

    Returns
    -------
    SurfaceSamples
    """
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
        raise InputError(f"n_per_limb must be an integer >= 1, got {n!r}")
    r0, r1, length = (np.atleast_1d(np.asarray(v, dtype=np.float64)) for v in (r0, r1, length))
    if np.any(r0 <= 0) or np.any(r1 <= 0) or np.any(length <= 0):
        raise InputError("radii and lengths must be positive")
    rng = as_generator(rng)
    u = rng.random((len(length), n))
    angle = rng.uniform(-np.pi, np.pi, size=(len(length), n))
    k = ((r1 - r0) / length)[:, None]
    a0 = r0[:, None]
    # Solve k z^2 / 2 + r0 z = u A for z, A the whole area / (2 pi); the form below is
    # the stable root, valid for k = 0 too.
    total = a0 * length[:, None] + 0.5 * k * length[:, None] ** 2
    c = u * total
    z = 2.0 * c / (a0 + np.sqrt(a0 * a0 + 2.0 * k * c))
    radius = a0 + k * z
    points = np.stack([radius * np.cos(angle), radius * np.sin(angle), z], axis=-1)
    normals = cone_normals(angle, r0[:, None], r1[:, None], length[:, None])
    return SurfaceSamples(points=points, normals=normals, heights=z / length[:, None],
                          angles=angle)
