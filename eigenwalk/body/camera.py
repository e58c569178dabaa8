"""A pinhole camera: intrinsics K, extrinsics R, t, image size; JSON on disk."""

from __future__ import annotations

import os
import reprlib
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from .. import _json
from .._files import write_text_atomically
from .._numbers import whole
from ..errors import InputError, ParseError

__all__ = ["Camera", "CAMERA_FORMAT", "CAMERA_FORMAT_VERSION"]

CAMERA_FORMAT = "eigenwalk-camera"
CAMERA_FORMAT_VERSION = 1


def check_size(size: Sequence[int], what: str = "size") -> tuple[int, int]:
    """``size`` as (width, height) in whole pixels, each from 1 to 2^31 - 1, or an
    InputError naming ``what``."""
    try:
        width, height = (whole(v) for v in size)
    except (TypeError, ValueError):
        raise InputError(f"{what} must be (width, height) in pixels, got {size!r}") from None
    # (OpenCV's images index pixels with 32-bit integers)
    if width is None or height is None or not (1 <= width < 2**31 and 1 <= height < 2**31):
        raise InputError(f"{what} must be two whole numbers from 1 to {2**31 - 1} (width, "
                         f"height), got {reprlib.repr(size)}")
    return width, height


class Camera:
    """Pinhole camera mapping world points to pixels.

    A world point ``X`` (metres, the skeleton's axes, y up for CMU) has camera coordinates
    ``x = R X + t`` (x right, y down, z forward: OpenCV's convention) and pixel
    ``K x / x_z``. Pixel (0, 0) is the centre of the top-left pixel; x grows to the right
    and y downwards.

    Parameters
    ----------
    K : array_like, shape (3, 3)
        Intrinsics, upper triangular with positive focal lengths (pixels) and
        ``K[2, 2] = 1``.
    R : array_like, shape (3, 3)
        World-to-camera rotation (orthonormal, determinant +1).
    t : array_like, shape (3,)
        World-to-camera translation in metres.
    size : (int, int)
        Image (width, height) in pixels.

    Examples
    --------
    >>> cam = Camera.look_at(eye=(0, 1, 5), target=(0, 1, 0), size=(640, 480), focal=800)
    >>> cam.project([0.0, 1.0, 0.0]), float(cam.depth([0.0, 1.0, 0.0]))
    (array([319.5, 239.5]), 5.0)
    """

    def __init__(self, K: np.ndarray, R: np.ndarray, t: np.ndarray,
                 size: Sequence[int] = (640, 480)) -> None:
        K = np.array(K, dtype=np.float64)
        R = np.array(R, dtype=np.float64)
        t = np.array(t, dtype=np.float64).reshape(-1)
        if K.shape != (3, 3) or not np.all(np.isfinite(K)):
            raise InputError(f"K must be a finite 3x3 matrix, got {K.tolist()}")
        if K[1, 0] != 0 or K[2, 0] != 0 or K[2, 1] != 0 or K[2, 2] != 1:
            raise InputError(f"K must be upper triangular with K[2, 2] = 1, got {K.tolist()}")
        if K[0, 0] <= 0 or K[1, 1] <= 0:
            raise InputError(f"K must have positive focal lengths, got fx={K[0, 0]}, "
                             f"fy={K[1, 1]}")
        if R.shape != (3, 3) or not np.all(np.isfinite(R)):
            raise InputError(f"R must be a finite 3x3 matrix, got {R.tolist()}")
        off = float(np.max(np.abs(R @ R.T - np.eye(3))))
        if off > 1e-6 or np.linalg.det(R) < 0:
            # say which: rounded entries (a calibration file's 4 decimals) or a mirror
            why = (f"R R^T differs from the identity by up to {off:.2g} (more than 1e-6: "
                   "write R with more digits)" if off > 1e-6 else
                   "its determinant is -1, a reflection (another handedness: negate a "
                   "row)")
            raise InputError(f"R must be a rotation (orthonormal, determinant +1): {why}; "
                             f"got {R.tolist()}")
        if t.shape != (3,) or not np.all(np.isfinite(t)):
            raise InputError(f"t must be a finite 3-vector, got {t.tolist()}")
        for array in (K, R, t):
            array.setflags(write=False)
        self.K, self.R, self.t = K, R, t
        self.size = check_size(size)
        K_inv = np.linalg.inv(K)
        K_inv.setflags(write=False)
        self.K_inv = K_inv

    # -- construction ------------------------------------------------------------------
    @classmethod
    def look_at(cls, eye: Sequence[float], target: Sequence[float],
                up: Sequence[float] = (0.0, 1.0, 0.0), size: Sequence[int] = (640, 480),
                focal: float | None = None) -> "Camera":
        """A camera at ``eye`` looking at ``target`` with ``up`` pointing up in the image.

        Parameters
        ----------
        eye, target : array_like, shape (3,)
            World positions in metres.
        up : array_like, shape (3,)
            World direction that appears vertical (upwards) in the image.
        size : (int, int)
            Image (width, height) in pixels.
        focal : float, optional
            Focal length in pixels (square pixels, no skew); default 1.25 x width (a
            horizontal field of view of about 44 degrees). The principal point is the
            image centre, ((width - 1) / 2, (height - 1) / 2).
        """
        width, height = check_size(size)
        eye = np.asarray(eye, dtype=np.float64)
        target = np.asarray(target, dtype=np.float64)
        up = np.asarray(up, dtype=np.float64)
        forward = target - eye
        if np.linalg.norm(forward) == 0:
            raise InputError(f"eye and target must differ, both are {eye.tolist()}")
        forward /= np.linalg.norm(forward)
        right = np.cross(forward, up)
        if np.linalg.norm(right) < 1e-9 * max(np.linalg.norm(up), 1e-300):
            raise InputError(f"up {up.tolist()} must not be parallel to the viewing "
                             f"direction {forward.tolist()}")
        right /= np.linalg.norm(right)
        down = np.cross(forward, right)
        R = np.stack([right, down, forward])
        f = 1.25 * width if focal is None else float(focal)
        if not np.isfinite(f) or f <= 0:
            raise InputError(f"focal must be a positive length in pixels, got {focal!r}")
        K = np.array([[f, 0.0, (width - 1) / 2.0], [0.0, f, (height - 1) / 2.0],
                      [0.0, 0.0, 1.0]])
        return cls(K, R, -R @ eye, (width, height))

    # -- geometry ----------------------------------------------------------------------
    @property
    def width(self) -> int:
        return self.size[0]

    @property
    def height(self) -> int:
        return self.size[1]

    @property
    def center(self) -> np.ndarray:
        """Camera centre in world coordinates (metres), ``-R^T t``."""
        return -self.R.T @ self.t

    @property
    def focal(self) -> float:
        """Mean focal length in pixels, ``(fx + fy) / 2``."""
        return 0.5 * float(self.K[0, 0] + self.K[1, 1])

    def where_is(self, point: np.ndarray) -> str:
        """Where a world point (3,) lands, for messages about a body out of view: its
        pixel (or "behind the camera"), its depth and the image size, followed by the
        conventions a camera or pose in the wrong one breaks."""
        depth = float(self.depth(point))
        where = (f"at pixel ({', '.join(f'{v:.0f}' for v in self.project(point))})"
                 if depth > 0 else "behind the camera")
        return (f"{where}, {depth:.2f} m deep, the image {self.size[0]}x{self.size[1]}. "
                f"The camera must map world to camera coordinates (x_cam = R x + t, t in "
                f"metres) and the translation be in metres")

    def to_camera(self, points: np.ndarray) -> np.ndarray:
        """Camera coordinates ``R X + t`` of world points (..., 3) -> (..., 3), metres."""
        points = np.asarray(points, dtype=np.float64)
        if points.shape[-1:] != (3,):
            raise InputError(f"points must have a last axis of length 3, got {points.shape}")
        return points @ self.R.T + self.t

    def depth(self, points: np.ndarray) -> np.ndarray:
        """Depth along the optical axis (camera z) of world points (..., 3) -> (...)."""
        points = np.asarray(points, dtype=np.float64)
        if points.shape[-1:] != (3,):
            raise InputError(f"points must have a last axis of length 3, got {points.shape}")
        return points @ self.R[2] + self.t[2]

    def project(self, points: np.ndarray) -> np.ndarray:
        """Pixel coordinates of world points.

        Parameters
        ----------
        points : array_like, shape (..., 3)
            World coordinates in metres.

        Returns
        -------
        ndarray, shape (..., 2)
            (x, y) pixels, x right, y down, pixel centres at integers. Points at or
            behind the camera (:meth:`depth` <= 0) give meaningless (possibly infinite)
            values: check the depth where that can happen.
        """
        x = self.to_camera(points)
        uvw = x @ self.K.T
        with np.errstate(divide="ignore", invalid="ignore"):
            return uvw[..., :2] / uvw[..., 2:3]

    # -- disk --------------------------------------------------------------------------
    def to_dict(self) -> dict:
        """A JSON-ready dictionary (see :meth:`save`)."""
        return {"format": CAMERA_FORMAT, "format_version": CAMERA_FORMAT_VERSION,
                "K": self.K.tolist(), "R": self.R.tolist(), "t": self.t.tolist(),
                "size": list(self.size)}

    #: The fields of a camera's JSON object.
    _FIELDS = ("format", "format_version", "K", "R", "t", "size")

    @classmethod
    def from_dict(cls, data: dict, source: str | None = None) -> "Camera":
        """The camera a :meth:`to_dict` dictionary describes; errors name the field."""
        def fail(message: str) -> ParseError:
            return ParseError(message, path=source)

        if not isinstance(data, dict):
            raise fail(f"a camera must be a JSON object, got {type(data).__name__}")
        if data.get("format", CAMERA_FORMAT) != CAMERA_FORMAT:
            raise fail(f"format is {data.get('format')!r}, expected {CAMERA_FORMAT!r}")
        _json.check_version(data, CAMERA_FORMAT_VERSION, source, optional=True)
        _json.check_fields(data, cls._FIELDS, "camera", source,
                           f"a camera holds {', '.join(cls._FIELDS)} only (a pinhole: no "
                           f"lens distortion)", required=("K", "R", "t", "size"))
        arrays = {}
        for key, shape in (("K", (3, 3)), ("R", (3, 3)), ("t", (3,)), ("size", (2,))):
            value = _json.number_array(data[key], f"field {key!r}", source)
            if value.shape != shape:
                raise fail(f"field {key!r} must have shape {shape}, got {value.shape}")
            arrays[key] = value
        try:
            return cls(arrays["K"], arrays["R"], arrays["t"], tuple(data["size"]))
        except InputError as error:
            raise fail(str(error)) from None

    def save(self, path: str | os.PathLike) -> None:
        """Write the camera as JSON (format ``eigenwalk-camera``, version 1)."""
        write_text_atomically(path, _json.dumps(self.to_dict(), indent=2) + "\n")

    @classmethod
    def load(cls, path: str | os.PathLike) -> "Camera":
        """Read a camera written by :meth:`save`; a missing or bad field is a ParseError."""
        path = Path(path)
        data = _json.read(path, "camera file")
        return cls.from_dict(data, source=str(path))

    def __repr__(self) -> str:
        c = self.center
        return (f"Camera({self.width}x{self.height}, focal {self.focal:.0f} px, centre "
                f"({c[0]:.2f}, {c[1]:.2f}, {c[2]:.2f}) m)")
