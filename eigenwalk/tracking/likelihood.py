"""The limb-mixture likelihood p(I_t | phi_t) of the paper (eqs 10-13), vectorised.

For particle i and limb j, a fixed set of n_s surface samples (drawn once, uniform on the
lateral surface, in limb coordinates) is placed with the particle's limb transforms at t
(pixels x_t) and with its previous state's at t-1 (pixels x_{t-1}). Then

* a sample is *visible* when its outward normal faces the camera centre, no other limb's
  cone (a tapered cylinder with the limb's proximal and distal radii, lateral surface)
  crosses the segment from the camera centre to it (a depth test by ray-cone
  intersection), it lies in front of the camera, and both x_t and x_{t-1} fall inside the
  image, 0 <= x <= W - 1 and 0 <= y <= H - 1 (off-image samples count as not visible: they
  add nothing to E_j and lower the visible fraction);
* the limb is *hidden* when fewer than ``min_visible`` of its front-facing samples are
  visible (or none is);
* E_j = (n_s / n_vis) * sum over visible samples of (I_t(x_t) - A(x_{t-1}))^2, the paper's
  sum over n_s points of the projected region estimated from the visible ones (grey levels
  squared; images sampled bilinearly); A is I_{t-1} or, with anchoring, a blend of it with a
  per-sample template (below). With ``normalise=True`` E_j is divided by n_s (the mean
  squared difference), which tempers a likelihood that would otherwise be as peaked as n_s
  independent pixels;
* alpha_j is the angle between the limb axis and the image plane, measured against the
  viewing ray to the limb's midpoint, and sigma_j = sigma / max(cos alpha_j, cos_floor)
  grows as the limb turns edge-on;
* log p_image_j = -E_j / (2 sigma_j^2) - log(sqrt(2 pi) sigma_j) (eq 11);
* q_j = cos alpha_j, or 0 for a hidden limb, and p_j = q_j p_image_j + (1 - q_j) p_occluded
  (eq 12), combined in log space; log p(I_t | phi_t) = sum_j log p_j (eq 13).

p_occluded is the image density of a face-on limb whose samples differ by ``occluded_z``
standard deviations each: log p_occluded = -n_eff z^2 / 2 - log(sqrt(2 pi) sigma) with
n_eff = 1 when normalised, n_s otherwise.

Appearance anchoring (an option beyond the paper, off by default): the paper compares
each frame with the previous one only, so errors can accumulate. With ``anchor = w > 0``
the comparison value of a sample that was visible in the reference state (the
initialisation) is w * template + (1 - w) * I_{t-1}(x_{t-1}), where the template holds the
sample's grey level in the reference frame.

Everything runs over (particles x limbs x samples) arrays in chunks of ``chunk`` particles
to bound memory; the occlusion test first discards limb pairs whose bounding spheres
cannot overlap as seen from the camera (a conservative test, so results are unchanged).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import InputError

__all__ = ["LikelihoodParams", "LimbMixtureLikelihood", "check_frame", "ray_cone_hits"]

_HALF_LOG_2PI = 0.5 * np.log(2.0 * np.pi)
#: A hit at s >= 1 - _END_TOL of the camera-to-sample segment is the sample itself.
_END_TOL = 1e-9


@dataclass(frozen=True)
class LikelihoodParams:
    """Settings of :class:`LimbMixtureLikelihood`.

    Attributes
    ----------
    sigma : float
        Face-on standard deviation of a grey-level difference, grey levels (0-255 scale).
    cos_floor : float
        sigma_j = sigma / max(cos alpha_j, cos_floor), 0 < cos_floor <= 1.
    occluded_z : float
        Sets p_occluded (see the module notes), standard deviations per sample.
    min_visible : float
        A limb with a smaller visible fraction of its front-facing samples is hidden
        (q_j = 0), in [0, 1].
    normalise : bool
        Divide E_j by n_s (mean instead of sum of squared differences).
    anchor : float
        Weight of the initial appearance template, in [0, 1]; 0 is the paper's model.
    chunk : int
        Particles per vectorised block (memory grows linearly with it).
    """

    sigma: float = 10.0
    cos_floor: float = 0.2
    occluded_z: float = 1.5
    min_visible: float = 0.25
    normalise: bool = True
    anchor: float = 0.0
    chunk: int = 512

    def __post_init__(self) -> None:
        if not np.isfinite(self.sigma) or self.sigma <= 0:
            raise InputError(f"LikelihoodParams.sigma must be > 0 grey levels, got {self.sigma!r}")
        if not 0 < self.cos_floor <= 1:
            raise InputError(f"LikelihoodParams.cos_floor must be in (0, 1], got "
                             f"{self.cos_floor!r}")
        if not np.isfinite(self.occluded_z) or self.occluded_z < 0:
            raise InputError(f"LikelihoodParams.occluded_z must be >= 0, got "
                             f"{self.occluded_z!r}")
        if not 0 <= self.min_visible <= 1:
            raise InputError(f"LikelihoodParams.min_visible must be in [0, 1], got "
                             f"{self.min_visible!r}")
        if not 0 <= self.anchor <= 1:
            raise InputError(f"LikelihoodParams.anchor must be in [0, 1], got {self.anchor!r}")
        if int(self.chunk) != self.chunk or self.chunk < 1:
            raise InputError(f"LikelihoodParams.chunk must be an integer >= 1, got "
                             f"{self.chunk!r}")


def check_frame(frame, size: tuple[int, int], name: str = "frame") -> np.ndarray:
    """Validate one grey frame and return it as float64 grey levels.

    Parameters
    ----------
    frame : ndarray, shape (H, W)
        uint8 (0-255) or floating grey levels on the same scale.
    size : (int, int)
        Expected (width, height), the camera's image size.
    name : str
        Used in the error message.

    Returns
    -------
    ndarray, shape (H, W), float64
    """
    width, height = size
    if not isinstance(frame, np.ndarray):
        raise InputError(f"{name} must be a numpy array, got {type(frame).__name__}")
    if frame.dtype != np.uint8 and not np.issubdtype(frame.dtype, np.floating):
        raise InputError(f"{name} must be uint8 or floating grey levels, got dtype {frame.dtype}")
    if frame.ndim != 2:
        raise InputError(f"{name} must be a grey (H, W) = ({height}, {width}) image, got shape "
                         f"{frame.shape}; convert colour video to grey first")
    if frame.shape != (height, width):
        raise InputError(f"{name} has shape {frame.shape} but the camera expects (H, W) = "
                         f"({height}, {width})")
    out = frame.astype(np.float64)
    if not np.isfinite(out).all():
        raise InputError(f"{name} contains NaN or infinite values")
    return out


def ray_cone_hits(origin: np.ndarray, direction: np.ndarray, length: float, r0: float,
                  r1: float) -> np.ndarray:
    """Whether segments origin + s direction, 0 < s < 1, cross a cone's lateral surface.

    The cone (a tapered cylinder) is in its own coordinates: axis +z from 0 to ``length``,
    radius r0 at z = 0 and r1 at z = length.

    Parameters
    ----------
    origin : ndarray, shape (..., 3)
    direction : ndarray, shape (..., 3)
        Segment end minus origin.
    length, r0, r1 : float
        Metres, > 0.

    Returns
    -------
    ndarray of bool, shape (...)
    """
    origin = np.asarray(origin, dtype=np.float64)
    direction = np.asarray(direction, dtype=np.float64)
    return _cone_hits(origin[..., 0], origin[..., 1], origin[..., 2], direction[..., 0],
                      direction[..., 1], direction[..., 2], length, r0, r1)


def _cone_hits(ox, oy, oz, dx, dy, dz, length: float, r0: float, r1: float) -> np.ndarray:
    """:func:`ray_cone_hits` on separate coordinate arrays (broadcasting together)."""
    kappa = (r1 - r0) / length
    radius0 = r0 + kappa * oz
    a = dx * dx + dy * dy - kappa * kappa * dz * dz
    b = 2.0 * (ox * dx + oy * dy - kappa * dz * radius0)
    c = ox * ox + oy * oy - radius0 * radius0
    disc = b * b - 4.0 * a * c
    hit = np.zeros(disc.shape, dtype=bool)
    # Only segments whose line meets the cone's surface need their roots.
    real = np.flatnonzero(disc >= 0)
    if real.size == 0:
        return hit
    a, b, c, oz, dz = (np.broadcast_to(v, hit.shape).ravel()[real] for v in (a, b, c, oz, dz))
    disc = disc.ravel()[real]
    root = np.sqrt(disc)
    linear = np.abs(a) < 1e-14
    with np.errstate(divide="ignore", invalid="ignore"):
        safe_a = np.where(linear, 1.0, a)
        s1 = np.where(linear, -c / np.where(b == 0, np.inf, b), (-b - root) / (2.0 * safe_a))
        s2 = np.where(linear, np.nan, (-b + root) / (2.0 * safe_a))
    found = np.zeros(real.size, dtype=bool)
    for s in (s1, s2):
        z = oz + s * dz
        with np.errstate(invalid="ignore"):
            found |= (s > 0) & (s < 1.0 - _END_TOL) & (z >= 0) & (z <= length)
    hit.ravel()[real[found]] = True
    return hit


def _bilinear(image: np.ndarray, u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Bilinear samples of image at (u, v) inside [0, W-1] x [0, H-1] (caller masks)."""
    height, width = image.shape
    x0 = np.clip(np.floor(u), 0, width - 2).astype(np.intp)
    y0 = np.clip(np.floor(v), 0, height - 2).astype(np.intp)
    fx = u - x0
    fy = v - y0
    flat = image.ravel()
    index = y0 * width + x0
    top = flat[index] * (1.0 - fx) + flat[index + 1] * fx
    bottom = flat[index + width] * (1.0 - fx) + flat[index + width + 1] * fx
    return top * (1.0 - fy) + bottom * fy


