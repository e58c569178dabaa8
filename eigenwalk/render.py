"""Synthetic video of the cylinder body walking over a background, with its ground truth.

Each limb is a tapered cylinder (a truncated cone with flat caps) ray-cast exactly inside
its projected bounding box: a pixel shows the nearest intersection of its viewing ray
(through the pixel centre) with the limb, limbs are combined with a z-buffer, and pixels on
a limb's silhouette are supersampled (``supersample`` x ``supersample`` rays) for
anti-aliased edges. Every limb carries its own procedural texture, a function of the
limb's cylindrical coordinates (angle around the axis, height along it), so the pattern
is fixed to the surface and moves with the limb; Lambertian shading by the surface normal,
Gaussian blur and Gaussian sensor noise are optional.

:func:`render_walk` renders a :class:`~eigenwalk.MotionSequence` (straight from
:func:`~eigenwalk.io.read_amc`, or :func:`walk_from_prior`) and returns a
:class:`Rendering` (frames plus :class:`Truth`); :func:`write_video` / :func:`read_video`
and :func:`write_truth` / :func:`read_truth` put both on disk (an MJPG ``.avi`` and JSON).
"""

from __future__ import annotations

import itertools
import math
import os
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import cv2
import numpy as np

from . import _json
from ._files import replace_atomically, write_text_atomically
from ._numbers import (MOST_FPS, count, frame_rate, grey_level_problem, positive, real,
                       real_array)
from ._progress import progress
from ._random import as_generator
from ._warnings import warn
from .body import BODY_ANGLES, LIMB_NAMES, MARKER_NAMES, Body, Camera
from .body.camera import check_size
from .errors import InputError, ParseError
from .evaluate import TRUTH_FIELDS, check_n_frames, in_body_order
from .io._npz import ARCHIVES, read_npy, read_npz_arrays
from .io.cmu import body_angle_columns
from .learn.swing import ROOT_SWING, compose_swing
from .motion import MotionSequence

__all__ = ["Renderer", "RenderedFrame", "Rendering", "Truth", "render_walk", "walk_from_prior",
           "camera_for_walk", "load_background", "procedural_background", "check_frame_size",
           "check_video_output",
           "write_video", "read_video", "iter_video", "VideoFrames", "write_truth",
           "read_truth", "load_rendering", "TRUTH_FORMAT", "TRUTH_FORMAT_VERSION",
           "ROOT_TRANSLATION", "ROOT_ROTATION", "NOT_VIDEO_SUFFIXES", "VIDEO_SUFFIXES",
           "VIDEO_CODECS", "DEFAULT_WALKING_SPEED", "has_stride",
           "MOST_FPS", "FRAME_RATES", "MJPG_MOST_SIDE", "MOST_PIXELS"]

TRUTH_FORMAT = "eigenwalk-truth"
#: Suffixes that are not videos (frame arrays, which ``read_video`` reads, and files of
#: other kinds): refused, but for the arrays, by ``read_video``. Outputs take
#: :data:`VIDEO_SUFFIXES` only.
NOT_VIDEO_SUFFIXES = ("", ".npy", ".npz", ".json", ".txt", ".csv", ".png", ".jpg", ".jpeg")
#: The video containers :func:`write_video` writes, by suffix, with the codecs (FourCC)
#: that OpenCV writes into each and reads back frame for frame at the rate given, the
#: default first (found by writing with OpenCV 5.1 and reading the file back: MJPG, the
#: default elsewhere, made an .m4v, .webm, .flv or .ogv writer fail to open).
VIDEO_CODECS = {".avi": ("MJPG", "FFV1", "mp4v", "XVID"), ".mp4": ("mp4v", "XVID"),
                ".m4v": ("mp4v", "XVID"), ".mov": ("MJPG", "mp4v", "FFV1"),
                ".mkv": ("MJPG", "FFV1", "mp4v", "VP80", "VP90"), ".webm": ("VP80", "VP90"),
                ".flv": ("FLV1",), ".ogv": ("VP80",)}
#: Suffixes of the video containers :func:`write_video` writes. Any other is refused: for
#: an image suffix (.gif, .bmp, .tif, .webp, ...) OpenCV opens an image-sequence writer
#: that keeps one frame, or numbers the frames into files of their own.
VIDEO_SUFFIXES = tuple(VIDEO_CODECS)
#: Video containers refused as outputs (they are read), with why: the file does not keep
#: the frame rate, or OpenCV does not read back what it wrote with the default codec.
_UNFAITHFUL_SUFFIXES = dict.fromkeys(
    (".mpg", ".mpeg"), "MPEG-1/2 video holds a fixed set of frame rates (OpenCV writes 7 "
                       "frames/s as 7.5, 33.3 as 32) and OpenCV reads no frame of one "
                       "written with MJPG")
_UNFAITHFUL_SUFFIXES[".wmv"] = ("its millisecond timestamps change the frame rate (30 "
                                "frames/s reads back as 29.92)")
# MOST_FPS (from eigenwalk._numbers, where the motion readers find it too): the largest
# frame rate any video takes. Containers and codecs hold less: see FRAME_RATES and
# check_video_output.
#: The frame rates (lowest, highest) a container holds where they are narrower than
#: (0, MOST_FPS], found by writing with OpenCV and reading the file back: beyond them a
#: file is written, with another rate (an AVI above 1000 frames/s states 600, Matroska
#: and WebM above 30000 state 30000, FLV above 1000 states 1000, Ogg above 60000 states
#: 60000) or no readable frame (WebM and Ogg at 0.05 frames/s with VP80).
FRAME_RATES = {".avi": (0.0, 1000.0), ".flv": (0.0, 1000.0), ".mkv": (0.0, 30000.0),
               ".webm": (0.1, 30000.0), ".ogv": (0.1, 60000.0)}
#: MPEG-4 part 2 codecs and their highest frame rate: their time base is a 16-bit number
#: (OpenCV opens no writer above it).
_MPEG4_CODECS = ("MP4V", "XVID", "DIVX", "FMP4", "DX50")
_MPEG4_MOST_FPS = 65535.0
#: The widest and highest frame of MJPG: JPEG's header holds 16-bit sizes (OpenCV's own
#: AVI writer wrote a 65538-pixel-wide frame that read back 2 pixels wide, and one of 65536
#: that read back as no frame).
MJPG_MOST_SIDE = 65535
TRUTH_FORMAT_VERSION = 1
#: Columns of a MotionSequence holding the root (pelvis) position, metres.
ROOT_TRANSLATION = ("root.tx", "root.ty", "root.tz")
#: Columns holding the root rotation (AMC rx, ry, rz), radians.
ROOT_ROTATION = ("root.rx", "root.ry", "root.rz")

#: The most pixels a rendered frame and a procedural background have: 2**24, 4096 x 4096
#: (4K UHD, 3840 x 2160, has 8.3 million). The renderer holds some 40 bytes a pixel; a
#: 60000 x 60000 frame failed allocating 54 GB for its background.
MOST_PIXELS = 2**24

# Rays that graze a limb's surface can give a tiny negative discriminant; anything below
# this (in the squared-metre units of the quadratic) counts as a miss.
_EPS = 1e-12


# -- backgrounds ----------------------------------------------------------------------------

def _non_negative(value, name: str) -> float:
    """``value`` as a finite float >= 0, refusing (naming ``name``) anything else (None,
    text, a bool, NaN)."""
    number = real(value)
    if not (math.isfinite(number) and number >= 0):
        raise InputError(f"{name} must be a finite number >= 0, got {value!r}")
    return number


def check_frame_size(size: Sequence[int], what: str = "size") -> tuple[int, int]:
    """Refuse a frame size the renderer cannot draw, before anything is allocated.

    Parameters
    ----------
    size : (int, int)
        (width, height) in pixels.
    what : str
        Names the size in the error (an argument, an option).

    Returns
    -------
    (int, int)
        Whole numbers >= 1, at most :data:`MOST_PIXELS` pixels in all.

    Raises
    ------
    InputError
        Naming ``what``, the size and the limit.
    """
    width, height = check_size(size, what)
    if width * height > MOST_PIXELS:
        raise InputError(f"{what} {width}x{height} has {width * height} pixels; frames are "
                         f"rendered with at most {MOST_PIXELS} (2^24, 4096x4096)")
    return width, height


def _fit(image: np.ndarray, size: tuple[int, int]) -> np.ndarray:
    """Scale ``image`` to cover ``size`` (width, height) and crop the centre."""
    width, height = size
    h, w = image.shape[:2]
    scale = max(width / w, height / h)
    new = (max(width, int(round(w * scale))), max(height, int(round(h * scale))))
    resized = cv2.resize(image, new, interpolation=cv2.INTER_AREA if scale < 1
                         else cv2.INTER_LINEAR)
    y0 = (resized.shape[0] - height) // 2
    x0 = (resized.shape[1] - width) // 2
    return resized[y0:y0 + height, x0:x0 + width]


