"""Camera projection against OpenCV, look_at geometry, JSON round trips and bad files."""

from __future__ import annotations

import json

import cv2
import numpy as np
import pytest

from eigenwalk.body import Camera
from eigenwalk.errors import InputError, ParseError


def random_camera(rng):
    R, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    if np.linalg.det(R) < 0:
        R[:, 0] *= -1
    # no skew: OpenCV's pinhole model has none (it reads fx, fy, cx, cy only)
    K = np.array([[rng.uniform(200, 900), 0.0, rng.uniform(100, 400)],
                  [0.0, rng.uniform(200, 900), rng.uniform(100, 300)], [0.0, 0.0, 1.0]])
    return Camera(K, R, rng.normal(size=3), size=(640, 480))


def test_project_matches_cv2_project_points():
    rng = np.random.default_rng(0)
    for _ in range(5):
        camera = random_camera(rng)
        # points in front of the camera
        local = rng.normal(size=(200, 3)) + [0, 0, 6]
        world = (local - camera.t) @ camera.R
        rvec, _ = cv2.Rodrigues(camera.R)
        expected, _ = cv2.projectPoints(world.reshape(-1, 1, 3), rvec, camera.t, camera.K, None)
        np.testing.assert_allclose(camera.project(world), expected.reshape(-1, 2), atol=1e-8)
        np.testing.assert_allclose(camera.depth(world), local[:, 2], atol=1e-12)
        # batched shapes
        assert camera.project(world.reshape(10, 20, 3)).shape == (10, 20, 2)
        assert camera.depth(world.reshape(10, 20, 3)).shape == (10, 20)


def test_project_applies_a_skew_that_cv2_ignores():
    """docs/camera_format.rst: project is cv2.projectPoints with K[0][1] = 0; a skew s adds
    s y / z to the pixel x, which OpenCV's model (fx, fy, cx, cy) leaves out."""
    rng = np.random.default_rng(1)
    camera = random_camera(rng)
    K = camera.K.copy()
    K[0, 1] = 0.5
    skewed = Camera(K, camera.R, camera.t, camera.size)
    local = rng.normal(size=(200, 3)) + [0, 0, 6]
    world = (local - camera.t) @ camera.R
    x, y, z = local.T
    by_hand = np.column_stack([K[0, 0] * x / z + K[0, 1] * y / z + K[0, 2],
                               K[1, 1] * y / z + K[1, 2]])
    np.testing.assert_allclose(skewed.project(world), by_hand, atol=1e-9)
    rvec, _ = cv2.Rodrigues(camera.R)
    opencv, _ = cv2.projectPoints(world.reshape(-1, 1, 3), rvec, camera.t, K, None)
    np.testing.assert_allclose(opencv.reshape(-1, 2), camera.project(world), atol=1e-8)
    assert np.abs(opencv.reshape(-1, 2) - skewed.project(world)).max() > 0.01


def test_look_at_geometry():
    eye, target = np.array([1.0, 2.0, 6.0]), np.array([0.5, 1.0, 0.0])
    camera = Camera.look_at(eye, target, size=(320, 240), focal=400)
    np.testing.assert_allclose(camera.center, eye, atol=1e-12)
    np.testing.assert_allclose(camera.project(target), [159.5, 119.5], atol=1e-9)
    assert camera.depth(target) == pytest.approx(np.linalg.norm(target - eye))
    # world up appears upwards (smaller y); a point to the camera's right has larger x
    above = camera.project(target + [0, 0.1, 0])
    assert above[1] < 119.5 and abs(above[0] - 159.5) < 10
    right = np.cross(target - eye, [0, 1, 0])
    assert camera.project(target + 0.1 * right / np.linalg.norm(right))[0] > 159.5
    # focal length in pixels: 1 m at 1 m depth spans `focal` pixels
    near = Camera.look_at((0, 0, 0), (0, 0, 1), size=(100, 100), focal=250)
    dx = near.project([0.1, 0, 1.0])[0] - near.project([0, 0, 1.0])[0]
    assert abs(dx) == pytest.approx(25.0)
    assert Camera.look_at(eye, target, size=(640, 480)).focal == pytest.approx(800.0)


def test_json_round_trip(tmp_path):
    camera = random_camera(np.random.default_rng(1))
    path = tmp_path / "cam.json"
    camera.save(path)
    loaded = Camera.load(path)
    np.testing.assert_array_equal(loaded.K, camera.K)
    np.testing.assert_array_equal(loaded.R, camera.R)
    np.testing.assert_array_equal(loaded.t, camera.t)
    assert loaded.size == camera.size


@pytest.mark.parametrize("field", ["K", "R", "t", "size"])
def test_camera_json_missing_field(tmp_path, field):
    data = Camera.look_at((0, 1, 5), (0, 1, 0)).to_dict()
    del data[field]
    path = tmp_path / "cam.json"
    path.write_text(json.dumps(data))
    with pytest.raises(ParseError, match=f"cam.json: camera is missing field.s. '{field}'$"):
        Camera.load(path)


def test_camera_json_with_a_field_twice_is_refused(tmp_path):
    path = tmp_path / "cam.json"
    path.write_text(json.dumps(Camera.look_at((0, 1, 5), (0, 1, 0)).to_dict()).replace(
        '"K": ', '"t": [0, 0, 0], "K": ', 1))
    with pytest.raises(ParseError, match="cam.json: not valid JSON: key 't' appears twice"):
        Camera.load(path)


