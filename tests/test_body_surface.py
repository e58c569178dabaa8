"""Surface samples: on the lateral surface, outward unit normals, uniform in area."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import stats

from eigenwalk.body import Body
from eigenwalk.errors import InputError


@pytest.fixture(scope="module")
def body():
    return Body.default()


def test_points_lie_on_the_surface_with_outward_normals(body):
    s = body.surface_samples(500, rng=0)
    assert s.points.shape == (10, 500, 3) and s.normals.shape == (10, 500, 3)
    r0, r1 = body.limb_radii[:, :1], body.limb_radii[:, 1:]
    h = body.limb_lengths[:, None]
    z = s.points[..., 2]
    assert np.all((z >= 0) & (z <= h))
    radius = r0 + (r1 - r0) * z / h
    np.testing.assert_allclose(np.hypot(s.points[..., 0], s.points[..., 1]), radius, rtol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(s.normals, axis=-1), 1.0, rtol=1e-12)
    # normal is perpendicular to the surface's generator line and points away from the axis
    angle = np.arctan2(s.points[..., 1], s.points[..., 0])
    generator = np.stack([np.cos(angle) * (r1 - r0), np.sin(angle) * (r1 - r0),
                          np.broadcast_to(h, angle.shape)], axis=-1)
    np.testing.assert_allclose(np.einsum("...i,...i", s.normals, generator), 0.0, atol=1e-12)
    outward = s.normals[..., 0] * s.points[..., 0] + s.normals[..., 1] * s.points[..., 1]
    assert np.all(outward > 0)
    np.testing.assert_allclose(s.heights, z / h)
    np.testing.assert_allclose(s.angles, angle, atol=1e-12)


def test_samples_are_uniform_in_area(body):
    # Cumulative lateral area of a cone below height z: (r0 z + k z^2 / 2) / total.
    s = body.surface_samples(4000, rng=1)
    for limb in range(10):
        r0, r1 = body.limb_radii[limb]
        h = body.limb_lengths[limb]
        k = (r1 - r0) / h

        def cdf(z):
            return (r0 * z + 0.5 * k * z ** 2) / (r0 * h + 0.5 * k * h ** 2)

        assert stats.kstest(s.points[limb, :, 2], cdf).pvalue > 1e-3
        angle = np.arctan2(s.points[limb, :, 1], s.points[limb, :, 0])
        assert stats.kstest(angle, stats.uniform(-np.pi, 2 * np.pi).cdf).pvalue > 1e-3


def test_seed_fixes_the_pattern(body):
    a, b = body.surface_samples(50, rng=3), body.surface_samples(50, rng=3)
    np.testing.assert_array_equal(a.points, b.points)
    assert np.any(body.surface_samples(50, rng=4).points != a.points)
    with pytest.raises(InputError, match="n_per_limb"):
        body.surface_samples(0)