def load_background(source: str | os.PathLike | np.ndarray, size: Sequence[int],
                    colour: bool = False) -> np.ndarray:
    """A background image of the given size from a file or an array.

    Parameters
    ----------
    source : str, path-like or ndarray
        An image file OpenCV reads (PNG, JPEG, ...) or an array (H, W) or (H, W, 3)
        (RGB) of grey levels 0..255.
    size : (int, int)
        (width, height) in pixels, whole numbers >= 1; the image is scaled to cover it
        and centre-cropped. (The track command's backgrounds take any size its video
        has; :class:`Renderer` refuses a camera beyond :data:`MOST_PIXELS`.)
    colour : bool
        Return RGB (H, W, 3) instead of grey (H, W).

    Returns
    -------
    ndarray, float32, shape (H, W) or (H, W, 3)
        Grey levels (or RGB values) in [0, 255].
    """
    size = check_size(size, "size")
    if isinstance(source, (str, os.PathLike)):
        path = Path(source)
        if not path.is_file():
            raise InputError(f"background image {str(path)!r} does not exist")
        image = cv2.imread(str(path), cv2.IMREAD_COLOR)
        if image is None:
            raise InputError(f"background image {str(path)!r} could not be read as an image")
        image = cv2.cvtColor(image, cv2.COLOR_BGR2RGB)
    else:
        image = np.asarray(source)
        if image.ndim not in (2, 3) or (image.ndim == 3 and image.shape[2] != 3) \
                or min(image.shape[:2]) < 1:
            raise InputError(f"background array must be (H, W) or (H, W, 3), got shape "
                             f"{image.shape}")
        if image.dtype.kind not in "uif":
            raise InputError(f"background array must hold grey levels (numbers), got dtype "
                             f"{image.dtype}")
        if not np.all(np.isfinite(image)):
            raise InputError("background array has non-finite values")
        problem = grey_level_problem([image], image.dtype, "background values", plural=True)
        if problem:
            raise InputError(problem)
    image = np.asarray(image, dtype=np.float32)
    if colour and image.ndim == 2:
        image = np.repeat(image[..., None], 3, axis=2)
    elif not colour and image.ndim == 3:
        image = image @ np.array([0.299, 0.587, 0.114], dtype=np.float32)
    return np.clip(_fit(image, size), 0, 255).astype(np.float32)


