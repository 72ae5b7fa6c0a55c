"""The station: builds from a scenario, exports its ports, holds still when left alone."""

import subprocess
import sys

import numpy as np
import pytest
from held_station import held_simulator

from relafford_drake.errors import UnknownObjectError
from relafford_drake.scenes.objects import describe_categories, generate
from relafford_drake.scenes.scenario import load_scenario
from relafford_drake.scenes.station import make_station

SCENARIO_TEXT = """
test:
  random_seed: 4
  object: microwave
  renderer: vtk
  plant_config:
    time_step: 0.002
    discrete_contact_approximation: sap
"""


def test_scenario_from_yaml_text_and_overrides(tmp_path):
    path = tmp_path / "s.yaml"
    path.write_text(SCENARIO_TEXT)
    s = load_scenario("test", path, seed=11, instruction="open it")
    assert s.random_seed == 11 and s.instruction == "open it"
    assert s.plant_config.discrete_contact_approximation == "sap"
    with pytest.raises(UnknownObjectError):
        load_scenario("nope", path)
    with pytest.raises(UnknownObjectError):
        load_scenario("test", tmp_path / "missing.yaml")


def test_unknown_object_is_a_named_error():
    with pytest.raises(UnknownObjectError, match="known categories"):
        generate("spaceship", 0)


def test_same_seed_same_object():
    a, b = generate("microwave", 5), generate("microwave", 5)
    assert a.sdf == b.sdf and np.allclose(a.X_WO.GetAsMatrix4(), b.X_WO.GetAsMatrix4())
    assert generate("microwave", 6).sdf != a.sdf
    assert "microwave" in {row["category"] for row in describe_categories()}


def test_station_ports_and_stability():
    scenario = load_scenario("microwave", seed=4)
    station = make_station(scenario)
    d = station.diagram
    for port in (
        "robot.state_estimated",
        "suction.vacuum",
        "static_camera.label_image",
        "wrist_camera.depth_image_32f",
        "body_poses",
    ):
        assert d.HasOutputPort(port)
    assert d.HasSubsystemNamed("plant") and d.HasSubsystemNamed("suction_cup")
    assert set(station.part_labels) == {"microwave body", "door", "door handle"}

    q = np.array(station.robot.spec.q_home)
    sim, st = held_simulator(station, q)
    root = sim.get_mutable_context()
    X0 = station.object_root_pose(root)
    sim.AdvanceTo(1.0)
    # Nothing in the station publishes or renders on its own: a camera image is rendered only
    # when a consumer reads it (ApplyCameraConfig's LCM image publisher, which rendered both
    # cameras at their frame rate, is left out).
    assert sim.get_num_publishes() == 0
    X1 = station.object_root_pose(root)
    assert np.linalg.norm(X1.translation() - X0.translation()) < 2e-3
    assert abs(station.object_joint_position(root)) < 0.01
    state = st.GetOutputPort("robot.state_estimated").Eval(st.GetMyContextFromRoot(root))
    assert np.allclose(state[: len(q)], q, atol=0.01)  # PD + gravity compensation hold home
    label = st.GetOutputPort("static_camera.label_image").Eval(st.GetMyContextFromRoot(root))
    seen = set(np.unique(label.data))
    assert all(set(v) <= seen for v in station.part_labels.values())  # every part is in view


_MANY_STATIONS = """
import gc, os, sys
from relafford_drake.scenes.scenario import load_scenario
from relafford_drake.scenes.station import make_station
scenario = load_scenario("microwave", seed=0)
make_station(scenario)
gc.collect()
before = len(os.listdir("/proc/self/fd"))
for _ in range(int(sys.argv[1])):
    make_station(scenario)
    gc.collect()
print(before, len(os.listdir("/proc/self/fd")))
"""


def _open_files_after_stations(n: int) -> tuple[int, int]:
    """Open file descriptors after one station and after ``n`` more, each built and dropped
    in one process (a notebook's or a sweep's loop), counted in a fresh process."""
    proc = subprocess.run(
        [sys.executable, "-c", _MANY_STATIONS, str(n)], capture_output=True, text=True
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    before, after = map(int, proc.stdout.split()[-2:])
    return before, after


def test_stations_built_in_a_loop_keep_no_files_open():
    before, after = _open_files_after_stations(20)
    assert after == before


@pytest.mark.slow  # ≈1 min, and ≈9 GB: pydrake 1.51 never frees a diagram with Python systems
def test_two_hundred_stations_in_one_process():
    before, after = _open_files_after_stations(200)
    assert after == before
