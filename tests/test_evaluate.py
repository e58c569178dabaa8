import json
import math
import statistics

import numpy as np
import pytest

from eigenwalk import InputError, ParseError
from eigenwalk.evaluate import (Evaluation, angle_rms_deg, evaluate, load_truth,
                                marker_error_mm, marker_error_px)


def brute_marker_error(a, b, scale):
    out = []
    for frame_a, frame_b in zip(a, b):
        distances = []
        for p, q in zip(frame_a, frame_b):
            d = math.sqrt(sum((float(x) - float(y)) ** 2 for x, y in zip(p, q)))
            if not math.isnan(d):
                distances.append(d)
        out.append(scale * sum(distances) / len(distances) if distances else math.nan)
    return np.array(out)


def brute_angle_rms(a, b):
    out = []
    for row_a, row_b in zip(a, b):
        squares = []
        for x, y in zip(row_a, row_b):
            if math.isnan(y):
                continue
            d = math.degrees(x - y) % 360.0
            if d >= 180.0:
                d -= 360.0
            squares.append(d * d)
        out.append(math.sqrt(sum(squares) / len(squares)))
    return np.array(out)


def test_marker_errors_match_brute_force():
    rng = np.random.default_rng(1)
    truth = rng.normal(size=(7, 15, 3))
    estimate = truth + rng.normal(scale=0.05, size=truth.shape)
    truth[2, 3] = np.nan
    truth[4, :] = np.nan
    got = marker_error_mm(estimate, truth)
    want = brute_marker_error(estimate, truth, 1000.0)
    np.testing.assert_allclose(got, want, rtol=1e-12, equal_nan=True)
    assert np.isnan(got[4])
    got_px = marker_error_px(estimate[..., :2], truth[..., :2])
    np.testing.assert_allclose(got_px, brute_marker_error(estimate[..., :2], truth[..., :2], 1),
                               rtol=1e-12, equal_nan=True)


def test_known_offset_gives_its_length():
    truth = np.zeros((3, 15, 3))
    estimate = truth + np.array([0.03, 0.04, 0.0])  # 50 mm everywhere
    np.testing.assert_allclose(marker_error_mm(estimate, truth), 50.0)


def test_angle_rms_wraps_and_matches_brute_force():
    rng = np.random.default_rng(2)
    truth = rng.uniform(-3, 3, size=(5, 19))
    estimate = truth + rng.normal(scale=0.2, size=truth.shape)
    estimate[0, 0] += 2 * np.pi  # a full turn is no error
    truth[1, 5] = np.nan
    np.testing.assert_allclose(angle_rms_deg(estimate, truth), brute_angle_rms(estimate, truth),
                               rtol=1e-9)


def test_evaluation_summary_and_drift():
    truth = np.zeros((40, 15, 3))
    estimate = truth.copy()
    estimate[:20, :, 0] = 0.010
    estimate[20:, :, 0] = 0.030
    result = evaluate(estimate, truth, angles=np.zeros((40, 19)), true_angles=np.zeros((40, 19)))
    assert result.mean_marker_mm == pytest.approx(20.0)
    assert result.drift_ratio(20) == pytest.approx(3.0)
    summary = result.summary()
    assert summary["drift_ratio"] == pytest.approx(3.0)
    assert summary["mean_angle_rms_deg"] == 0.0
    json.dumps(result.to_dict())


