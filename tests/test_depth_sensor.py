"""The simulated depth camera's noise and dropouts, and the calibration error."""

import numpy as np
import pytest
from pydrake.math import RigidTransform, RollPitchYaw

from relafford_drake.errors import ScenarioError
from relafford_drake.scenes.depth_sensor import (
    CalibrationError,
    DepthNoise,
    corrupt_depth,
    depth_sigma,
    perturb_calibration,
)
from relafford_drake.scenes.scenario import load_scenario
from relafford_drake.sensors import CameraCalibration


def _two_planes(h=200, w=400):
    """Left half at 0.5 m, right half at 1.5 m, a column of no return in between."""
    depth = np.full((h, w), 0.5, np.float32)
    depth[:, w // 2 :] = 1.5
    depth[:, w // 2 - 1] = np.inf
    return depth


def test_noise_grows_with_the_square_of_the_distance():
    params = DepthNoise(enabled=True, edge_dropout=0.0, dark_dropout=0.0, random_dropout=0.0)
    depth = _two_planes()
    noisy = corrupt_depth(depth, None, params, np.random.default_rng(0))
    near = (noisy - depth)[:, :150]
    far = (noisy - depth)[:, 250:]
    assert near.std() == pytest.approx(0.001, rel=0.05)
    assert far.std() == pytest.approx(0.009, rel=0.05)
    assert depth_sigma(1.0, params) == pytest.approx(0.004)
    assert np.isinf(noisy[:, 199]).all()  # no return stays no return


def test_dropouts_at_depth_edges_on_dark_pixels_and_anywhere():
    params = DepthNoise(enabled=True, edge_dropout=0.5, dark_dropout=0.3, random_dropout=0.01)
    depth = _two_planes()
    depth[:, 199] = 0.5  # a plain step edge between 0.5 m and 1.5 m
    rgb = np.full(depth.shape + (3,), 200, np.uint8)
    rgb[:100, :150] = 10  # a dark patch on the near plane
    noisy = corrupt_depth(depth, rgb, params, np.random.default_rng(1))
    dropped = noisy == 0
    edge = dropped[:, 199:201]  # the two columns either side of the step
    assert 0.35 < edge.mean() < 0.65
    assert 0.25 < dropped[:100, :150].mean() < 0.36
    assert 0.005 < dropped[100:, :150].mean() < 0.02


def test_the_same_seed_gives_the_same_image():
    params = DepthNoise(enabled=True)
    depth = _two_planes()
    a = corrupt_depth(depth, None, params, np.random.default_rng(7))
    b = corrupt_depth(depth, None, params, np.random.default_rng(7))
    c = corrupt_depth(depth, None, params, np.random.default_rng(8))
    assert np.array_equal(a, b)
    assert not np.array_equal(a, c)


def test_calibration_error_has_the_asked_size():
    X = RigidTransform(RollPitchYaw(0.1, 0.2, 0.3), [0.1, -0.7, 1.1])
    calib = CameraCalibration(640, 480, 500.0, 500.0, 320.0, 240.0, X)
    assert perturb_calibration(calib, CalibrationError(), np.random.default_rng(0)) is calib
    off = perturb_calibration(calib, CalibrationError(0.01, 1.0), np.random.default_rng(0))
    assert np.linalg.norm(off.X_PC.translation() - X.translation()) == pytest.approx(0.01)
    dR = X.rotation().inverse() @ off.X_PC.rotation()
    angle = np.degrees(np.arccos(np.clip((np.trace(dR.matrix()) - 1) / 2, -1, 1)))
    assert angle == pytest.approx(1.0, abs=1e-6)
    assert (off.fx, off.width) == (calib.fx, calib.width)


def test_scenario_refuses_a_dropout_that_is_not_a_probability():
    with pytest.raises(ScenarioError, match="depth_noise.edge_dropout"):
        load_scenario("microwave", scenario_text="{depth_noise: {edge_dropout: 1.5}}")
    with pytest.raises(ScenarioError, match="calibration_error.translation_m"):
        load_scenario("microwave", scenario_text="{calibration_error: {translation_m: -1}}")


def _first_depth(text):
    from relafford_drake.scenes.station import make_station

    scenario = load_scenario("microwave", scenario_text=text, seed=3)
    station = make_station(scenario)
    context = station.diagram.CreateDefaultContext()
    port = station.diagram.GetOutputPort("static_camera.depth_image_32f")
    return np.array(port.Eval(context).data)[..., 0], station


def test_station_gives_the_pipeline_the_noisy_image_and_the_erroneous_calibration():
    clean, clean_station = _first_depth("{depth_noise: {enabled: false}}")
    text = "{depth_noise: {enabled: true}, calibration_error: {translation_m: 0.01}}"
    noisy, station = _first_depth(text)
    again, _ = _first_depth(text)
    valid = np.isfinite(clean) & (clean > 0)
    assert np.array_equal(noisy, again)  # same seed, same frame
    assert 0.01 < (noisy[valid] == 0).mean() < 0.1  # dropouts
    both = valid & (noisy > 0)
    assert 0.001 < np.abs(noisy - clean)[both].mean() < 0.02
    t0 = clean_station.calibrations["static_camera"].X_PC.translation()
    t1 = station.calibrations["static_camera"].X_PC.translation()
    assert np.linalg.norm(t1 - t0) == pytest.approx(0.01)