class LimbMixtureLikelihood:
    """Vectorised limb-mixture likelihood of image pairs given limb transforms.

    Parameters
    ----------
    points, normals : ndarray, shape (L, n_s, 3)
        Surface samples and unit outward normals in limb coordinates.
    lengths : ndarray, shape (L,)
        Limb lengths, metres (limb axis +z from 0 to length).
    radii : ndarray, shape (L, 2)
        Proximal and distal radii, metres.
    K, R, t : ndarray, shapes (3, 3), (3, 3), (3,)
        Pinhole camera: pixel ~ K (R X + t); K's last row must be (0, 0, 1).
    size : (int, int)
        Image (width, height), pixels.
    params : LikelihoodParams, optional

    See Also
    --------
    LimbMixtureLikelihood.from_body : samples and geometry from a Body and a Camera.
    """

    def __init__(self, points, normals, lengths, radii, K, R, t, size,
                 params: LikelihoodParams | None = None) -> None:
        points = np.asarray(points, dtype=np.float64)
        normals = np.asarray(normals, dtype=np.float64)
        if points.ndim != 3 or points.shape[-1] != 3 or normals.shape != points.shape:
            raise InputError(f"points and normals must both have shape (L, n_s, 3), got "
                             f"{points.shape} and {normals.shape}")
        n_limbs = points.shape[0]
        lengths = np.asarray(lengths, dtype=np.float64)
        radii = np.asarray(radii, dtype=np.float64)
        if lengths.shape != (n_limbs,) or radii.shape != (n_limbs, 2):
            raise InputError(f"lengths must be ({n_limbs},) and radii ({n_limbs}, 2), got "
                             f"{lengths.shape} and {radii.shape}")
        if (lengths <= 0).any() or (radii <= 0).any():
            raise InputError("limb lengths and radii must be > 0")
        K = np.asarray(K, dtype=np.float64)
        if K.shape != (3, 3) or not np.allclose(K[2], [0.0, 0.0, 1.0]):
            raise InputError(f"K must be a (3, 3) intrinsic matrix with last row (0, 0, 1), "
                             f"got {K.tolist()}")
        self.points = points
        self.normals = normals
        self.lengths = lengths
        self.radii = radii
        self.K = K
        self.R = np.asarray(R, dtype=np.float64).reshape(3, 3)
        self.t = np.asarray(t, dtype=np.float64).reshape(3)
        self.size = (int(size[0]), int(size[1]))
        self.params = LikelihoodParams() if params is None else params
        self.center = -self.R.T @ self.t
        self._KR = self.K @ self.R
        self._Kt = self.K @ self.t
        self._points_t = np.ascontiguousarray(np.swapaxes(points, 1, 2))  # (L, 3, n)
        self._normal_dot_point = np.einsum("lsk,lsk->ls", normals, points)
        middle = np.zeros((n_limbs, 3))
        middle[:, 2] = 0.5 * lengths
        # Bounding spheres about the axis midpoints: of the samples (the occluded side)
        # and of the cone (the occluding side).
        self._middle = middle
        self._sample_reach = np.linalg.norm(points - middle[:, None, :], axis=-1).max(axis=1)
        self._cone_reach = np.hypot(0.5 * lengths, radii.max(axis=1))
        self.template: np.ndarray | None = None

    @classmethod
    def from_body(cls, body, camera, n_samples: int = 64, rng=None,
                  params: LikelihoodParams | None = None) -> LimbMixtureLikelihood:
        """Build from an :class:`eigenwalk.body.Body` and an :class:`eigenwalk.body.Camera`.

        Parameters
        ----------
        body : eigenwalk.body.Body
        camera : eigenwalk.body.Camera
        n_samples : int
            Surface samples per limb, n_s.
        rng : numpy.random.Generator, int or None
            Draws the samples.
        params : LikelihoodParams, optional
        """
        if int(n_samples) != n_samples or n_samples < 1:
            raise InputError(f"n_samples must be an integer >= 1, got {n_samples!r}")
        samples = body.surface_samples(int(n_samples), rng)
        return cls(samples.points, samples.normals, body.limb_lengths, body.limb_radii,
                   camera.K, camera.R, camera.t, camera.size, params)

    # ------------------------------------------------------------------ geometry
    @property
    def n_limbs(self) -> int:
        """L."""
        return self.points.shape[0]

    @property
    def n_samples(self) -> int:
        """n_s, surface samples per limb."""
        return self.points.shape[1]

    @property
    def log_p_occluded(self) -> float:
        """log p_occluded (see the module notes)."""
        p = self.params
        n_eff = 1 if p.normalise else self.n_samples
        return -0.5 * n_eff * p.occluded_z ** 2 - np.log(p.sigma) - _HALF_LOG_2PI

    def _check_transforms(self, transforms: np.ndarray, name: str) -> np.ndarray:
        transforms = np.asarray(transforms, dtype=np.float64)
        if transforms.ndim != 4 or transforms.shape[1:] != (self.n_limbs, 4, 4):
            raise InputError(f"{name} must have shape (n, {self.n_limbs}, 4, 4), got "
                             f"{transforms.shape}")
        return transforms

    def _project(self, transforms: np.ndarray):
        """Pixels u, v, depth and world points of every sample: (c, L, n) and (c, L, 3, n)."""
        rotation = transforms[:, :, :3, :3]
        offset = transforms[:, :, :3, 3]
        world = rotation @ self._points_t + offset[..., None]
        image = np.einsum("ab,clbn->clan", self._KR, world) + self._Kt[:, None]
        depth = image[:, :, 2]
        with np.errstate(divide="ignore", invalid="ignore"):
            u = image[:, :, 0] / depth
            v = image[:, :, 1] / depth
        return u, v, depth, world

    def _inside(self, u, v, depth) -> np.ndarray:
        width, height = self.size
        return (depth > 0) & (u >= 0) & (u <= width - 1) & (v >= 0) & (v <= height - 1)

    def _front_facing(self, transforms: np.ndarray) -> np.ndarray:
        rotation = transforms[:, :, :3, :3]
        offset = transforms[:, :, :3, 3]
        center_local = np.einsum("clba,clb->cla", rotation, self.center - offset)
        facing = np.einsum("lsa,cla->cls", self.normals, center_local) - self._normal_dot_point
        return facing > 0

    def _occluded(self, transforms: np.ndarray, world: np.ndarray) -> np.ndarray:
        """(c, L, n) bool: the segment camera -> sample crosses another limb's cone."""
        n_chunk, n_limbs = transforms.shape[:2]
        rotation = transforms[:, :, :3, :3]
        offset = transforms[:, :, :3, 3]
        middle = (rotation @ self._middle[:, :, None])[..., 0] + offset
        to_middle = middle - self.center
        distance = np.linalg.norm(to_middle, axis=-1)
        direction = to_middle / distance[..., None]
        # Half-angles of the spheres seen from the camera; pi when the camera is inside.
        with np.errstate(invalid="ignore", divide="ignore"):
            half_j = np.where(distance > self._sample_reach,
                              np.arcsin(np.minimum(self._sample_reach / distance, 1.0)), np.pi)
            half_k = np.where(distance > self._cone_reach,
                              np.arcsin(np.minimum(self._cone_reach / distance, 1.0)), np.pi)
        cos_between = np.clip(np.einsum("cja,cka->cjk", direction, direction), -1.0, 1.0)
        between = np.arccos(cos_between)
        margin = 1e-9
        candidate = (between <= half_j[:, :, None] + half_k[:, None, :] + margin) \
            & ((distance - self._cone_reach)[:, None, :]
               < (distance + self._sample_reach)[:, :, None] + margin)
        candidate[:, np.arange(n_limbs), np.arange(n_limbs)] = False
        occluded = np.zeros((n_chunk, n_limbs, self.n_samples), dtype=bool)
        for k in range(n_limbs):
            particle, limb = np.nonzero(candidate[:, :, k])
            if particle.size == 0:
                continue
            rot_k = rotation[particle, k]
            off_k = offset[particle, k]
            local = np.swapaxes(rot_k, 1, 2) @ (world[particle, limb] - off_k[..., None])
            origin = np.einsum("pba,pb->pa", rot_k, self.center - off_k)[..., None]
            local -= origin  # now the segment directions, (p, 3, n)
            hit = _cone_hits(origin[:, 0], origin[:, 1], origin[:, 2], local[:, 0],
                             local[:, 1], local[:, 2], self.lengths[k], self.radii[k, 0],
                             self.radii[k, 1])
            occluded[particle, limb] |= hit
        return occluded

    def _cos_alpha(self, transforms: np.ndarray) -> np.ndarray:
        axis = transforms[:, :, :3, 2]
        middle = transforms[:, :, :3, 3] + axis * (0.5 * self.lengths)[:, None]
        view = middle - self.center
        view /= np.linalg.norm(view, axis=-1, keepdims=True)
        sine = np.abs(np.sum(axis * view, axis=-1)) / np.linalg.norm(axis, axis=-1)
        return np.sqrt(np.clip(1.0 - sine * sine, 0.0, 1.0))

    def visibility(self, transforms: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Visible and front-facing samples at one set of transforms (image bounds included).

        Parameters
        ----------
        transforms : ndarray, shape (n, L, 4, 4)

        Returns
        -------
        visible, front : ndarray of bool, shape (n, L, n_s)
        """
        transforms = self._check_transforms(transforms, "transforms")
        u, v, depth, world = self._project(transforms)
        front = self._front_facing(transforms)
        tested = front & self._inside(u, v, depth)
        return tested & ~self._occluded(transforms, world), front

    # ------------------------------------------------------------------ template
    def set_template(self, transforms: np.ndarray, frame: np.ndarray) -> np.ndarray:
        """Record the grey level of every visible sample at a reference state.

        Parameters
        ----------
        transforms : ndarray, shape (L, 4, 4)
            The reference state's limb transforms (e.g. the initial state).
        frame : ndarray, shape (H, W)
            The reference frame.

        Returns
        -------
        ndarray, shape (L, n_s)
            The template; NaN for samples not visible there.
        """
        transforms = self._check_transforms(np.asarray(transforms)[None], "transforms[None]")
        image = check_frame(frame, self.size)
        u, v, depth, world = self._project(transforms)
        tested = self._front_facing(transforms) & self._inside(u, v, depth)
        visible = tested & ~self._occluded(transforms, world)
        values = np.where(visible, _bilinear(image, np.where(visible, u, 0.0),
                                             np.where(visible, v, 0.0)), np.nan)
        self.template = values[0]
        return self.template

    # ------------------------------------------------------------------ likelihood
    def per_limb(self, transforms: np.ndarray, transforms_prev: np.ndarray, frame: np.ndarray,
                 frame_prev: np.ndarray) -> dict[str, np.ndarray]:
        """Every per-limb quantity of eqs 10-13 (for inspection and tests).

        Parameters
        ----------
        transforms, transforms_prev : ndarray, shape (n, L, 4, 4)
            Limb transforms of each particle at t and of its previous state at t-1.
        frame, frame_prev : ndarray, shape (H, W)
            I_t and I_{t-1}.

        Returns
        -------
        dict
            ``energy`` E_j, ``n_visible``, ``hidden``, ``cos_alpha``, ``q``,
            ``log_p`` (log p_j); each of shape (n, L).
        """
        out = self._evaluate(transforms, transforms_prev, frame, frame_prev, details=True)
        return out

    def __call__(self, transforms: np.ndarray, transforms_prev: np.ndarray, frame: np.ndarray,
                 frame_prev: np.ndarray) -> np.ndarray:
        """log p(I_t | phi_t) for every particle.

        Parameters
        ----------
        transforms, transforms_prev : ndarray, shape (n, L, 4, 4)
            Limb transforms of each particle at t and of its previous state at t-1.
        frame, frame_prev : ndarray, shape (H, W)
            I_t and I_{t-1}: uint8 or floating grey levels, the camera's size.

        Returns
        -------
        ndarray, shape (n,)
        """
        return self._evaluate(transforms, transforms_prev, frame, frame_prev, details=False)

    def _evaluate(self, transforms, transforms_prev, frame, frame_prev, details: bool):
        transforms = self._check_transforms(transforms, "transforms")
        transforms_prev = self._check_transforms(transforms_prev, "transforms_prev")
        if transforms.shape != transforms_prev.shape:
            raise InputError(f"transforms has shape {transforms.shape} but transforms_prev has "
                             f"{transforms_prev.shape}")
        image = check_frame(frame, self.size, "frame")
        image_prev = check_frame(frame_prev, self.size, "frame_prev")
        n = transforms.shape[0]
        keys = ("energy", "n_visible", "hidden", "cos_alpha", "q", "log_p")
        parts = {key: [] for key in keys}
        total = np.empty(n)
        step = self.params.chunk
        for start in range(0, n, step):
            block = self._block(transforms[start:start + step],
                                transforms_prev[start:start + step], image, image_prev)
            total[start:start + step] = block["log_p"].sum(axis=1)
            if details:
                for key in keys:
                    parts[key].append(block[key])
        if details:
            return {key: np.concatenate(value) if value else np.empty((0, self.n_limbs))
                    for key, value in parts.items()}
        return total

    def _block(self, transforms, transforms_prev, image, image_prev) -> dict[str, np.ndarray]:
        p = self.params
        u, v, depth, world = self._project(transforms)
        u_prev, v_prev, depth_prev, _ = self._project(transforms_prev)
        front = self._front_facing(transforms)
        tested = front & self._inside(u, v, depth) & self._inside(u_prev, v_prev, depth_prev)
        visible = tested & ~self._occluded(transforms, world)
        # Sample the images at visible samples only, then sum per (particle, limb).
        index = np.flatnonzero(visible)
        now = _bilinear(image, u.ravel()[index], v.ravel()[index])
        before = _bilinear(image_prev, u_prev.ravel()[index], v_prev.ravel()[index])
        if p.anchor > 0 and self.template is not None:
            template = self.template.ravel()[index % self.template.size]
            known = np.isfinite(template)
            before = np.where(known, p.anchor * np.where(known, template, 0.0)
                              + (1 - p.anchor) * before, before)
        n_pairs = visible.shape[0] * visible.shape[1]
        summed = np.bincount(index // self.n_samples, weights=(now - before) ** 2,
                             minlength=n_pairs).reshape(visible.shape[:2])
        n_visible = visible.sum(axis=2)
        n_front = front.sum(axis=2)
        hidden = (n_visible == 0) | (n_visible < p.min_visible * n_front)
        scale = (1.0 if p.normalise else float(self.n_samples)) / np.maximum(n_visible, 1)
        energy = np.where(n_visible > 0, summed * scale, 0.0)
        cos_alpha = self._cos_alpha(transforms)
        sigma = p.sigma / np.maximum(cos_alpha, p.cos_floor)
        log_image = -energy / (2.0 * sigma * sigma) - np.log(sigma) - _HALF_LOG_2PI
        q = np.where(hidden, 0.0, cos_alpha)
        with np.errstate(divide="ignore"):
            log_p = np.logaddexp(np.log(q) + log_image, np.log1p(-q) + self.log_p_occluded)
        return {"energy": energy, "n_visible": n_visible, "hidden": hidden,
                "cos_alpha": cos_alpha, "q": q, "log_p": log_p}