def test_summary_statistics_of_a_skewed_error_series_match_brute_force():
    # Per-frame errors from a heavy right tail (a few frames far off, most close), so
    # that mean, median and max all differ and min is far from max; an even number of
    # frames with a known marker (the median averages the middle two), and frames
    # without one left out. The references: the brute-force per-frame errors above,
    # statistics.mean / statistics.median and max over them.
    rng = np.random.default_rng(4)
    n = 33
    truth = rng.normal(size=(n, 15, 3))
    spread = 0.002 * np.exp(rng.normal(scale=1.5, size=(n, 1, 1)))   # log-normal, skewed
    estimate = truth + spread * rng.normal(size=truth.shape)
    truth[[3, 17, 30]] = np.nan                 # no known marker: 30 frames are scored
    truth[5, 2] = np.nan
    angles, true_angles = rng.normal(size=(n, 19)), rng.normal(size=(n, 19))
    result = evaluate(estimate, truth, angles=angles, true_angles=true_angles,
                      markers_2d=estimate[..., :2], true_markers_2d=truth[..., :2])
    summary = result.summary()
    per_frame = [e for e in brute_marker_error(estimate, truth, 1000.0) if not math.isnan(e)]
    assert len(per_frame) == 30
    assert statistics.mean(per_frame) > 1.2 * statistics.median(per_frame)   # skewed
    assert summary["n_frames"] == n
    assert summary["mean_marker_mm"] == pytest.approx(statistics.mean(per_frame), rel=1e-12)
    assert summary["median_marker_mm"] == pytest.approx(statistics.median(per_frame),
                                                        rel=1e-12)
    assert summary["max_marker_mm"] == pytest.approx(max(per_frame), rel=1e-12)
    px = [e for e in brute_marker_error(estimate[..., :2], truth[..., :2], 1.0)
          if not math.isnan(e)]
    assert summary["mean_marker_px"] == pytest.approx(statistics.mean(px), rel=1e-12)
    assert summary["mean_angle_rms_deg"] == pytest.approx(
        statistics.mean(brute_angle_rms(angles, true_angles)), rel=1e-9)
    assert summary["drift_window"] == 15
    assert summary["drift_ratio"] == pytest.approx(
        statistics.mean(per_frame[-15:]) / statistics.mean(per_frame[:15]), rel=1e-12)


def test_bad_shapes_are_rejected():
    with pytest.raises(InputError, match="shape"):
        marker_error_mm(np.zeros((3, 15, 3)), np.zeros((4, 15, 3)))
    with pytest.raises(InputError, match=r"\(T, n_markers, 3\)"):
        marker_error_mm(np.zeros((3, 15)), np.zeros((3, 15)))
    with pytest.raises(InputError, match="both"):
        evaluate(np.zeros((3, 15, 3)), np.zeros((3, 15, 3)), angles=np.zeros((3, 19)))


def test_2d_markers_must_be_as_many_as_the_3d_ones():
    # 4 projected markers beside 15 3D ones were scored without a word
    with pytest.raises(InputError, match="markers_2d has 4 markers per frame but markers "
                                         "have 15"):
        evaluate(np.zeros((3, 15, 3)), np.zeros((3, 15, 3)), markers_2d=np.zeros((3, 4, 2)),
                 true_markers_2d=np.zeros((3, 4, 2)))
    assert evaluate(np.zeros((3, 15, 3)), np.zeros((3, 15, 3)),
                    markers_2d=np.zeros((3, 15, 2)),
                    true_markers_2d=np.zeros((3, 15, 2))).marker_px.shape == (3,)


@pytest.mark.parametrize("n_frames", [99, 1, None, True, "2"])
def test_load_truth_refuses_an_n_frames_its_series_do_not_cover(tmp_path, n_frames):
    """n_frames: 99 beside markers of 2 frames was read past (read_truth refused it)."""
    path = tmp_path / "truth.json"
    markers = np.zeros((2, 15, 3)).tolist()
    path.write_text(json.dumps({"markers": markers, "n_frames": n_frames}))
    with pytest.raises(ParseError, match=f"truth.json: field 'n_frames' is {n_frames!r} but "
                                         "the arrays hold 2 frames"):
        load_truth(path)
    for agreeing in (2, 2.0):
        path.write_text(json.dumps({"markers": markers, "n_frames": agreeing}))
        assert load_truth(path)["markers"].shape == (2, 15, 3)


