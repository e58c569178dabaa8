"""Drawing the tracked body on the video: projected limb outlines of the posterior mean."""

from __future__ import annotations

from collections.abc import Iterable, Iterator

import numpy as np

from ..errors import InputError

__all__ = ["limb_outlines", "draw_overlay", "iter_overlay"]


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
        and the viewing ray by the radius); NaN for a limb not wholly in front of the
        camera (whose corners would project mirrored).

    Raises
    ------
    InputError
        For transforms of another shape than (L, 4, 4), L the limbs of ``lengths`` (the
        frames' (T, L, 4, 4) take one frame at a time), or lengths and radii of others.
    """
    transforms = np.asarray(transforms, dtype=np.float64)
    lengths = np.asarray(lengths, dtype=np.float64)
    radii = np.asarray(radii, dtype=np.float64)
    n_limbs = lengths.shape[0] if lengths.ndim == 1 else -1
    if transforms.shape != (n_limbs, 4, 4) or radii.shape != (n_limbs, 2):
        raise InputError(f"transforms, lengths and radii must be (L, 4, 4), (L,) and (L, 2) "
                         f"for one frame's L limbs, got {transforms.shape}, {lengths.shape} "
                         f"and {radii.shape}" + ("; give one frame's transforms, "
                                                 "transforms[t]" if transforms.ndim == 4
                                                 else ""))
    axis = transforms[:, :3, 2]
    start = transforms[:, :3, 3]
    end = start + axis * lengths[:, None]
    view = 0.5 * (start + end) - np.asarray(camera.center)
    side = np.cross(axis, view)
    norm = np.linalg.norm(side, axis=1, keepdims=True)
    side = np.where(norm > 0, side / np.where(norm > 0, norm, 1.0), 0.0)
    corners = np.stack([start + radii[:, :1] * side, end + radii[:, 1:] * side,
                        end - radii[:, 1:] * side, start - radii[:, :1] * side], axis=1)
    pixels = np.array(camera.project(corners), dtype=np.float64)
    behind = (np.asarray(camera.depth(corners)) <= 0).any(axis=1)
    pixels[behind] = np.nan
    return pixels


def draw_overlay(frames: np.ndarray, transforms: np.ndarray, lengths: np.ndarray,
                 radii: np.ndarray, camera, colour=(0, 255, 0),
                 label: str | None = None) -> np.ndarray:
    """Grey frames turned to RGB with every limb's outline drawn, all at once.

    Write the result with :func:`eigenwalk.render.write_video`; for a long video give
    that :func:`iter_overlay` instead, which makes one frame at a time (the frames drawn
    at once take three times the memory of the grey video).

    Parameters
    ----------
    frames : ndarray, shape (T, H, W), uint8
        (H, W) must be the camera's image size.
    transforms : ndarray, shape (T, L, 4, 4)
        Limb transforms of the state to draw (e.g. the posterior mean) per frame.
    lengths, radii : ndarray
        As :func:`limb_outlines`.
    camera : eigenwalk.body.Camera
    colour : tuple of 3 ints
        RGB line colour.
    label : str, optional
        Written in the top-left corner of every frame with the frame number (what is
        drawn, e.g. ``"cyclic prior, posterior mean"``); None writes nothing.

    Returns
    -------
    ndarray, shape (T, H, W, 3), uint8
    """
    frames = np.asarray(frames)
    images = iter_overlay(frames, transforms, lengths, radii, camera, colour, label)
    out = np.empty(frames.shape + (3,), dtype=np.uint8)
    for index, image in enumerate(images):
        out[index] = image
    return out


def iter_overlay(frames: np.ndarray | Iterable[np.ndarray], transforms: np.ndarray,
                 lengths: np.ndarray, radii: np.ndarray, camera,
                 colour=(0, 255, 0), label: str | None = None) -> Iterator[np.ndarray]:
    """The frames of :func:`draw_overlay`, one at a time.

    Parameters
    ----------
    frames : ndarray, shape (T, H, W), or an iterable of T (H, W) frames
        Of the camera's image size. An iterable (e.g. a
        :class:`eigenwalk.render.VideoFrames` reader) is read as the frames are drawn,
        each checked as it is taken.
    transforms, lengths, radii, camera, colour, label
        As :func:`draw_overlay`.

    Returns
    -------
    iterator of ndarray, shape (H, W, 3), uint8
        The arguments are checked at once, the frames drawn as they are taken.

    Raises
    ------
    InputError
        For frames that are not (H, W) of the camera's size, or not one per transform set
        (for an iterable, when the frame that is wrong or missing is reached).
    """
    if isinstance(frames, np.ndarray) and (frames.ndim != 3 or len(transforms) != len(frames)):
        raise InputError(f"frames must be (T, H, W) with one transform set per frame, got "
                         f"{frames.shape} and {np.shape(transforms)}")
    if isinstance(frames, np.ndarray) and frames.shape[1:] != _image_shape(camera):
        raise InputError(_size_problem("the frames", frames.shape[1:], camera))
    return _overlay_frames(iter(frames), transforms, lengths, radii, camera, colour, label)


def _image_shape(camera) -> tuple[int, int]:
    """(H, W) of the camera's images."""
    width, height = camera.size
    return height, width


