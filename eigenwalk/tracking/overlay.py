"""Drawing the tracked body on the video: projected limb outlines of the posterior mean."""

from __future__ import annotations

from os import PathLike
from pathlib import Path

import numpy as np

from ..errors import InputError

__all__ = ["limb_outlines", "draw_overlay", "write_video", "read_video"]


def limb_outlines(transforms: np.ndarray, lengths: np.ndarray, radii: np.ndarray,
                  camera) -> np.ndarray:
    """Image quadrilaterals of the limbs' silhouettes (side lines of each cone).

    Parameters
    ----------
    transforms : ndarray, shape (L, 4, 4)
        Limb-to-world transforms.
    lengths : ndarray, shape (L,)
        Metres.
    radii : ndarray, shape (L, 2)
        Proximal and distal radii, metres.
    camera : eigenwalk.body.Camera

    Returns
    -------
    ndarray, shape (L, 4, 2)
        Pixel corners: proximal +, distal +, distal -, proximal - (offset across the axis
        and the viewing ray by the radius).
    """
    axis = transforms[:, :3, 2]
    start = transforms[:, :3, 3]
    end = start + axis * lengths[:, None]
    view = 0.5 * (start + end) - np.asarray(camera.center)
    side = np.cross(axis, view)
    norm = np.linalg.norm(side, axis=1, keepdims=True)
    side = np.where(norm > 0, side / np.where(norm > 0, norm, 1.0), 0.0)
    corners = np.stack([start + radii[:, :1] * side, end + radii[:, 1:] * side,
                        end - radii[:, 1:] * side, start - radii[:, :1] * side], axis=1)
    return np.asarray(camera.project(corners))


def draw_overlay(frames: np.ndarray, transforms: np.ndarray, lengths: np.ndarray,
                 radii: np.ndarray, camera, colour=(0, 255, 0)) -> np.ndarray:
    """Grey frames turned to BGR with every limb's outline drawn.

    Parameters
    ----------
    frames : ndarray, shape (T, H, W), uint8
    transforms : ndarray, shape (T, L, 4, 4)
        Limb transforms of the state to draw (e.g. the posterior mean) per frame.
    lengths, radii : ndarray
        As :func:`limb_outlines`.
    camera : eigenwalk.body.Camera
    colour : tuple of 3 ints
        BGR line colour.

    Returns
    -------
    ndarray, shape (T, H, W, 3), uint8
    """
    import cv2

    frames = np.asarray(frames)
    if frames.ndim != 3 or len(transforms) != len(frames):
        raise InputError(f"frames must be (T, H, W) with one transform set per frame, got "
                         f"{frames.shape} and {np.shape(transforms)}")
    out = np.empty(frames.shape + (3,), dtype=np.uint8)
    for index, (frame, pose) in enumerate(zip(frames, transforms)):
        image = cv2.cvtColor(np.clip(frame, 0, 255).astype(np.uint8), cv2.COLOR_GRAY2BGR)
        quads = limb_outlines(pose, lengths, radii, camera)
        finite = np.isfinite(quads).all(axis=(1, 2)) & (np.abs(quads) < 1e5).all(axis=(1, 2))
        polygons = [np.round(q).astype(np.int32) for q in quads[finite]]
        cv2.polylines(image, polygons, isClosed=True, color=colour, thickness=1,
                      lineType=cv2.LINE_AA)
        out[index] = image
    return out


def write_video(path: str | PathLike, frames: np.ndarray, fps: float = 30.0) -> Path:
    """Write (T, H, W, 3) BGR or (T, H, W) grey uint8 frames as a Motion-JPEG AVI.

    Parameters
    ----------
    path : str or path-like
    frames : ndarray
    fps : float
        Frames per second, > 0.

    Returns
    -------
    pathlib.Path
    """
    import cv2

    frames = np.asarray(frames)
    if frames.ndim == 3:
        frames = np.repeat(frames[..., None], 3, axis=-1)
    if frames.ndim != 4 or frames.shape[-1] != 3 or frames.dtype != np.uint8:
        raise InputError(f"frames must be (T, H, W[, 3]) uint8, got {frames.shape} "
                         f"{frames.dtype}")
    if not fps > 0:
        raise InputError(f"fps must be > 0, got {fps!r}")
    path = Path(path)
    height, width = frames.shape[1:3]
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"MJPG"), float(fps),
                             (width, height))
    if not writer.isOpened():
        raise InputError(f"cannot open {path} for writing a video")
    try:
        for frame in frames:
            writer.write(frame)
    finally:
        writer.release()
    return path


def read_video(path: str | PathLike) -> tuple[np.ndarray, float | None]:
    """Read a video (any format OpenCV reads) or a ``.npy`` / ``.npz`` array as grey frames.

    Parameters
    ----------
    path : str or path-like
        A video file, a ``.npy`` array of shape (T, H, W), or a ``.npz`` holding such an
        array under ``frames``.

    Returns
    -------
    frames : ndarray, shape (T, H, W), uint8
        Colour frames are converted to grey (OpenCV's BGR-to-grey weights).
    fps : float or None
        The file's frame rate when it records one.
    """
    import cv2

    path = Path(path)
    if not path.is_file():
        raise InputError(f"video file not found: {path}")
    if path.suffix in (".npy", ".npz"):
        loaded = np.load(path, allow_pickle=False)
        if path.suffix == ".npz":
            with loaded:
                if "frames" not in loaded.files:
                    raise InputError(f"{path} has no array named 'frames' (it has "
                                     f"{loaded.files})")
                frames = np.asarray(loaded["frames"])
        else:
            frames = np.asarray(loaded)
        fps = None
    else:
        capture = cv2.VideoCapture(str(path))
        if not capture.isOpened():
            raise InputError(f"cannot read {path} as a video")
        images = []
        while True:
            ok, image = capture.read()
            if not ok:
                break
            images.append(cv2.cvtColor(image, cv2.COLOR_BGR2GRAY) if image.ndim == 3
                          else image)
        fps = capture.get(cv2.CAP_PROP_FPS) or None
        capture.release()
        if not images:
            raise InputError(f"{path} holds no frames")
        frames = np.stack(images)
    if frames.ndim == 4 and frames.shape[-1] == 3:
        frames = np.stack([cv2.cvtColor(f, cv2.COLOR_BGR2GRAY) for f in frames])
    if frames.ndim != 3:
        raise InputError(f"{path}: frames must have shape (T, H, W), got {frames.shape}")
    if frames.dtype != np.uint8:
        frames = np.clip(np.round(frames), 0, 255).astype(np.uint8)
    return frames, fps
