"""The articulated cylinder body, its forward kinematics, surface samples and the camera.

- :class:`Body`: ten tapered cylinders posed by the 19 angles of
  :data:`~eigenwalk.io.CMU_BODY_ANGLES` plus root translation and rotation;
  :meth:`Body.limb_transforms`, :meth:`Body.markers`, :meth:`Body.surface_samples`.
- :class:`Camera`: pinhole camera with ``project``, ``depth``, JSON ``save``/``load``.
"""

from __future__ import annotations

from .body import BODY_ANGLES, DEFAULT_RADII, LIMB_NAMES, MARKER_NAMES, Body, BoneSpec
from .camera import Camera
from .surface import SurfaceSamples

__all__ = ["Body", "BoneSpec", "Camera", "SurfaceSamples", "BODY_ANGLES", "LIMB_NAMES",
           "MARKER_NAMES", "DEFAULT_RADII"]