@pytest.mark.parametrize("version", ["true", "1.0", "2"])
def test_camera_json_version_is_the_integer(tmp_path, version):
    # true and 1.0 equal 1 in Python; also in a truth file's camera
    data = Camera.look_at((0, 1, 5), (0, 1, 0)).to_dict()
    data["format_version"] = "@"
    path = tmp_path / "cam.json"
    path.write_text(json.dumps(data).replace('"@"', version))
    with pytest.raises(ParseError, match=f"cam.json: unsupported format_version "
                                         f"{json.loads(version)!r}"):
        Camera.load(path)


@pytest.mark.parametrize("field, value, message", [
    # a camera file is strict JSON: the Infinity token and numbers beyond float range,
    # which reached the size check (or number_array's) as inf or an int, are refused
    # where they stand
    ("size", "[Infinity, 480]", "not valid JSON: Infinity is not JSON"),
    ("size", "[1e400, 480]", r"the number 1e400 at size\[0\] is beyond the range of a float"),
    ("t", "[0, 0, 1" + "0" * 400 + "]", r"at t\[2\] is beyond the range of a float"),
    ("size", "[1" + "0" * 400 + ", 480]", r"at size\[0\] is beyond the range of a float"),
    ("size", '["640", "480"]', "'size' must be numbers"),
    ("size", "[true, true]", "'size' must be numbers"),
    ("K", '[["800", 0, 320], [0, 800, 240], [0, 0, 1]]', "'K' must be numbers"),
    ("t", "[0, 0, null]", "'t' must be numbers"),
    ("R", "[[1, 0], [0, 1, 0], [0, 0, 1]]", "'R' has rows of unequal lengths"),
])
def test_camera_json_values_must_be_numbers(tmp_path, field, value, message):
    # numpy would read text as numbers, true as 1 and null as NaN; inf once crashed int().
    data = Camera.look_at((0, 1, 5), (0, 1, 0)).to_dict()
    data[field] = "@"
    path = tmp_path / "cam.json"
    path.write_text(json.dumps(data).replace('"@"', value))
    with pytest.raises(ParseError, match=f"cam.json: .*{message}"):
        Camera.load(path)


@pytest.mark.parametrize("extra", ["distortion", "Size"])
def test_camera_json_with_an_unknown_field_is_refused(tmp_path, extra):
    # a lens distortion (or a misspelt field) read as nothing would render another camera
    data = Camera.look_at((0, 1, 5), (0, 1, 0)).to_dict()
    data[extra] = [0.3, 0.1, 0.0, 0.0]
    path = tmp_path / "cam.json"
    path.write_text(json.dumps(data))
    with pytest.raises(ParseError, match=f"cam.json: camera has unknown field.s. '{extra}': "
                                         "a camera holds format, format_version, K, R, t, "
                                         "size only"):
        Camera.load(path)


@pytest.mark.parametrize("size", [(True, 5), (640, False), (2**31, 480), (640, 10**400),
                                  (float("inf"), 480)])
def test_camera_size_must_be_whole_numbers_in_range(size):
    # bool is an int in Python: True became a width of 1
    with pytest.raises(InputError, match="size must be two whole numbers from 1 to"):
        Camera.look_at((0, 1, 5), (0, 1, 0), size=size)


def test_camera_from_a_dict_of_arrays():
    # from Python the fields are often numpy arrays, which JSON never holds
    camera = Camera.look_at((0, 1, 5), (0, 1, 0), size=(160, 120))
    back = Camera.from_dict({"K": camera.K, "R": camera.R, "t": camera.t,
                             "size": np.array(camera.size)})
    assert back.size == (160, 120)
    np.testing.assert_array_equal(back.K, camera.K)


def test_camera_bad_files_and_values(tmp_path):
    path = tmp_path / "cam.json"
    path.write_text("{not json")
    with pytest.raises(ParseError, match="cam.json:1"):
        Camera.load(path)
    with pytest.raises(ParseError, match="cannot read"):
        Camera.load(tmp_path / "absent.json")
    data = Camera.look_at((0, 1, 5), (0, 1, 0)).to_dict()
    data["R"] = [[1, 0, 0], [0, 1, 0], [0, 0, 2]]
    path.write_text(json.dumps(data))
    with pytest.raises(ParseError, match="rotation"):
        Camera.load(path)
    data["R"] = [[1, 0], [0, 1]]
    path.write_text(json.dumps(data))
    with pytest.raises(ParseError, match="'R' must have shape"):
        Camera.load(path)
    with pytest.raises(InputError, match="focal"):
        Camera.look_at((0, 0, 0), (0, 0, 1), focal=-1)
    with pytest.raises(InputError, match="parallel"):
        Camera.look_at((0, 0, 0), (0, 1, 0))
    with pytest.raises(InputError, match="size"):
        Camera.look_at((0, 0, 0), (0, 0, 1), size=(0, 10))
    with pytest.raises(InputError, match="K must"):
        Camera(np.eye(3) * 2, np.eye(3), np.zeros(3))


def test_a_rounded_or_mirrored_r_says_which():
    R = Camera.look_at((0, 1, 5), (0.3, 1, 0)).R
    K = np.array([[500.0, 0, 320], [0, 500.0, 240], [0, 0, 1]])
    with pytest.raises(InputError, match=r"R R\^T differs from the identity by up to .* "
                                         r"write R with more digits"):
        Camera(K, np.round(R, 2), [0, 0, 5], (640, 480))
    with pytest.raises(InputError, match=r"its determinant is -1, a reflection"):
        Camera(K, R * [[1], [1], [-1]], [0, 0, 5], (640, 480))
    Camera(K, np.round(R, 12), [0, 0, 5], (640, 480))