def procedural_background(size: Sequence[int], rng: np.random.Generator | int | None = None,
                          colour: bool = False, n_shapes: int = 60) -> np.ndarray:
    """A cluttered synthetic background: a gradient with random rectangles, discs, lines.

    Parameters
    ----------
    size : (int, int)
        (width, height) in pixels, at most :data:`MOST_PIXELS` in all.
    rng : numpy.random.Generator, int or None
        Random source (the same seed gives the same image).
    colour : bool
        RGB (H, W, 3) instead of grey (H, W).
    n_shapes : int
        Number of shapes drawn.

    Returns
    -------
    ndarray, float32
        Values in [0, 255].
    """
    width, height = check_frame_size(size, "size")
    rng = as_generator(rng)
    channels = 3 if colour else 1
    yy, xx = np.mgrid[0:height, 0:width].astype(np.float32)
    g = rng.uniform(60, 160, 3)
    base = g[0] + (g[1] - g[0]) * xx / max(width, 1) + (g[2] - g[0]) * 0.5 * yy / max(height, 1)
    image = np.repeat(base[..., None], channels, axis=2).astype(np.float32)
    scale = max(width, height)
    for _ in range(n_shapes):
        value = tuple(float(v) for v in rng.uniform(20, 235, channels))
        kind = rng.integers(3)
        x, y = int(rng.integers(width)), int(rng.integers(height))
        extent = max(2, int(rng.uniform(0.02, 0.15) * scale))
        if kind == 0:
            cv2.rectangle(image, (x, y), (x + extent, y + int(rng.uniform(0.3, 2) * extent)),
                          value, -1)
        elif kind == 1:
            cv2.circle(image, (x, y), extent // 2, value, -1, lineType=cv2.LINE_AA)
        else:
            angle = rng.uniform(0, np.pi)
            end = (int(x + 2 * extent * np.cos(angle)), int(y + 2 * extent * np.sin(angle)))
            cv2.line(image, (x, y), end, value, int(rng.integers(1, 5)), lineType=cv2.LINE_AA)
    image = cv2.GaussianBlur(image, (0, 0), 0.8)
    image = image.reshape(height, width, channels)
    image += rng.normal(0, 6, image.shape).astype(np.float32)   # fine-grained texture
    image = np.clip(image, 0, 255)
    return image if colour else image[..., 0]


# -- textures ---------------------------------------------------------------------------------

@dataclass(frozen=True)
class _Texture:
    """Albedo of one limb as a function of (angle around the axis, height in metres)."""

    base: float
    m1: int
    k1: float
    p1: float
    m2: int
    k2: float
    p2: float
    p3: float
    tint: tuple[float, float, float]

    def __call__(self, angle: np.ndarray, z: np.ndarray) -> np.ndarray:
        # helical stripes plus a checker-like product; amplitudes keep albedo in (0, 1)
        return (self.base + 0.17 * np.sin(self.m1 * angle + self.k1 * z + self.p1)
                + 0.13 * np.sin(self.m2 * angle + self.p2) * np.sin(self.k2 * z + self.p3))


def _textures(n: int, seed: int) -> list[_Texture]:
    rng = np.random.default_rng(seed)
    bases = np.linspace(0.35, 0.68, n)[rng.permutation(n)]
    out = []
    for base in bases:
        tint = rng.uniform(0.45, 1.0, 3)
        out.append(_Texture(
            base=float(base), m1=int(rng.integers(1, 4)),
            k1=float(2 * np.pi / rng.uniform(0.07, 0.16)), p1=float(rng.uniform(0, 2 * np.pi)),
            m2=int(rng.integers(2, 6)), k2=float(2 * np.pi / rng.uniform(0.05, 0.12)),
            p2=float(rng.uniform(0, 2 * np.pi)), p3=float(rng.uniform(0, 2 * np.pi)),
            tint=tuple(float(v) for v in tint / tint.max())))
    return out


# -- one frame --------------------------------------------------------------------------------

@dataclass(frozen=True, eq=False)
class RenderedFrame:
    """One rendered image and its buffers.

    Attributes
    ----------
    image : ndarray, float32, shape (H, W) or (H, W, 3)
        Grey levels (or RGB) before quantisation, noise included.
    limb_index : ndarray, int8, shape (H, W)
        Index of the limb in front at each pixel (covering at least half of it), -1 for
        background.
    depth : ndarray, float64, shape (H, W)
        Camera depth (metres) of that limb's surface, inf for background.
    visibility : ndarray, shape (L,)
        Visible fraction of each limb: pixels where it is in front over the pixels it
        would cover on its own (both counted at pixel centres, including pixels outside
        the image, which are never visible); 0 for a limb behind the camera.
    coverage : ndarray, int, shape (L,)
        Pixels each limb would cover on its own.
    """

    image: np.ndarray
    limb_index: np.ndarray
    depth: np.ndarray
    visibility: np.ndarray
    coverage: np.ndarray


class Renderer:
    """Ray-casting renderer of a :class:`~eigenwalk.body.Body` seen by a camera.

    Parameters
    ----------
    body : Body
        Geometry (limb lengths and radii).
    camera : Camera
        Fixed camera; frames have its size, at most :data:`MOST_PIXELS` pixels.
    background : str, path-like, ndarray or None
        A photograph (file or array, resized and centre-cropped), or None for
        :func:`procedural_background` drawn from ``rng``.
    colour : bool
        Render RGB frames (each limb tinted) instead of grey.
    shading : float
        Weight in [0, 1] of Lambertian shading: intensity = albedo x (1 - shading +
        shading x max(0, n . l)); 0 gives flat (unshaded) limbs. Default 0.4.
    light : array_like, shape (3,)
        Direction towards the light in camera coordinates (x right, y down, z forward);
        default up, left and behind the camera.
    brightness : float
        Grey level of albedo 1 under full light, in (0, 255] (default 255).
    supersample : int
        Rays per pixel side on silhouette pixels (default 4, i.e. 16 rays); 1 disables
        anti-aliasing.
    texture_seed : int
        Seed of the limbs' procedural textures, >= 0 (fixed per body, not per video).
    rng : numpy.random.Generator, int or None
        Random source of the procedural background when ``background`` is None
        (default seed 0).
    """

    def __init__(self, body: Body, camera: Camera, background=None, *, colour: bool = False,
                 shading: float = 0.4, light: Sequence[float] = (-0.4, -0.6, -0.7),
                 brightness: float = 255.0, supersample: int = 4, texture_seed: int = 0,
                 rng: np.random.Generator | int | None = 0) -> None:
        if not isinstance(body, Body):
            raise InputError(f"body must be an eigenwalk.body.Body, got {type(body).__name__}")
        if not isinstance(camera, Camera):
            raise InputError(f"camera must be an eigenwalk.body.Camera, got "
                             f"{type(camera).__name__}")
        check_frame_size(camera.size, "the camera's size")
        if not 0.0 <= real(shading) <= 1.0:
            raise InputError(f"shading must be in [0, 1], got {shading!r}")
        if not 0.0 < real(brightness) <= 255.0:
            raise InputError(f"brightness must be a grey level in (0, 255], got "
                             f"{brightness!r}")
        supersample = count(supersample, 1, "supersample")
        texture_seed = count(texture_seed, 0, "texture_seed")
        light = np.asarray(light, dtype=np.float64)
        if light.shape != (3,) or not np.all(np.isfinite(light)) or not np.any(light):
            raise InputError(f"light must be a non-zero 3-vector, got {light.tolist()}")
        self.body, self.camera = body, camera
        self.colour = bool(colour)
        self.shading = float(shading)
        self.light = light / np.linalg.norm(light)
        self.brightness = float(brightness)
        self.supersample = supersample
        self.textures = _textures(body.n_limbs, texture_seed)
        size = camera.size
        if background is None:
            self.background = procedural_background(size, rng, colour=self.colour)
        else:
            self.background = load_background(background, size, colour=self.colour)
        # Sub-pixel offsets of the supersampling rays, centred on the pixel centre.
        s = self.supersample
        offsets = (np.arange(s) + 0.5) / s - 0.5
        self._sub = np.stack(np.meshgrid(offsets, offsets), axis=-1).reshape(-1, 2)

    # geometry of one limb in its own frame -----------------------------------------------
    def _limb_setup(self, T: np.ndarray, l: int):
        cam = self.camera
        R_cl = cam.R @ T[:3, :3]                       # limb -> camera rotation
        o_c = cam.R @ T[:3, 3] + cam.t                 # limb origin in camera coordinates
        c = -R_cl.T @ o_c                              # camera centre in limb coordinates
        # ray direction in limb coordinates is affine in the pixel: D = D0 + x Dx + y Dy
        M = R_cl.T @ cam.K_inv
        return R_cl, o_c, c, M

    def _bbox(self, R_cl, o_c, l) -> tuple[int, int, int, int] | None:
        """Pixel bounds (x0, x1, y0, y1), unclipped, of the limb's projection."""
        r0, r1 = self.body.limb_radii[l]
        h = self.body.limb_lengths[l]
        n = 24
        a = np.linspace(0, 2 * np.pi, n, endpoint=False)
        # a polygon circumscribing each rim circle, so its projection contains the rim's
        grow = 1.0 / np.cos(np.pi / n)
        ring = np.stack([np.cos(a), np.sin(a), np.zeros(n)], axis=1) * grow
        pts = np.concatenate([ring * r0, ring * r1 + [0, 0, h]])
        cam_pts = pts @ R_cl.T + o_c
        z = cam_pts[:, 2]
        if np.all(z <= 1e-6):
            return None
        width, height = self.camera.size
        if np.any(z <= 1e-6):
            return (0, width, 0, height)                # limb crosses the camera plane
        uv = cam_pts @ self.camera.K.T
        uv = uv[:, :2] / uv[:, 2:3]
        x0, y0 = np.floor(uv.min(axis=0)).astype(int) - 1
        x1, y1 = np.ceil(uv.max(axis=0)).astype(int) + 2
        # never cast more than a margin of twice the image around it
        x0, x1 = max(x0, -2 * width), min(x1, 3 * width)
        y0, y1 = max(y0, -2 * height), min(y1, 3 * height)
        if x1 <= x0 or y1 <= y0:
            return None
        return int(x0), int(x1), int(y0), int(y1)

    def _intersect(self, l: int, c: np.ndarray, Dx, Dy, Dz):
        """Nearest hit of rays c + s D with limb l: (hit mask, s, px, py, pz, on_cap)."""
        r0, r1 = self.body.limb_radii[l]
        h = self.body.limb_lengths[l]
        k = (r1 - r0) / h
        cx, cy, cz = c
        rc = r0 + k * cz
        A = Dx * Dx + Dy * Dy - (k * k) * Dz * Dz
        B = 2.0 * (cx * Dx + cy * Dy - k * rc * Dz)
        C = cx * cx + cy * cy - rc * rc
        disc = B * B - 4.0 * A * C
        real = disc > _EPS
        root = np.sqrt(np.where(real, disc, 0.0))
        # numerically stable pair of roots (no cancellation, no division by a tiny A)
        q = -0.5 * (B + np.copysign(root, B))
        with np.errstate(divide="ignore", invalid="ignore"):
            s1 = np.where(real, q / A, np.inf)
            s2 = np.where(real & (q != 0), C / q, np.inf)
        best = np.full(Dx.shape, np.inf)
        # a missed root (s = inf) on a ray perpendicular to the axis (Dz = 0) gives a NaN
        # height, which fails the tests below as a miss should
        with np.errstate(invalid="ignore"):
            for s in (s1, s2):
                z = cz + s * Dz
                ok = real & (s > 0) & (z >= 0) & (z <= h)
                best = np.where(ok & (s < best), s, best)
        lateral = best
        cap = np.zeros(Dx.shape, dtype=bool)
        with np.errstate(divide="ignore", invalid="ignore"):
            for zc, rr in ((0.0, r0), (h, r1)):
                s = (zc - cz) / Dz
                px, py = cx + s * Dx, cy + s * Dy
                ok = (s > 0) & (px * px + py * py <= rr * rr) & (s < best)
                best = np.where(ok, s, best)
                cap |= ok
        cap &= best < lateral
        hit = np.isfinite(best)
        s = np.where(hit, best, 0.0)
        return hit, s, cx + s * Dx, cy + s * Dy, cz + s * Dz, cap

    def _shade(self, l: int, R_cl, px, py, pz, cap) -> np.ndarray:
        """Intensity (grey, or RGB on a last axis) of hit points in limb coordinates."""
        r0, r1 = self.body.limb_radii[l]
        h = self.body.limb_lengths[l]
        k = (r1 - r0) / h
        px32, py32, pz32 = (v.astype(np.float32) for v in (px, py, pz))
        angle = np.arctan2(py32, px32)
        albedo = self.textures[l](angle, pz32)
        if np.any(cap):
            # caps: the rim's pattern fading towards the centre
            radius = np.where(pz32 > 0.5 * h, r1, r0).astype(np.float32)
            rho = np.sqrt(px32 * px32 + py32 * py32) / radius
            albedo = np.where(cap, albedo * (0.75 + 0.25 * rho), albedo)
        if self.shading > 0:
            light = (R_cl.T @ self.light).astype(np.float32)
            radial = r0 + k * pz32
            norm = np.sqrt(px32 * px32 + py32 * py32 + (k * radial) ** 2)
            with np.errstate(divide="ignore", invalid="ignore"):
                ndotl = (px32 * light[0] + py32 * light[1] - k * radial * light[2]) / norm
            cap_n = np.where(pz32 > 0.5 * h, light[2], -light[2]).astype(np.float32)
            ndotl = np.where(cap, cap_n, ndotl)
            albedo = albedo * (1.0 - self.shading + self.shading * np.maximum(ndotl, 0.0))
        value = np.clip(albedo, 0.0, 1.0) * np.float32(self.brightness)
        if self.colour:
            return value[..., None] * np.asarray(self.textures[l].tint, dtype=np.float32)
        return value

    def render(self, angles: np.ndarray, translation: np.ndarray, rotation: np.ndarray,
               rng: np.random.Generator | int | None = None, noise: float = 0.0,
               blur: float = 0.0, transforms: np.ndarray | None = None,
               limbs: Sequence[int] | None = None) -> RenderedFrame:
        """Render one body state.

        Parameters
        ----------
        angles : array_like, shape (19,)
            Joint angles in radians (:data:`~eigenwalk.body.BODY_ANGLES` order).
        translation, rotation : array_like, shape (3,)
            Root position (metres) and AMC root rotation (radians).
        rng : numpy.random.Generator, int or None
            Source of the sensor noise.
        noise : float
            Standard deviation of additive Gaussian noise, grey levels.
        blur : float
            Standard deviation of a Gaussian blur in pixels (0: none), applied before
            the noise.
        transforms : ndarray, shape (L, 4, 4), optional
            Precomputed ``body.limb_transforms`` of the state (then the state arguments
            are not used).
        limbs : sequence of int, optional
            Draw only these limbs (indices into ``body.limb_names``); default all.

        Returns
        -------
        RenderedFrame
        """
        noise, blur = _non_negative(noise, "noise"), _non_negative(blur, "blur")
        if transforms is None:
            transforms = self.body.limb_transforms(angles, translation, rotation)
        transforms = np.asarray(transforms, dtype=np.float64)
        if transforms.shape != (self.body.n_limbs, 4, 4):
            raise InputError(f"transforms must have shape ({self.body.n_limbs}, 4, 4), got "
                             f"{transforms.shape}")
        if not np.isfinite(transforms).all():
            # a NaN limb drew nothing, with numpy's RuntimeWarning, and looked hidden
            limb = int(np.flatnonzero(~np.isfinite(transforms).all(axis=(1, 2)))[0])
            raise InputError(f"transforms must be finite; limb {limb} "
                             f"({self.body.limb_names[limb]}) is not")
        width, height = self.camera.size
        image = self.background.copy()
        zbuf = np.full((height, width), np.inf)
        owner = np.full((height, width), -1, dtype=np.int8)
        coverage = np.zeros(self.body.n_limbs, dtype=np.int64)
        # The limb nearest at each pixel centre, for visibility: counted like coverage,
        # so that a limb's visible pixels are a subset of its covered ones (the owner of
        # the anti-aliased image, at least half a pixel, can take a few more).
        centre = (np.full((height, width), np.inf), np.full((height, width), -1, dtype=np.int8))
        # far limbs first, so that a near limb's anti-aliased edge blends over them
        mid = transforms[:, :3, :3] @ np.array([0.0, 0.0, 1.0])
        centres = transforms[:, :3, 3] + 0.5 * self.body.limb_lengths[:, None] * mid
        order = np.argsort(-self.camera.depth(centres), kind="stable")
        if limbs is not None:
            chosen = {int(l) for l in limbs}
            if not chosen <= set(range(self.body.n_limbs)):
                raise InputError(f"limbs must be indices 0..{self.body.n_limbs - 1}, got "
                                 f"{sorted(chosen)}")
            order = [l for l in order if l in chosen]
        for l in order:
            self._draw_limb(int(l), transforms[l], image, zbuf, owner, coverage, centre)
        nearest = centre[1]
        visible = np.bincount(nearest[nearest >= 0], minlength=self.body.n_limbs)
        with np.errstate(divide="ignore", invalid="ignore"):
            visibility = np.where(coverage > 0, visible / np.maximum(coverage, 1), 0.0)
        if blur > 0:
            image = cv2.GaussianBlur(image, (0, 0), float(blur))
        if noise > 0:
            rng = as_generator(rng)
            image = image + np.float32(noise) * rng.standard_normal(image.shape, dtype=np.float32)
        return RenderedFrame(image=image, limb_index=owner, depth=zbuf,
                             visibility=visibility, coverage=coverage)

    def _draw_limb(self, l, T, image, zbuf, owner, coverage, centre) -> None:
        R_cl, o_c, c, M = self._limb_setup(T, l)
        box = self._bbox(R_cl, o_c, l)
        if box is None:
            return
        width, height = self.camera.size
        x0, x1, y0, y1 = box
        xs = np.arange(x0, x1, dtype=np.float64)
        ys = np.arange(y0, y1, dtype=np.float64)[:, None]
        D = [M[i, 0] * xs + M[i, 1] * ys + M[i, 2] for i in range(3)]
        hit, s, px, py, pz, cap = self._intersect(l, c, *D)
        coverage[l] = int(hit.sum())
        # keep the part inside the image (with the margin the edge detection needs)
        cx0, cx1 = max(x0, 0), min(x1, width)
        cy0, cy1 = max(y0, 0), min(y1, height)
        if cx1 <= cx0 or cy1 <= cy0 or coverage[l] == 0:
            return
        sl = (slice(cy0 - y0, cy1 - y0), slice(cx0 - x0, cx1 - x0))
        hit, s, px, py, pz, cap = (a[sl] for a in (hit, s, px, py, pz, cap))
        region = (slice(cy0, cy1), slice(cx0, cx1))
        centre_depth, centre_owner = (a[region] for a in centre)   # views
        nearer = hit & (s < centre_depth)
        centre_depth[nearer] = s[nearer]
        centre_owner[nearer] = l
        alpha = hit.astype(np.float32)
        value = np.zeros(hit.shape + ((3,) if self.colour else ()), dtype=np.float32)
        if hit.any():
            value[hit] = self._shade(l, R_cl, px[hit], py[hit], pz[hit], cap[hit])
        depth = np.where(hit, s, np.inf)
        if self.supersample > 1:
            m8 = hit.astype(np.uint8)
            kernel = np.ones((3, 3), np.uint8)
            edge = (cv2.dilate(m8, kernel) != cv2.erode(m8, kernel))
            ey, ex = np.nonzero(edge)
            if len(ey):
                sx = (ex[:, None] + cx0) + self._sub[None, :, 0]
                sy = (ey[:, None] + cy0) + self._sub[None, :, 1]
                Ds = [M[i, 0] * sx + M[i, 1] * sy + M[i, 2] for i in range(3)]
                h2, s2, qx, qy, qz, cap2 = self._intersect(l, c, *Ds)
                n_hit = h2.sum(axis=1)
                a_edge = n_hit / h2.shape[1]
                keep = n_hit > 0
                shade = np.zeros(h2.shape + ((3,) if self.colour else ()), dtype=np.float32)
                if h2.any():
                    shade[h2] = self._shade(l, R_cl, qx[h2], qy[h2], qz[h2], cap2[h2])
                mean = shade.sum(axis=1) / np.maximum(n_hit, 1).reshape(
                    (-1,) + (1,) * (shade.ndim - 2))
                alpha[ey, ex] = a_edge
                value[ey[keep], ex[keep]] = mean[keep]
                d_edge = np.where(h2, s2, np.inf).min(axis=1)
                depth[ey, ex] = d_edge
        # z-test against limbs drawn so far, then blend by coverage
        front = (alpha > 0) & (depth < zbuf[region])
        if not front.any():
            return
        a = np.where(front, alpha, 0.0).astype(np.float32)
        if self.colour:
            a = a[..., None]
        target = image[region]
        target += a * (value - target)
        solid = front & (alpha >= 0.5)
        zbuf[region] = np.where(solid, depth, zbuf[region])
        owner[region] = np.where(solid, l, owner[region])


# -- ground truth and whole videos -------------------------------------------------------------

@dataclass(frozen=True, eq=False)
class Truth:
    """The true body state and what the camera sees of it, per frame.

    Attributes
    ----------
    angles : ndarray, shape (T, 19)
        Joint angles in radians, :data:`~eigenwalk.body.BODY_ANGLES` order.
    translation : ndarray, shape (T, 3)
        Root position, metres.
    rotation : ndarray, shape (T, 3)
        AMC root rx, ry, rz, radians.
    markers : ndarray, shape (T, 15, 3)
        World positions of :data:`~eigenwalk.body.MARKER_NAMES`, metres.
    markers_2d : ndarray, shape (T, 15, 2)
        Their pixels (x right, y down); NaN for a marker at or behind the camera.
    visibility : ndarray, shape (T, L)
        Visible fraction of each limb (see :class:`RenderedFrame`); NaN where unknown
        (null in a truth file).
    fps : float
        Frames per second of the video.
    frame_numbers : ndarray of int, shape (T,)
        Row of the source motion each frame shows.
    angle_names, marker_names, limb_names : tuple of str
        Names of the columns of ``angles``, of the markers and of the limbs.
    """

    angles: np.ndarray
    translation: np.ndarray
    rotation: np.ndarray
    markers: np.ndarray
    markers_2d: np.ndarray
    visibility: np.ndarray
    fps: float
    frame_numbers: np.ndarray
    angle_names: tuple[str, ...] = BODY_ANGLES
    marker_names: tuple[str, ...] = MARKER_NAMES
    limb_names: tuple[str, ...] = LIMB_NAMES

    @property
    def n_frames(self) -> int:
        return self.angles.shape[0]

    def motion(self) -> MotionSequence:
        """The true state as a MotionSequence (19 angles then root columns)."""
        return MotionSequence(np.hstack([self.angles, self.translation, self.rotation]),
                              BODY_ANGLES + ROOT_TRANSLATION + ROOT_ROTATION, fps=self.fps)


@dataclass(frozen=True, eq=False)
class Rendering:
    """A rendered video and its ground truth.

    Attributes
    ----------
    frames : ndarray, uint8, shape (T, H, W) or (T, H, W, 3)
        Grey (or RGB) frames.
    truth : Truth
    camera : Camera
    metadata : dict
        How it was made (source motion, seed, options).
    """

    frames: np.ndarray
    truth: Truth
    camera: Camera
    metadata: dict = field(default_factory=dict)

    @property
    def fps(self) -> float:
        return self.truth.fps

    def save(self, video: str | os.PathLike, truth: str | os.PathLike,
             codec: str | None = None) -> None:
        """Write the frames with :func:`write_video` and the truth with :func:`write_truth`."""
        write_video(video, self.frames, self.fps, codec=codec)
        write_truth(truth, self.truth, self.camera, self.metadata)


def _motion_state(motion: MotionSequence) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    if not isinstance(motion, MotionSequence):
        raise InputError(f"motion must be a MotionSequence, got {type(motion).__name__}")
    missing = [n for n in BODY_ANGLES + ROOT_TRANSLATION + ROOT_ROTATION if n not in motion.names]
    if missing:
        raise InputError(
            f"{motion.describe()} lacks the column(s) {', '.join(missing)}; render_walk needs "
            f"the 19 body angles and the root columns (as read_amc or walk_from_prior give)")
    angles = motion.select(list(BODY_ANGLES)).angles
    translation = motion.select(list(ROOT_TRANSLATION)).angles
    rotation = motion.select(list(ROOT_ROTATION)).angles
    for values, names in ((angles, BODY_ANGLES), (translation, ROOT_TRANSLATION),
                          (rotation, ROOT_ROTATION)):
        bad = np.argwhere(np.isnan(values))
        if len(bad):
            frame, column = bad[0]
            raise InputError(f"{motion.describe()}: {names[column]} is missing (NaN) at frame "
                             f"{frame} ({len(bad)} missing values in all); fill them first")
    return angles, translation, rotation


#: Pixels the body must span in some frame for a video to show it (its markers' height or
#: width in the image, whichever is larger).
_SMALLEST_BODY = 8.0


def _check_in_view(camera: Camera, markers: np.ndarray) -> None:
    """Refuse a walk of which no marker (T, 15, 3) is ever in front of the camera and
    inside its image; warn when the body is never more than a few pixels tall in it."""
    width, height = camera.size
    pixels, depth = camera.project(markers), camera.depth(markers)
    with np.errstate(invalid="ignore"):
        seen = ((depth > 0) & (pixels[..., 0] >= 0) & (pixels[..., 0] <= width - 1)
                & (pixels[..., 1] >= 0) & (pixels[..., 1] <= height - 1))
    if not seen.any():
        raise InputError(f"the camera sees the walk in no frame: the pelvis of its middle "
                         f"frame is {camera.where_is(markers[len(markers) // 2, 0])}")
    # over the markers with a pixel (those behind the camera have none)
    known = np.isfinite(pixels).all(axis=-1, keepdims=True)
    extent = (np.where(known, pixels, -np.inf).max(axis=1)
              - np.where(known, pixels, np.inf).min(axis=1))
    tallest = float(np.max(extent))
    if tallest < _SMALLEST_BODY:
        warn(f"the body is at most {tallest:.2g} pixels tall in the {width}x{height} "
             "image: the camera is far away or its focal length short (is its "
             "translation t in metres?)")


def render_walk(motion: MotionSequence, body: Body, camera: Camera, background=None,
                rng: np.random.Generator | int | None = None, *, frames: int | None = None,
                start: int = 0, step: int = 1, noise: float = 2.0, blur: float = 0.6,
                shading: float = 0.4, colour: bool = False, supersample: int = 4,
                texture_seed: int = 0, quiet: bool | None = None) -> Rendering:
    """Render a walking body over a background, with the ground truth of every frame.

    Parameters
    ----------
    motion : MotionSequence
        Radians and metres, with the 19 body angles and the root columns ``root.tx,
        root.ty, root.tz, root.rx, root.ry, root.rz`` taken by name (as
        :func:`~eigenwalk.io.read_amc` reads them, or :func:`walk_from_prior` makes them).
    body : Body
    camera : Camera
        Fixed camera; the frames have its size.
    background : str, path-like, ndarray or None
        A photograph (resized and centre-cropped to the camera size, converted to grey
        unless ``colour``) or None for a procedural cluttered one drawn from ``rng``.
    rng : numpy.random.Generator, int or None
        Randomness (background, noise): the same seed gives identical frames.
    frames : int, optional
        Number of video frames (>= 1); default as many as the motion holds from ``start``.
    start, step : int
        Video frame t shows motion row ``start + t * step`` (``step`` > 1 lowers the frame
        rate to ``motion.fps / step``).
    noise : float
        Sensor noise standard deviation in grey levels (default 2).
    blur : float
        Gaussian blur standard deviation in pixels (default 0.6).
    shading, colour, supersample, texture_seed
        See :class:`Renderer`.
    quiet : bool or None
        Progress bar control (None: shown on a terminal only).

    Returns
    -------
    Rendering

    Raises
    ------
    InputError
        For bad arguments, and when no marker of the body is in view in any frame (a
        camera in the camera-to-world convention or a motion in other units than metres
        would otherwise give a video without the person).
    """
    rng = as_generator(rng)
    angles, translation, rotation = _motion_state(motion)
    start, step = count(start, 0, "start"), count(step, 1, "step")
    noise, blur = _non_negative(noise, "noise"), _non_negative(blur, "blur")
    available = len(range(start, motion.n_frames, step))
    if available == 0:
        raise InputError(f"start={start} is beyond the last frame of {motion.describe()} "
                         f"({motion.n_frames} frames)")
    if frames is None:
        frames = available
    frames = count(frames, 1, "frames")
    if frames > available:
        raise InputError(f"frames={frames} but {motion.describe()} has only {available} "
                         f"frame(s) from row {start} in steps of {step}")
    rows = start + step * np.arange(frames)
    renderer = Renderer(body, camera, background, colour=colour, shading=shading,
                        supersample=supersample, texture_seed=texture_seed,
                        rng=rng)
    angles, translation, rotation = angles[rows], translation[rows], rotation[rows]
    transforms = body.limb_transforms(angles, translation, rotation)
    markers = body.markers(angles, translation, rotation)
    width, height = camera.size
    _check_in_view(camera, markers)
    out = np.empty((frames, height, width) + ((3,) if colour else ()), dtype=np.uint8)
    visibility = np.empty((frames, body.n_limbs))
    for t in progress(range(frames), "render", total=frames, quiet=quiet, unit="frame"):
        frame = renderer.render(None, None, None, rng=rng, noise=noise, blur=blur,
                                transforms=transforms[t])
        np.clip(frame.image, 0, 255, out=frame.image)
        out[t] = np.rint(frame.image).astype(np.uint8)
        visibility[t] = frame.visibility
    # a marker at or behind the camera has no pixel: unknown (NaN), not the meaningless
    # point its projection gives
    pixels = camera.project(markers)
    pixels[camera.depth(markers) <= 0] = np.nan
    truth = Truth(angles=angles, translation=translation, rotation=rotation, markers=markers,
                  markers_2d=pixels, visibility=visibility,
                  fps=motion.fps / step, frame_numbers=rows)
    metadata = {"motion": motion.describe(), "subject": motion.subject, "trial": motion.trial,
                "background": None if background is None or not isinstance(
                    background, (str, os.PathLike)) else str(background),
                "noise": float(noise), "blur": float(blur), "shading": float(shading),
                "colour": bool(colour), "supersample": int(supersample),
                "texture_seed": int(texture_seed), "start": int(start), "step": int(step),
                "limb_lengths": body.limb_lengths.tolist(),
                "limb_radii": body.limb_radii.tolist(), "body": body.name}
    return Rendering(frames=out, truth=truth, camera=camera, metadata=metadata)


#: Walking speed (m/s) of :func:`walk_from_prior` for a prior without a stride length.
DEFAULT_WALKING_SPEED = 1.3


def has_stride(prior) -> bool:
    """Whether ``prior`` knows its stride length (a positive number of metres): one
    learned without root translation walks at :data:`DEFAULT_WALKING_SPEED`."""
    stride = float(getattr(prior, "stride_length", np.nan))
    return bool(np.isfinite(stride) and stride > 0)


#: The largest frame number a walk or a truth file holds: float64 holds every whole
#: number below 2^53.
_MOST_FRAME_NUMBER = 2**53 - 1


def walk_from_prior(prior, body: Body, n_frames: int,
                    rng: np.random.Generator | int | None = None, *, speed: float | None = None,
                    heading: float = 0.0, start: Sequence[float] = (0.0, 0.0),
                    pelvis_height: float | None = None, fps: float | None = None,
                    first_frame: int = 0, step: int = 1) -> MotionSequence:
    """A walk sampled from a cyclic prior, moving along its heading at its gait speed.

    The coefficients are drawn once, ``c ~ N(0, diag(coef_std^2))``, the phase starts
    uniformly in [0, T) and advances by ``rho = T / P`` samples per frame, where
    ``P = mean_period * fps / prior.fps`` is the mean period in frames of the walk's rate;
    the root moves ``speed`` metres per frame along the facing direction
    ``(sin h, 0, cos h)``. The root rotation is the heading, root.ry = ``heading`` and
    root.rx = root.rz = 0, or, for a prior learned with the root swing (the columns
    :data:`~eigenwalk.learn.ROOT_SWING`), the heading composed with the sampled cycle's
    swing S: R = Ry(h) S, as XYZ Euler angles.

    Parameters
    ----------
    prior : CyclicPrior
        With ``angles(phase, coeffs)``, ``names`` (including the 19 body angles),
        ``n_samples``, ``mean_period``, ``coef_std``, ``stride_length``, ``fps``.
    body : Body
        Gives the standing pelvis height.
    n_frames : int
        Frames (>= 1).
    rng : numpy.random.Generator, int or None
    speed : float, optional
        Metres per frame; default ``stride_length / P`` when the prior knows its stride
        length, else :data:`DEFAULT_WALKING_SPEED` (1.3 m/s). Over 12 m/s at ``fps`` is
        refused.
    heading : float
        Facing direction, radians about the vertical (0 faces +z), at most a full turn
        in magnitude (a larger value, degrees most likely, is refused).
    start : (float, float)
        Initial root x and z in metres.
    pelvis_height : float, optional
        Root height in metres; default the body's hip-to-ankle height at rest plus 0.08 m
        for the foot.
    fps : float, optional
        Frame rate of the walk in frames per second, > 0; default the prior's.
    first_frame, step : int
        The frames returned are ``first_frame + k * step`` (k < ``n_frames``) of the walk
        (its phase and position there), at ``fps / step`` frames per second: a video's
        frames without the rows it skips, which took some 3.6 kB each
        (``first_frame`` >= 0, ``step`` >= 1; the defaults return every frame from the
        first).

    Returns
    -------
    MotionSequence
        Columns :data:`~eigenwalk.body.BODY_ANGLES` then the six root columns.

    Raises
    ------
    InputError
        For a prior without the 19 body angles, bad counts or rates, non-finite values,
        a heading beyond a full turn or a speed over 12 m/s.
    """
    rng = as_generator(rng)
    n_frames = count(n_frames, 1, "n_frames")
    first_frame, step = count(first_frame, 0, "first_frame"), count(step, 1, "step")
    last = first_frame + step * (n_frames - 1)
    if last > _MOST_FRAME_NUMBER:
        raise InputError(f"the walk's last frame would be frame {last}; frame numbers are "
                         f"whole numbers below 2^53")
    # float64 holds them exactly: the phases and positions of every frame from 0 are
    # those of np.arange(n)
    frames = first_frame + step * np.arange(n_frames, dtype=np.int64)
    names = tuple(prior.names)
    columns = body_angle_columns(names)
    fps = float(prior.fps) if fps is None else frame_rate(fps)
    # mean_period counts frames at the prior's rate; the walk's frames may be fewer.
    period = float(prior.mean_period) * fps / float(prior.fps)
    n_samples = float(prior.n_samples)
    rho = n_samples / period
    coef_std = np.asarray(prior.coef_std, dtype=np.float64)
    coeffs = rng.normal(0.0, 1.0, coef_std.shape) * coef_std
    phase = (rng.uniform(0.0, n_samples) + rho * frames) % n_samples
    values = np.asarray(prior.angles(phase, np.broadcast_to(coeffs, (n_frames,) + coeffs.shape)))
    angles = values[:, columns]
    if speed is None:
        speed = (float(prior.stride_length) / period if has_stride(prior)
                 else DEFAULT_WALKING_SPEED / fps)
    if not np.isfinite(speed) or speed < 0:
        raise InputError(f"speed must be a non-negative number of metres per frame, got {speed!r}")
    # Usain Bolt peaks near 12 m/s: a faster walk is a speed in other units (m/s, say)
    if speed * fps > 12.0:
        raise InputError(f"speed is metres per frame: {speed:g} at {fps:g} frames/s is "
                         f"{speed * fps:g} m/s (for a speed in m/s pass it divided by fps)")
    if pelvis_height is None:
        rest = body.markers(np.zeros(19), np.zeros(3), np.zeros(3))
        pelvis_height = float(-rest[MARKER_NAMES.index("lankle"), 1]) + 0.08
    for value, what in ((heading, "heading"), (pelvis_height, "pelvis_height")):
        if not np.isfinite(real(value)):
            raise InputError(f"{what} must be a finite number, got {value!r}")
    if abs(heading) > 2 * np.pi:
        raise InputError(f"heading must be radians, got {heading!r}, more than a full turn "
                         f"(degrees?)")
    if np.shape(start) != (2,) or not all(np.isfinite(real(v)) for v in start):
        raise InputError(f"start must be two finite numbers (x, z) in metres, got {start!r}")
    direction = np.array([np.sin(heading), 0.0, np.cos(heading)])
    translation = (np.array([start[0], pelvis_height, start[1]])
                   + speed * frames[:, None] * direction)
    rotation = np.tile([0.0, float(heading), 0.0], (n_frames, 1))
    if all(name in names for name in ROOT_SWING):
        rotation = compose_swing(rotation, values[:, [names.index(n) for n in ROOT_SWING]])
    return MotionSequence(np.hstack([angles, translation, rotation]),
                          BODY_ANGLES + ROOT_TRANSLATION + ROOT_ROTATION, fps=fps / step,
                          label="walk", source="prior sample")


def camera_for_walk(translation: np.ndarray, size: Sequence[int] = (640, 480),
                    focal: float | None = None, height: float = 1.0,
                    margin: float = 0.6) -> Camera:
    """A fixed camera that sees a whole walk from the side.

    Parameters
    ----------
    translation : array_like, shape (T, 3)
        Root positions in metres (y up).
    size : (int, int)
        Image (width, height) in pixels.
    focal : float, optional
        Focal length in pixels (default 1.25 x width).
    height : float
        Camera height above the floor, metres, the floor taken as 0.95 m below the lowest
        root (pelvis) position of the path.
    margin : float
        Metres of space kept around the walk on each side.

    Returns
    -------
    Camera
        Looking horizontally at the middle of the path, perpendicular to the walking
        direction, far enough away for the whole path plus ``margin`` and a 2 m tall
        person to fit.
    """
    translation = np.asarray(translation, dtype=np.float64)
    if translation.ndim != 2 or translation.shape[1] != 3 or len(translation) == 0 \
            or not np.all(np.isfinite(translation)):
        raise InputError(f"translation must be a finite (T, 3) array, got shape "
                         f"{translation.shape}")
    width, height_px = (int(v) for v in size)
    f = 1.25 * width if focal is None else float(focal)
    ground = translation[:, 1].min() - 0.95
    start, end = translation[0], translation[-1]
    travel = np.array([end[0] - start[0], 0.0, end[2] - start[2]])
    extent = np.linalg.norm(travel)
    direction = travel / extent if extent > 1e-6 else np.array([1.0, 0.0, 0.0])
    side = np.array([-direction[2], 0.0, direction[0]])
    centre = 0.5 * (translation.min(axis=0) + translation.max(axis=0))
    span = extent + 2 * margin
    distance = max(span * f / width, (2.0 + 2 * margin) * f / height_px, 2.0)
    eye = np.array([centre[0], ground + height, centre[2]]) + distance * side
    target = np.array([centre[0], ground + height, centre[2]])
    return Camera.look_at(eye, target, up=(0.0, 1.0, 0.0), size=(width, height_px), focal=f)


# -- files ----------------------------------------------------------------------------------

#: Containers whose header or index states the number of frames.
_COUNTED_CONTAINERS = (".avi", ".mp4", ".mov", ".m4v")


def _opencv_path(path: str | os.PathLike) -> str:
    """The absolute path OpenCV should be given: FFmpeg reads a relative name with a
    colon, ``cam1:walk.avi`` or ``2024-05-01T10:22:18.mp4``, as a protocol and fails."""
    # absolute without resolving links: OpenCV picks the container from the name given
    return os.path.abspath(os.fspath(path))


def check_video_output(path: str | os.PathLike, size: tuple[int, int],
                       codec: str | None = None, fps: float = 30.0, *,
                       make_folder: bool = False) -> str:
    """Refuse a video :func:`write_video` could not write, before any frame is made.

    Parameters
    ----------
    path : str or path-like
        The video file, with a suffix of :data:`VIDEO_SUFFIXES` (.mpg, .mpeg and .wmv
        are refused: they change the frame rate); its folder must exist unless
        ``make_folder``.
    size : (int, int)
        Frame width and height in pixels; both must be even (OpenCV's encoders round odd
        sizes down, so the video would not match its camera), and at most
        :data:`MJPG_MOST_SIDE` with MJPG.
    codec : str, optional
        FourCC; None picks the default of :func:`write_video`, the suffix's first of
        :data:`VIDEO_CODECS`. One OpenCV cannot write there is refused naming those of
        :data:`VIDEO_CODECS` that it can.
    fps : float
        The frame rate it will be written at, which the container and codec must hold
        (:data:`FRAME_RATES`): at most 1000 frames/s in ``.avi`` and ``.flv``, 30000 in
        ``.mkv`` and ``.webm``, 60000 in ``.ogv``, 65535 with an MPEG-4 part 2 codec
        (mp4v, XVID, DIVX), at least 0.1 in ``.webm`` and ``.ogv``.
    make_folder : bool
        True: a folder that does not exist yet is accepted, for a caller that makes it
        before writing (the command line, once its outputs' folders are checked).

    Returns
    -------
    str
        The codec to use.

    Raises
    ------
    InputError
        Naming what is wrong.
    """
    suffix = Path(path).suffix.lower()
    if suffix in _UNFAITHFUL_SUFFIXES:
        raise InputError(f"{str(path)!r}: videos are not written as {suffix}: "
                         f"{_UNFAITHFUL_SUFFIXES[suffix]}; give one of "
                         f"{', '.join(VIDEO_SUFFIXES)}")
    if suffix not in VIDEO_SUFFIXES:
        raise InputError(f"{str(path)!r}: videos are written with a video container's "
                         f"suffix ({', '.join(VIDEO_SUFFIXES)}), not "
                         f"{suffix or 'without a suffix'}")
    if codec is None:
        codec = VIDEO_CODECS[suffix][0]
    if len(codec) != 4:
        raise InputError(f"codec must be a four-character code, got {codec!r}")
    width, height = size
    if width % 2 or height % 2:
        raise InputError(f"video frames must have an even width and height, got "
                         f"{width}x{height} (for {str(path)!r})")
    if codec.upper() == "MJPG" and max(width, height) > MJPG_MOST_SIDE:
        raise InputError(f"MJPG frames are at most {MJPG_MOST_SIDE} pixels wide and high "
                         f"(JPEG's sizes are 16-bit numbers), got {width}x{height} (for "
                         f"{str(path)!r})")
    folder = Path(path).parent
    if not (folder.is_dir() or make_folder):
        raise InputError(f"the folder of {str(path)!r} does not exist")
    if not positive(fps) or fps > MOST_FPS:
        raise InputError(f"the frame rate of {str(path)!r} must be a positive number of "
                         f"frames/s, at most {MOST_FPS}, got {fps!r}")
    lowest, highest = FRAME_RATES.get(suffix, (0.0, MOST_FPS))
    if fps > highest or fps < lowest:
        raise InputError(f"{str(path)!r}: a {suffix} video holds frame rates "
                         f"{f'from {lowest:g} ' if lowest else ''}up to {highest:g} frames/s "
                         f"(OpenCV writes another as a wrong rate or an unreadable file), got "
                         f"{fps:g}")
    if codec.upper() in _MPEG4_CODECS and fps > _MPEG4_MOST_FPS:
        raise InputError(f"{str(path)!r}: codec {codec!r} (MPEG-4 part 2) holds frame rates "
                         f"up to {_MPEG4_MOST_FPS:g} frames/s, got {fps:g}")
    if not _opens_writer(folder, suffix, codec, fps, size):
        others = [c for c in VIDEO_CODECS[suffix] if c != codec]
        works = [c for c in others if _opens_writer(folder, suffix, c, fps, size)]
        if works:
            raise InputError(f"OpenCV cannot write {str(path)!r} with codec {codec!r}; "
                             f"codecs it writes {suffix} with: {', '.join(works)}")
        # none opens: the frames' size or rate, not the codec
        raise InputError(f"OpenCV cannot write {str(path)!r} ({width}x{height} frames at "
                         f"{fps:g} frames/s) with codec {codec!r}"
                         + (f", nor with {', '.join(others)}" if others else ""))
    return codec


def _opens_writer(folder: Path, suffix: str, codec: str, fps: float,
                  size: tuple[int, int]) -> bool:
    """Whether OpenCV opens a writer of ``codec`` in a ``suffix`` container (known only by
    trying): on a scratch file in ``folder`` (one not made yet: a temporary folder), removed
    at once."""
    import tempfile

    if not folder.is_dir():
        with tempfile.TemporaryDirectory() as scratch:
            return _opens_writer(Path(scratch), suffix, codec, fps, size)
    probe = folder / f".eigenwalk-probe-{os.getpid()}{suffix}"
    try:
        writer = cv2.VideoWriter(_opencv_path(probe), cv2.VideoWriter_fourcc(*codec),
                                 float(fps), tuple(size), True)
        opened = writer.isOpened()
        writer.release()
    finally:
        probe.unlink(missing_ok=True)
    return opened


def write_video(path: str | os.PathLike, frames: np.ndarray, fps: float,
                codec: str | None = None) -> None:
    """Write frames to a video file with OpenCV.

    Parameters
    ----------
    path : str or path-like
        Output file, e.g. ``walk.avi`` (MJPG in AVI) or ``walk.mp4`` (MPEG-4 part 2);
        both play in common players.
    frames : ndarray, uint8, shape (T, H, W) or (T, H, W, 3) (RGB), or an iterable of
        such (H, W) or (H, W, 3) frames
        An iterable (e.g. :func:`~eigenwalk.tracking.overlay.iter_overlay`) is written
        frame by frame, so that a long video need not be held in memory.
    fps : float
        Frames per second, > 0, within what the container and codec hold (see
        :func:`check_video_output`: at most 1000 in ``.avi``).
    codec : str, optional
        FourCC; default the suffix's first of :data:`VIDEO_CODECS`: ``"mp4v"`` for
        ``.mp4`` and ``.m4v``, ``"VP80"`` for ``.webm`` and ``.ogv``, ``"FLV1"`` for
        ``.flv`` and ``"MJPG"`` (lossy) otherwise; ``"FFV1"`` in ``.avi`` is lossless
        where OpenCV's FFmpeg has it.

    Raises
    ------
    InputError
        No frames, a frame that differs from the first in shape or dtype, a bad rate, a
        container and codec OpenCV cannot write, or a file written that OpenCV cannot read
        back (the file is then left as it was).
    """
    if isinstance(frames, np.ndarray) and (
            frames.dtype != np.uint8 or frames.ndim not in (3, 4) or len(frames) == 0):
        raise InputError(f"frames must be a non-empty uint8 array (T, H, W[, 3]), got "
                         f"{frames.dtype} {frames.shape}")
    stream = iter(frames)
    first = next(stream, None)
    if first is None:
        raise InputError("frames is empty: a video needs at least one frame")
    first = np.asarray(first)
    if first.dtype != np.uint8 or first.ndim not in (2, 3) or \
            (first.ndim == 3 and first.shape[2] != 3):
        raise InputError(f"frames must be uint8 (H, W) or (H, W, 3) images, got "
                         f"{first.dtype} {first.shape}")
    height, width = first.shape[:2]
    codec = check_video_output(path, (width, height), codec, fps)

    def write(partial: Path) -> None:
        writer = cv2.VideoWriter(os.fspath(partial), cv2.VideoWriter_fourcc(*codec),
                                 float(fps), (width, height), True)
        if not writer.isOpened():
            raise InputError(f"OpenCV cannot write {str(path)!r} with codec {codec!r}")
        try:
            for index, frame in enumerate(itertools.chain([first], stream)):
                frame = np.asarray(frame)
                if frame.shape != first.shape or frame.dtype != np.uint8:
                    raise InputError(f"frame {index} is {frame.dtype} {frame.shape}, the "
                                     f"first was {first.dtype} {first.shape}")
                if frame.ndim == 2:
                    writer.write(cv2.cvtColor(frame, cv2.COLOR_GRAY2BGR))
                else:
                    writer.write(cv2.cvtColor(frame, cv2.COLOR_RGB2BGR))
        finally:
            writer.release()
        # An open writer does not promise a readable file: VP80 wrote 32x24 frames at
        # 0.3 frames/s into a .webm that OpenCV then could not open. Reading the first
        # frame back costs a few milliseconds.
        reader = cv2.VideoCapture(os.fspath(partial))
        try:
            readable = reader.isOpened() and reader.read()[0]
        finally:
            reader.release()
        if not readable:
            raise InputError(f"OpenCV wrote {str(path)!r} with codec {codec!r} at "
                             f"{width}x{height} pixels and {fps:g} frames/s but cannot read "
                             f"it back: give another codec (those of {Path(path).suffix}: "
                             f"{', '.join(VIDEO_CODECS[Path(path).suffix.lower()])})"
                             f", a larger frame size or a higher rate")

    # a stream that fails midway leaves neither a short video that looks whole nor a
    # lost earlier one
    # OpenCV picks the container from the name given, a link's too
    replace_atomically(_opencv_path(path), write, suffix=Path(path).suffix)


class VideoFrames:
    """The frames of a video file or frame array, read one at a time on each iteration.

    The file is checked when the object is made, with the errors of :func:`read_video`;
    each iteration reads it again from the start, so that a video too long for memory can
    be taken in several passes. A ``.npy`` array is memory-mapped, a ``.npz`` archive read
    whole (numpy maps no member of a zip archive).

    Parameters
    ----------
    path : str or path-like
        As :func:`read_video`.
    colour : bool
        Yield RGB (H, W, 3) frames instead of grey (H, W).

    Attributes
    ----------
    fps : float or None
        As :func:`read_video`.
    n_frames : int or None
        The number of frames of an array; the count an AVI, MP4 or MOV container states
        (which a damaged or truncated file may not reach); None for other containers,
        which estimate theirs.
    shape : (int, int)
        (H, W) of the first frame.

    Raises
    ------
    InputError, ParseError
        As :func:`read_video`.
    """

    def __init__(self, path: str | os.PathLike, colour: bool = False) -> None:
        path = Path(path)
        self.path, self.colour = path, colour
        if not path.is_file():
            raise InputError(f"video {str(path)!r} does not exist")
        self._stamp = _file_stamp(path)
        self._warned = False
        if path.suffix.lower() in (".npy", ".npz"):
            self._array = _frame_array(path)
            self.fps, self.n_frames = None, len(self._array)
            self.shape = tuple(self._array.shape[1:3])
            return
        if path.suffix and path.suffix.lower() in NOT_VIDEO_SUFFIXES:
            # FFmpeg decodes text as frames of lettering and an image as a one-frame video
            raise ParseError(f"a {path.suffix} file is not a video (give a video file, or "
                             f"frames as .npy or .npz)", path=path)
        self._array = None
        capture = self._open()
        try:
            fps = float(capture.get(cv2.CAP_PROP_FPS))
            stated = int(capture.get(cv2.CAP_PROP_FRAME_COUNT))
            ok, first = capture.read()
        finally:
            capture.release()
        if not ok:
            raise ParseError("the video has no readable frames", path=path)
        self.fps = fps if np.isfinite(fps) and fps > 0 else None
        # Only containers with a frame index state a count to trust: Matroska, WebM and
        # MPEG streams estimate theirs from a duration (40 frames were stated as 41-274).
        self.n_frames = stated if path.suffix.lower() in _COUNTED_CONTAINERS \
            and stated > 0 else None
        self.shape = tuple(first.shape[:2])

    def _open(self):
        capture = cv2.VideoCapture(_opencv_path(self.path))
        if not capture.isOpened():
            raise ParseError("OpenCV cannot open this video", path=self.path)
        return capture

    def __iter__(self) -> Iterator[np.ndarray]:
        """Frames as uint8 (H, W), or (H, W, 3) RGB with ``colour``.

        Warns
        -----
        UserWarning
            At the end of a video of fewer frames than :attr:`n_frames` (once).

        Raises
        ------
        ParseError
            When the file has changed since the object was made (another pass would
            read other frames, or a memory-mapped array cut short would crash).
        """
        if _file_stamp(self.path) != self._stamp:
            raise ParseError("the video changed on disk while it was being read (its size, "
                             "modification time or inode differ from when it was opened)",
                             path=self.path)
        if self._array is not None:
            yield from (_levels(frame, self.colour) for frame in self._array)
            return
        code = cv2.COLOR_BGR2RGB if self.colour else cv2.COLOR_BGR2GRAY
        capture = self._open()
        read = 0
        try:
            while True:
                ok, frame = capture.read()
                if not ok:
                    break
                read += 1
                yield cv2.cvtColor(frame, code)
        finally:
            capture.release()
        if not read:
            raise ParseError("the video has no readable frames", path=self.path)
        # Decoding stops at the first frame it cannot read, a damaged or truncated file.
        if self.n_frames is not None and self.n_frames > read and not self._warned:
            self._warned = True
            warn(f"{self.path}: {read} frames decoded of the {self.n_frames} the "
                 f"container states (damaged or truncated?)")


def _file_stamp(path: Path) -> tuple[int, int, int]:
    """What changes when a file is rewritten: (inode, size, modification time in ns)."""
    info = path.stat()
    return info.st_ino, info.st_size, info.st_mtime_ns


def iter_video(path: str | os.PathLike, colour: bool = False) -> Iterator[np.ndarray]:
    """The frames of :func:`read_video`, one at a time, in one pass (a
    :class:`VideoFrames` reader takes several: the track command's median, track and
    overlay).

    Parameters
    ----------
    path : str or path-like
    colour : bool
        As :func:`read_video`.

    Returns
    -------
    iterator of ndarray, shape (H, W) or (H, W, 3), uint8
        The file is checked at once, the frames read as they are taken.

    Raises
    ------
    InputError, ParseError
        As :func:`read_video`.
    """
    return iter(VideoFrames(path, colour))


def read_video(path: str | os.PathLike,
               colour: bool = False) -> tuple[np.ndarray, float | None]:
    """Read every frame of a video file, or frames saved as a numpy array.

    Parameters
    ----------
    path : str or path-like
        A video file OpenCV reads, a ``.npy`` array (T, H, W) or (T, H, W, 3) RGB, or a
        ``.npz`` holding such an array under ``frames``.
    colour : bool
        Return RGB (T, H, W, 3) instead of grey (T, H, W).

    Returns
    -------
    frames : ndarray, uint8
    fps : float or None
        The frame rate the container states; None for arrays, which record none, and when
        the container states no positive, finite rate.

    Raises
    ------
    InputError
        For a missing file.
    ParseError
        For a file of a non-video kind (.txt, .png, .json, ...), one OpenCV cannot open,
        and a frame array of floats within (0, 1] (not all whole levels) or with values
        far outside the 0-255 scale (16-bit levels).

    Warns
    -----
    UserWarning
        When fewer frames decode than an AVI, MP4 or MOV container states (damaged or
        truncated; other containers estimate their count).

    See Also
    --------
    iter_video : the frames one at a time, for videos too long for memory.
    """
    video = VideoFrames(path, colour)
    if video.n_frames is None:
        return np.stack(list(video)), video.fps
    # filled in place where the count is known: a list of frames stacked at the end
    # would hold the video twice
    out = np.empty((video.n_frames,) + video.shape + ((3,) if colour else ()), np.uint8)
    extra, read = [], 0
    for read, frame in enumerate(video, 1):
        if read <= len(out):
            out[read - 1] = frame
        else:               # a container that stated too few
            extra.append(frame)
    return (np.concatenate([out, np.stack(extra)]) if extra else out[:read]), video.fps


#: Frames of an array checked at a time, so that the checks take no copy of it whole.
_CHECK_BLOCK = 64


def _frame_array(path: Path) -> np.ndarray:
    """The checked (T, H, W) or (T, H, W, 3) frame array of a .npy (mapped) or .npz file."""
    if path.suffix.lower() == ".npz":
        frames = read_npz_arrays(path, ARCHIVES["video"][0])["frames"]
    else:
        frames = read_npy(path, mmap_mode="r")
    if frames.ndim not in (3, 4) or (frames.ndim == 4 and frames.shape[-1] != 3) \
            or len(frames) == 0:
        raise ParseError(f"frames must have shape (T, H, W) or (T, H, W, 3), got "
                         f"{frames.shape}", path=path)
    if frames.dtype.kind not in "uif":
        raise ParseError(f"frames must hold numbers (grey levels), got dtype {frames.dtype}",
                         path=path)
    if frames.dtype == np.uint8:
        return frames
    blocks = [frames[i:i + _CHECK_BLOCK] for i in range(0, len(frames), _CHECK_BLOCK)]
    for start, block in zip(range(0, len(frames), _CHECK_BLOCK), blocks):
        if not np.isfinite(block).all():
            bad = tuple(int(i) for i in np.argwhere(~np.isfinite(block))[0])
            bad = (bad[0] + start,) + bad[1:]
            raise ParseError(f"frames must be finite grey levels; frames{list(bad)} = "
                             f"{frames[bad]}", path=path)
    problem = grey_level_problem(blocks, frames.dtype, "frames", plural=True)
    if problem:
        raise ParseError(problem, path=path)
    return frames


def _levels(frame: np.ndarray, colour: bool) -> np.ndarray:
    """One frame of a checked array as uint8 grey (H, W) or RGB (H, W, 3), in memory."""
    frame = np.clip(np.round(frame), 0, 255).astype(np.uint8) if frame.dtype != np.uint8 \
        else np.array(frame)
    if colour and frame.ndim == 2:
        return np.repeat(frame[..., None], 3, axis=-1)
    if not colour and frame.ndim == 3:
        return cv2.cvtColor(frame, cv2.COLOR_RGB2GRAY)
    return frame


def write_truth(path: str | os.PathLike, truth: Truth, camera: Camera,
                metadata: dict | None = None) -> None:
    """Write the ground truth and the camera as JSON (format ``eigenwalk-truth``, v1).

    The file is one object: ``format``, ``format_version``, ``fps``, ``n_frames``,
    ``angle_names`` / ``marker_names`` / ``limb_names``, ``camera`` (as
    :meth:`~eigenwalk.body.Camera.to_dict`), ``metadata``, and per-frame lists
    ``frame_numbers`` (T), ``angles`` (T, 19, radians), ``translation`` (T, 3, metres),
    ``rotation`` (T, 3, radians, the AMC root's rx, ry, rz), ``markers`` (T, 15, 3,
    metres), ``markers_2d`` (T, 15, 2, pixels; null for a marker at or behind the
    camera) and ``visibility`` (T, 10, fractions, one per ``LIMB_NAMES``). On reading,
    ``angle_names`` and ``marker_names`` give the columns' order (default eigenwalk's),
    ``limb_names`` must be eigenwalk's, ``n_frames`` and ``metadata`` may be missing,
    null in any series but ``frame_numbers`` is an unknown value (NaN), and other fields,
    the ``NaN`` and ``Infinity`` tokens and numbers beyond the range of a float are
    refused (the metadata's keys are free). A non-finite value (NaN, or the infinite
    pixel of a marker in the camera's plane) is written as null. Writing and reading keep
    one set of rules (:func:`read_truth` refuses no file this writes): every series has
    one entry per frame of its shape, the frame numbers are whole numbers from 0 to 2^53,
    the visibility fractions in [0, 1] or unknown, ``fps`` a positive number and
    ``limb_names`` eigenwalk's. The metadata's
    ``colour`` says whether the video is RGB (:func:`load_rendering`), and its ``body``
    and ``limb_lengths`` which body it was rendered with (``track`` and ``evaluate``
    warn of another).

    Parameters
    ----------
    path : str or path-like
    truth : Truth
    camera : Camera
    metadata : dict, optional
        JSON-serialisable notes (how the video was made).

    Raises
    ------
    InputError
        For a truth that breaks the rules above (a fractional frame number, a NaN rate,
        a series of another shape, ...), naming the field, before the file is written.
    """
    if not isinstance(truth, Truth):
        raise InputError(f"truth must be an eigenwalk.render.Truth, got {type(truth).__name__}")
    if not isinstance(camera, Camera):
        raise InputError(f"camera must be an eigenwalk.body.Camera, got "
                         f"{type(camera).__name__}")
    if metadata is not None and not isinstance(metadata, dict):
        raise InputError(f"metadata must be a dict (a JSON object), got "
                         f"{type(metadata).__name__}")
    # checked as the file will hold them: a non-finite value is null, read as NaN
    arrays = {key: real_array(getattr(truth, key), f"truth.{key}") for key in _TRUTH_SHAPES}
    arrays = {key: np.where(np.isfinite(value), value, np.nan) for key, value in arrays.items()}
    problem = _truth_problem(arrays, truth.fps, truth.limb_names)
    if problem:
        raise InputError(f"the truth for {str(path)!r} cannot be written: {problem}")
    data = {"format": TRUTH_FORMAT, "format_version": TRUTH_FORMAT_VERSION,
            "fps": truth.fps, "n_frames": truth.n_frames,
            "angle_names": list(truth.angle_names), "marker_names": list(truth.marker_names),
            "limb_names": list(truth.limb_names), "camera": camera.to_dict(),
            "frame_numbers": truth.frame_numbers.tolist(),
            "angles": truth.angles.tolist(), "translation": truth.translation.tolist(),
            "rotation": truth.rotation.tolist(), "markers": truth.markers.tolist(),
            "markers_2d": truth.markers_2d.tolist(), "visibility": truth.visibility.tolist(),
            "metadata": metadata or {}}
    # the fields are eigenwalk.evaluate.TRUTH_FIELDS, which the readers take
    try:
        text = _json.dumps(data)
    except TypeError as error:      # the metadata's values
        raise InputError(f"metadata must be JSON-serialisable: {error}") from None
    write_text_atomically(path, text + "\n")


_TRUTH_SHAPES = {"angles": (len(BODY_ANGLES),), "translation": (3,), "rotation": (3,),
                 "markers": (len(MARKER_NAMES), 3), "markers_2d": (len(MARKER_NAMES), 2),
                 "visibility": (len(LIMB_NAMES),), "frame_numbers": ()}


def _truth_problem(arrays: dict[str, np.ndarray], fps, limb_names) -> str | None:
    """What breaks the rules of a truth file (see :func:`write_truth`), naming the field,
    or None: :func:`write_truth` refuses to write (InputError) and :func:`read_truth` to
    read (ParseError) by these same rules.

    Parameters
    ----------
    arrays : dict
        The series of ``_TRUTH_SHAPES`` as float arrays, as the file holds them: NaN
        for an unknown value (null).
    fps, limb_names
        As given or read.
    """
    if not isinstance(limb_names, (list, tuple)) or tuple(limb_names) != LIMB_NAMES:
        return f"limb_names {limb_names!r} differ from this eigenwalk's {LIMB_NAMES!r}"
    n = None
    for key, shape in _TRUTH_SHAPES.items():
        value = arrays[key]
        if value.ndim == 0:
            return f"field {key!r} must be a list, one entry per frame, got a number"
        n = len(value) if n is None else n
        if value.shape != (n,) + shape:
            return f"field {key!r} has shape {value.shape}, expected ({n},) + {shape}"
        if key == "frame_numbers" and not (
                np.all(value == np.round(value))
                and np.all((value >= 0) & (value <= _MOST_FRAME_NUMBER))):
            return "field 'frame_numbers' must be whole numbers from 0 to 2^53"
        # NaN (null) is an unknown visibility
        if key == "visibility" and np.any((value < 0) | (value > 1)):
            return "field 'visibility' must hold fractions in [0, 1] (or null, unknown)"
    if not positive(fps):
        return f"field 'fps' must be a positive number, got {fps!r}"
    return None


def read_truth(path: str | os.PathLike) -> tuple[Truth, Camera, dict]:
    """Read a truth file written by :func:`write_truth`.

    Parameters
    ----------
    path : str or path-like
        The truth JSON file.

    Returns
    -------
    truth : Truth
    camera : Camera
    metadata : dict

    Raises
    ------
    ParseError
        For a file that breaks the rules :func:`write_truth` keeps, naming the field.
    """
    path = Path(path)
    data = _json.read(path, "truth file")
    if not isinstance(data, dict) or data.get("format") != TRUTH_FORMAT:
        raise ParseError(f"not an {TRUTH_FORMAT} file (format "
                         f"{data.get('format') if isinstance(data, dict) else None!r})", path=path)
    _json.check_version(data, TRUTH_FORMAT_VERSION, path)
    _json.check_fields(data, TRUTH_FIELDS, "truth file", path,
                       required=("fps", "camera", *_TRUTH_SHAPES))
    # null is an unknown value (a marker behind the camera has no pixel), written as
    # such; a frame number is never unknown
    arrays = {key: _json.number_array(data[key], f"field {key!r}", path,
                                      nulls=key != "frame_numbers") for key in _TRUTH_SHAPES}
    problem = _truth_problem(arrays, data["fps"], data.get("limb_names", list(LIMB_NAMES)))
    if problem:
        raise ParseError(problem, path=path)
    arrays["frame_numbers"] = arrays["frame_numbers"].astype(np.int64)
    check_n_frames(data, len(arrays["frame_numbers"]), path)
    # angle_names and marker_names give the columns' order, as for evaluate and --init
    in_body_order(arrays, data, path)
    camera = Camera.from_dict(data["camera"], source=str(path))
    metadata = data.get("metadata", {})
    if not isinstance(metadata, dict):
        raise ParseError(f"field 'metadata' must be a JSON object, got "
                         f"{type(metadata).__name__}", path=path)
    return Truth(fps=float(data["fps"]), **arrays), camera, dict(metadata)


def load_rendering(video: str | os.PathLike, truth: str | os.PathLike) -> Rendering:
    """Read a video and its truth file back into a :class:`Rendering`.

    Parameters
    ----------
    video : str or path-like
        The video written by :func:`write_video` (or ``Rendering.save``).
    truth : str or path-like
        Its truth JSON file.
    """
    truth_, camera, metadata = read_truth(truth)
    frames, _ = read_video(video, colour=bool(metadata.get("colour", False)))
    if len(frames) != truth_.n_frames:
        raise ParseError(f"the video has {len(frames)} frames, the truth "
                         f"{truth_.n_frames}", path=video)
    if frames.shape[2:0:-1] != camera.size:
        raise ParseError(f"the video is {frames.shape[2]}x{frames.shape[1]}, the camera "
                         f"{camera.size[0]}x{camera.size[1]}", path=video)
    return Rendering(frames=frames, truth=truth_, camera=camera, metadata=metadata)
