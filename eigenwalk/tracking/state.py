"""State layouts of the trackers: which columns of a particle hold what.

The cyclic tracker's state is the paper's phi = (c [q], psi, rho, tau [3], theta [3]):
eigencurve coefficients, phase in [0, T) prior samples, speed in prior samples per video
frame, root translation in metres and root rotation (AMC rx, ry, rz) in radians. The
random-walk baseline's state is (angles [19], tau [3], theta [3]).

Layouts are small frozen objects with named slices so that code reads ``x[:, L.phase]``
instead of a bare column number.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._numbers import whole
from ..body.rotations import euler_matrix as euler_xyz_matrix  # AMC root order: Rz Ry Rx
from ..errors import InputError

__all__ = ["CyclicLayout", "RandomWalkLayout", "euler_xyz_matrix", "N_BODY_ANGLES"]

#: Number of body joint angles (``eigenwalk.io.CMU_BODY_ANGLES``).
N_BODY_ANGLES = 19


@dataclass(frozen=True)
class CyclicLayout:
    """Columns of the cyclic tracker's state phi = (c, psi, rho, tau, theta).

    Parameters
    ----------
    n_components : int
        Number q of eigencurve coefficients, >= 0.

    Examples
    --------
    >>> layout = CyclicLayout(5)
    >>> layout.dim, layout.phase, layout.translation
    (13, 5, slice(7, 10, None))
    """

    n_components: int

    def __post_init__(self) -> None:
        if whole(self.n_components) is None or self.n_components < 0:
            raise InputError(f"n_components must be an integer >= 0, got {self.n_components!r}")

    @property
    def coeffs(self) -> slice:
        """Eigencurve coefficients c, (q,) columns."""
        return slice(0, self.n_components)

    @property
    def phase(self) -> int:
        """Phase psi in prior samples, [0, T)."""
        return self.n_components

    @property
    def speed(self) -> int:
        """Speed rho in prior samples per video frame."""
        return self.n_components + 1

    @property
    def translation(self) -> slice:
        """Root translation tau in metres, 3 columns."""
        return slice(self.n_components + 2, self.n_components + 5)

    @property
    def rotation(self) -> slice:
        """Root rotation theta (AMC rx, ry, rz) in radians, 3 columns."""
        return slice(self.n_components + 5, self.n_components + 8)

    @property
    def dim(self) -> int:
        """State dimension q + 8."""
        return self.n_components + 8

    def pack(self, coeffs, phase, speed, translation, rotation) -> np.ndarray:
        """Stack the parts into states.

        Parameters
        ----------
        coeffs : array_like, shape (..., q)
        phase, speed : array_like, shape (...)
        translation, rotation : array_like, shape (..., 3)

        Returns
        -------
        ndarray, shape (..., q + 8)
        """
        coeffs = np.asarray(coeffs, dtype=np.float64)
        if coeffs.shape[-1:] != (self.n_components,):
            raise InputError(f"coeffs must end in ({self.n_components},), got {coeffs.shape}")
        lead = coeffs.shape[:-1]
        parts = [coeffs,
                 np.broadcast_to(np.asarray(phase, dtype=np.float64), lead)[..., None],
                 np.broadcast_to(np.asarray(speed, dtype=np.float64), lead)[..., None],
                 np.broadcast_to(np.asarray(translation, dtype=np.float64), lead + (3,)),
                 np.broadcast_to(np.asarray(rotation, dtype=np.float64), lead + (3,))]
        return np.concatenate(parts, axis=-1)

    def names(self) -> list[str]:
        """Column names, e.g. ``c0 ... c4 phase speed tx ty tz rx ry rz``."""
        return ([f"c{k}" for k in range(self.n_components)] + ["phase", "speed"]
                + ["tx", "ty", "tz", "rx", "ry", "rz"])


@dataclass(frozen=True)
class RandomWalkLayout:
    """Columns of the random-walk baseline's state (angles [19], tau [3], theta [3])."""

    @property
    def angles(self) -> slice:
        """The 19 body angles in ``CMU_BODY_ANGLES`` order, radians."""
        return slice(0, N_BODY_ANGLES)

    @property
    def translation(self) -> slice:
        """Root translation in metres."""
        return slice(N_BODY_ANGLES, N_BODY_ANGLES + 3)

    @property
    def rotation(self) -> slice:
        """Root rotation (AMC rx, ry, rz) in radians."""
        return slice(N_BODY_ANGLES + 3, N_BODY_ANGLES + 6)

    @property
    def dim(self) -> int:
        """State dimension 25."""
        return N_BODY_ANGLES + 6

    def pack(self, angles, translation, rotation) -> np.ndarray:
        """Stack (..., 19) angles, (..., 3) translation and rotation into (..., 25) states."""
        angles = np.asarray(angles, dtype=np.float64)
        if angles.shape[-1:] != (N_BODY_ANGLES,):
            raise InputError(f"angles must end in ({N_BODY_ANGLES},), got {angles.shape}")
        lead = angles.shape[:-1]
        return np.concatenate(
            [angles, np.broadcast_to(np.asarray(translation, dtype=np.float64), lead + (3,)),
             np.broadcast_to(np.asarray(rotation, dtype=np.float64), lead + (3,))], axis=-1)

    def names(self) -> list[str]:
        """Column names: ``a0 ... a18 tx ty tz rx ry rz``."""
        return [f"a{k}" for k in range(N_BODY_ANGLES)] + ["tx", "ty", "tz", "rx", "ry", "rz"]