def _size_problem(what: str, shape, camera) -> str:
    """The message for frames of another size than the camera's: the outlines are drawn
    at the camera's pixels, which would be off (or cut) on another image."""
    return (f"{what}: (H, W) = {tuple(shape)}, but the camera's images are (H, W) = "
            f"{_image_shape(camera)}: the outlines would be drawn at the wrong pixels")


def _overlay_frames(frames, transforms, lengths, radii, camera, colour, label):
    import cv2

    for index, pose in enumerate(transforms):
        frame = next(frames, None)
        if frame is None or np.ndim(frame) != 2:
            raise InputError(f"frame {index} of the overlay is "
                             f"{'missing' if frame is None else np.shape(frame)}: the frames "
                             f"must be (H, W), one per transform set ({len(transforms)})")
        if np.shape(frame) != _image_shape(camera):
            raise InputError(_size_problem(f"frame {index} of the overlay", np.shape(frame),
                                           camera))
        frame = np.asarray(frame)
        if frame.dtype.kind == "f" and not np.isfinite(frame).all():
            # a NaN grey level cast to uint8 drew black, with numpy's RuntimeWarning
            raise InputError(f"frame {index} of the overlay holds non-finite grey levels")
        image = cv2.cvtColor(np.clip(frame, 0, 255).astype(np.uint8), cv2.COLOR_GRAY2RGB)
        quads = limb_outlines(pose, lengths, radii, camera)
        finite = np.isfinite(quads).all(axis=(1, 2)) & (np.abs(quads) < 1e5).all(axis=(1, 2))
        polygons = [np.round(q).astype(np.int32) for q in quads[finite]]
        cv2.polylines(image, polygons, isClosed=True, color=colour, thickness=1,
                      lineType=cv2.LINE_AA)
        if label is not None:
            _write_label(image, f"{label}, frame {index}")
        yield image
    if next(frames, None) is not None:
        raise InputError(f"more frames than the {len(transforms)} transform sets")


def _write_label(image: np.ndarray, text: str) -> None:
    """``text`` in the top-left corner, white on a black box so that it reads over any
    background; its size follows the image's height (legible from 120 to 1080 lines)."""
    import cv2

    scale = max(0.4, image.shape[0] / 600)
    (width, height), below = cv2.getTextSize(text, cv2.FONT_HERSHEY_SIMPLEX, scale, 1)
    cv2.rectangle(image, (0, 0), (width + 6, height + below + 6), (0, 0, 0), cv2.FILLED)
    cv2.putText(image, text, (3, height + 3), cv2.FONT_HERSHEY_SIMPLEX, scale,
                (255, 255, 255), 1, cv2.LINE_AA)