def test_infinite_and_undefined_drift_ratios_are_told_apart_in_json():
    """Both were null in the metrics JSON: an infinite ratio (no error in the first
    window, some in the last) is now the string "inf", an undefined one (0 over 0)
    null."""
    infinite = Evaluation(marker_mm=np.array([0.0, 0.0, 1.0, 2.0]))
    assert infinite.summary()["drift_ratio"] == math.inf
    assert infinite.to_dict()["drift_ratio"] == "inf"
    assert infinite.json_summary()["drift_ratio"] == "inf"
    undefined = Evaluation(marker_mm=np.zeros(4))
    assert math.isnan(undefined.summary()["drift_ratio"])
    assert undefined.to_dict()["drift_ratio"] is None
    finite = Evaluation(marker_mm=np.array([1.0, 1.0, 2.0, 2.0]))
    assert finite.to_dict()["drift_ratio"] == pytest.approx(2.0)
    for evaluation in (infinite, undefined, finite):
        json.dumps(evaluation.to_dict(), allow_nan=False)


def test_load_truth(tmp_path):
    path = tmp_path / "truth.json"
    markers = np.arange(2 * 15 * 3, dtype=float).reshape(2, 15, 3)
    path.write_text(json.dumps({"markers": markers.tolist(), "angles": [[0.0] * 19] * 2,
                                "visibility": [[1] * 10] * 2}))
    truth = load_truth(path)
    np.testing.assert_array_equal(truth["markers"], markers)
    assert set(truth) == {"markers", "angles"}
    path.write_text(json.dumps({"angles": [[0.0]]}))
    with pytest.raises(ParseError,
                       match="truth.json: truth file is missing field.s. 'markers'$"):
        load_truth(path)
    path.write_text("{not json")
    with pytest.raises(ParseError, match="truth.json:1"):
        load_truth(path)
    path.write_text(json.dumps({"markers": markers.tolist(), "angles": [[0.0] * 19] * 3}))
    with pytest.raises(ParseError, match="different numbers of frames"):
        load_truth(path)
    # numpy read "0.5" and true as numbers; null is an unknown marker
    path.write_text(json.dumps({"markers": markers.tolist(), "angles": [["0.5"] * 19] * 2}))
    with pytest.raises(ParseError, match="field 'angles' must be numbers"):
        load_truth(path)
    unknown = markers.tolist()
    unknown[1][3] = [None] * 3
    path.write_text(json.dumps({"markers": unknown}))
    assert np.isnan(load_truth(path)["markers"][1, 3]).all()
    # a track file has markers too: scoring one track against another was silent
    path.write_text(json.dumps({"kind": "eigenwalk.TrackResult", "markers": markers.tolist()}))
    with pytest.raises(ParseError, match="track file .* not ground truth"):
        load_truth(path)


def test_non_finite_estimates_at_known_truth_are_rejected_not_dropped():
    # Dropping them would score a tracker that lost a marker better than one that kept it.
    truth = np.zeros((3, 15, 3))
    estimate = truth + 0.05
    estimate[1, 4, 2] = np.nan
    with pytest.raises(InputError, match=r"markers\[1, 4, 2\]"):
        marker_error_mm(estimate, truth)
    with pytest.raises(InputError, match=r"points_2d\[1, 4, 1\]"):
        marker_error_px(np.where(np.isnan(estimate), np.inf, estimate)[..., 1:], truth[..., :2])
    truth[1, 4] = np.nan  # unknown truth: the estimate there is not scored
    np.testing.assert_allclose(marker_error_mm(estimate, truth), 1000 * 0.05 * np.sqrt(3))
    angles = np.zeros((2, 19))
    angles[0, 7] = np.nan
    with pytest.raises(InputError, match=r"angles\[0, 7\]"):
        angle_rms_deg(angles, np.zeros((2, 19)))
    true_angles = np.zeros((2, 19))
    true_angles[0, 7] = np.nan
    np.testing.assert_allclose(angle_rms_deg(angles, true_angles), [0.0, 0.0])


def test_drift_windows_skip_frames_without_truth_and_warn_nothing(recwarn):
    truth = np.zeros((30, 15, 3))
    estimate = truth.copy()
    estimate[:, :, 0] = np.linspace(0.01, 0.04, 30)[:, None]
    truth[:6] = np.nan                      # the first frames have no known marker
    result = evaluate(estimate, truth)
    known = 1000 * np.linspace(0.01, 0.04, 30)[6:]
    summary = result.summary()
    assert summary["drift_window"] == 12
    assert summary["drift_ratio"] == pytest.approx(known[-12:].mean() / known[:12].mean())
    with pytest.raises(InputError, match=r"window must be in \[1, 24\]"):
        result.drift_ratio(25)
    none = evaluate(estimate, np.full(truth.shape, np.nan)).summary()
    assert math.isnan(none["mean_marker_mm"]) and "drift_ratio" not in none
    assert not recwarn.list
    with pytest.raises(InputError, match="no frame"):
        evaluate(np.zeros((0, 15, 3)), np.zeros((0, 15, 3)))


def test_drift_window_must_be_a_whole_number():
    # 2.5 reached the slicing's TypeError, "2" the comparison's, and True passed as 1
    result = evaluate(np.full((6, 15, 3), 0.01), np.zeros((6, 15, 3)))
    for window in (2.5, "2", True, None):
        with pytest.raises(InputError, match=r"window must be in \[1, 6\], a whole number"):
            result.drift_ratio(window)
    assert result.drift_ratio(np.int64(2)) == result.drift_ratio(2.0) == pytest.approx(1.0)


def test_infinite_truth_is_refused_naming_the_field(recwarn):
    # inf truth was left out as unknown (markers) or gave NaN and numpy's warning (angles)
    truth = np.zeros((2, 15, 3))
    truth[1, 3, 0] = np.inf
    with pytest.raises(InputError, match=r"true_markers\[1, 3, 0\] is inf: the truth must be "
                                         r"finite, or NaN where it is not known"):
        marker_error_mm(np.zeros((2, 15, 3)), truth)
    with pytest.raises(InputError, match=r"true_markers\[1, 3, 0\] is -inf"):
        evaluate(np.zeros((2, 15, 3)), -truth)
    with pytest.raises(InputError, match=r"true_points_2d\[1, 3, 0\] is inf"):
        marker_error_px(np.zeros((2, 15, 2)), truth[..., :2])
    with pytest.raises(InputError, match=r"true_angles\[0, 1\] is inf"):
        angle_rms_deg(np.zeros((2, 3)), np.array([[0.0, np.inf, 0.0], [0.0, 0.0, 0.0]]))
    assert not recwarn.list


def test_different_frame_rates_are_refused_naming_both():
    from eigenwalk.evaluate import require_same_rate

    with pytest.raises(InputError, match=r"track.json was tracked at 120 fps but "
                                         r"truth.json records 60 fps"):
        require_same_rate(120, 60.0, "track.json", "truth.json")
    # the same rate, or a rate that one side does not record, is not an error
    require_same_rate(60, 60.0, "track.json", "truth.json")
    require_same_rate(None, 60.0, "track.json", "truth.json")
    require_same_rate(120.0, None, "track.json", "truth.json")
    # true was taken as 1 fps
    with pytest.raises(InputError, match="frame rates must be numbers: track.json records "
                                         "fps True"):
        require_same_rate(True, 1.0, "track.json", "truth.json")
    # 29.97 against 30 is the error here and a note in 'eigenwalk track': one tolerance
    with pytest.raises(InputError, match="tracked at 29.97 fps but truth.json records 30"):
        require_same_rate(29.97, 30, "track.json", "truth.json")
    require_same_rate(30.0003, 30, "track.json", "truth.json")
