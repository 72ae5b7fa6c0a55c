"""The rigid tasks (issue 11): success predicates, the box grasp planner, the push primitive,
cube and goal registration, task sampling, joint paths, and rendered episodes."""

import json
import math

import numpy as np
import pytest
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.multibody.math import SpatialVelocity

from relafford_drake.errors import ScenarioError
from relafford_drake.evaluation_cubes import (
    pick_cube_success,
    push_cube_success,
    stack_cube_success,
)
from relafford_drake.perception.cubes import (
    estimate_cube,
    estimate_disc,
    estimate_sphere,
    wrap_quarter,
)
from relafford_drake.planning.cube_tasks import (
    FINGER_HALF_WIDTH,
    JointPath,
    lateral_offset,
    push_geometry,
    rank_by_reach,
    topdown_grasps,
)
from relafford_drake.scenes.cubes import (
    MAX_GOAL_HEIGHT,
    PUSH_GOAL_AHEAD,
    SPAWN_HALF_WIDTH,
    sample_cube_task,
)
from relafford_drake.scenes.robots import PANDA, home_positions, make_robot_plant

H = 0.02


# -- success predicates: just inside and just outside each threshold ----------------------------
def test_pick_predicate_thresholds():
    goal = np.array([0.5, 0.0, 0.2])
    still = np.zeros(7)
    assert pick_cube_success(goal + [0.0249, 0, 0], goal, still)[0]
    assert not pick_cube_success(goal + [0.0251, 0, 0], goal, still)[0]
    assert pick_cube_success(goal, goal, np.r_[0.199, np.zeros(6)])[0]
    assert not pick_cube_success(goal, goal, np.r_[np.zeros(6), -0.201])[0]


def test_stack_predicate_thresholds():
    bottom = np.array([0.5, 0.0, H])
    limit = math.sqrt(2) * H + 0.005  # 0.0333 m

    def ok(dx=0.0, dz=0.0, v=0.0, w=0.0, released=True):
        return stack_cube_success(bottom + [dx, 0, 2 * H + dz], bottom, v, w, released, H)[0]

    assert ok()
    assert ok(dx=limit - 1e-4) and not ok(dx=limit + 1e-4)
    assert ok(dz=0.0049) and not ok(dz=0.0051) and not ok(dz=-0.0051)
    assert ok(v=0.0099) and not ok(v=0.0101)
    assert ok(w=0.49) and not ok(w=0.51)
    assert not ok(released=False)


def test_push_predicate_thresholds():
    goal = np.array([0.6, 0.0, 0.0])
    assert push_cube_success([0.6 + 0.0999, 0.0, H], goal)[0]
    assert not push_cube_success([0.6 + 0.1001, 0.0, H], goal)[0]
    assert push_cube_success([0.6, 0.0, 0.0249], goal)[0]
    assert not push_cube_success([0.6, 0.0, 0.0251], goal)[0]  # lifted off the table


# -- the grasp planner ---------------------------------------------------------------------------
def test_topdown_grasps_close_on_opposite_faces_and_avoid_the_other_cube():
    yaw = math.radians(30.0)
    X_WB = RigidTransform(RollPitchYaw(0, 0, yaw), [0.5, 0.0, H])
    grasps = topdown_grasps(X_WB, H)
    assert len(grasps) == 4
    for X in grasps:
        R = X.rotation().matrix()
        assert np.allclose(R[:, 2], [0, 0, -1])  # pointing down
        np.testing.assert_allclose(X.translation(), X_WB.translation())
        # The fingers close along the hand's y: a face normal of the cube (yaw mod 90°).
        finger_yaw = math.atan2(R[1, 1], R[0, 1])
        assert abs(wrap_quarter(finger_yaw - yaw)) < 1e-9
    # Another cube beside the +x/-x faces (in the cube's frame): the first grasp closes the
    # fingers along the other pair, so they stay clear of it.
    beside = X_WB.translation() + 0.06 * np.array([math.cos(yaw), math.sin(yaw), 0])
    first = topdown_grasps(X_WB, H, obstacles=[beside])[0]
    y = first.rotation().matrix()[:, 1]
    towards = (beside - X_WB.translation()) / 0.06
    assert abs(float(y @ towards)) < 1e-6


def test_rank_by_reach_orders_reachable_grasps_and_refuses_none():
    robot, handles = make_robot_plant(PANDA, end_effector="fingers")
    ee = handles.ee_frame(robot)
    q = home_positions(PANDA)
    X_WB = RigidTransform(RollPitchYaw(0, 0, 0.3), [0.45, 0.05, H])
    ranked = rank_by_reach(robot, ee, topdown_grasps(X_WB, H), q, 0.1)
    assert ranked
    context = robot.CreateDefaultContext()
    robot.SetPositions(context, ranked[0].q_grasp)
    X = ee.CalcPoseInWorld(context)
    assert np.linalg.norm(X.translation() - X_WB.translation()) < 0.0015
    far = RigidTransform([1.6, 0.0, H])
    from relafford_drake.errors import UnreachablePoseError

    with pytest.raises(UnreachablePoseError, match="no reachable top-down grasp"):
        rank_by_reach(robot, ee, topdown_grasps(far, H), q, 0.1)


# -- the push primitive --------------------------------------------------------------------------
def test_push_geometry_stands_behind_the_cube_and_ends_with_it_on_the_goal():
    cube, goal = np.array([0.45, 0.02]), np.array([0.65, 0.06])
    g = push_geometry(cube, goal, H, tcp_height=0.024, standoff=0.04)
    d = (goal - cube) / np.linalg.norm(goal - cube)
    np.testing.assert_allclose(g.direction, d)
    # The pushing face (the fingers' front, FINGER_HALF_WIDTH ahead of the TCP along the
    # hand's x = d) is 4 cm behind the cube's rear face before, and on it at the end.
    R = g.X_WE_pre.rotation().matrix()
    np.testing.assert_allclose(R[:2, 0], d, atol=1e-12)
    front_pre = g.X_WE_pre.translation()[:2] + FINGER_HALF_WIDTH * d
    assert np.dot(cube - front_pre, d) == pytest.approx(H + 0.04)
    front_end = g.X_WE_end.translation()[:2] + FINGER_HALF_WIDTH * d
    np.testing.assert_allclose(front_end + H * d, goal)
    assert g.X_WE_pre.translation()[2] == pytest.approx(0.024)
    assert lateral_offset(cube, g.X_WE_pre, d) == pytest.approx(0.0, abs=1e-12)
    side = np.array([-d[1], d[0]])
    assert lateral_offset(cube + 0.01 * side, g.X_WE_pre, d) == pytest.approx(0.01)


# -- registration of the known shapes ------------------------------------------------------------
def _cube_points(X_WB, half, camera, n=40):
    """Points on the faces of a cube that face ``camera`` (a depth camera's view)."""
    pts = []
    s = np.linspace(-half, half, n)
    u, v = np.meshgrid(s, s)
    for axis in range(3):
        for sign in (-1, 1):
            face = np.zeros((u.size, 3))
            face[:, axis] = sign * half
            others = [a for a in range(3) if a != axis]
            face[:, others[0]], face[:, others[1]] = u.ravel(), v.ravel()
            normal_W = X_WB.rotation().matrix()[:, axis] * sign
            P = X_WB.multiply(face.T).T
            if np.dot(camera - P.mean(axis=0), normal_W) > 0 and not (axis == 2 and sign < 0):
                pts.append(P)
    return np.vstack(pts)


@pytest.mark.parametrize("yaw_deg", [0.0, 17.0, 44.0, 71.0, 200.0])
def test_estimate_cube_recovers_centre_and_yaw_modulo_90(yaw_deg):
    X_WB = RigidTransform(RollPitchYaw(0, 0, math.radians(yaw_deg)), [0.5, -0.03, H])
    P = _cube_points(X_WB, H, camera=np.array([1.05, -0.45, 0.6]))
    est = estimate_cube(P, H)
    np.testing.assert_allclose(est.X_WC.translation(), X_WB.translation(), atol=1e-3)
    assert abs(wrap_quarter(est.yaw - math.radians(yaw_deg))) < math.radians(1.0)
    assert -math.pi / 4 <= est.yaw < math.pi / 4


def test_estimate_cube_refuses_too_few_points():
    from relafford_drake.errors import PerceptionError

    with pytest.raises(PerceptionError, match="fewer than 30"):
        estimate_cube(np.zeros((5, 3)), H)


def test_estimate_sphere_and_disc():
    rng = np.random.default_rng(0)
    camera = np.array([1.05, -0.45, 0.6])
    centre = np.array([0.5, 0.05, 0.2])
    d = rng.normal(size=(3000, 3))
    d /= np.linalg.norm(d, axis=1)[:, None]
    cap = centre + 0.012 * d[(d @ (camera - centre)) > 0]
    np.testing.assert_allclose(estimate_sphere(cap, 0.012, camera), centre, atol=5e-4)
    # A disc with a sector hidden (behind a cube): the outline fit is still centred.
    r = 0.1 * np.sqrt(rng.uniform(size=5000))
    a = rng.uniform(0, 2 * np.pi, 5000)
    keep = ~((np.abs(a - np.pi) < 0.4) & (r > 0.06))
    disc = np.column_stack([0.7 + r * np.cos(a), 0.02 + r * np.sin(a), np.full(a.size, 0.002)])
    c = estimate_disc(disc[keep], 0.1)
    assert np.linalg.norm(c[:2] - [0.7, 0.02]) < 0.004


# -- task sampling -------------------------------------------------------------------------------
def test_tasks_are_sampled_as_maniskill_defines_them():
    for seed in range(30):
        pick = sample_cube_task("pick_cube", seed)
        x, y, _ = pick.cubes["red_cube"]
        assert abs(x - 0.45) <= SPAWN_HALF_WIDTH and abs(y) <= SPAWN_HALF_WIDTH
        assert H <= pick.goal[2] <= H + MAX_GOAL_HEIGHT
        stack = sample_cube_task("stack_cube", seed)
        (ax, ay, _), (bx, by, _) = stack.cubes["red_cube"], stack.cubes["green_cube"]
        assert math.hypot(ax - bx, ay - by) > 2 * math.sqrt(2) * H  # never overlapping
        push = sample_cube_task("push_cube", seed)
        px, py, pyaw = push.cubes["red_cube"]
        assert push.goal == pytest.approx((px + PUSH_GOAL_AHEAD, py, 0.0))
        assert pyaw == 0.0 and push.goal_radius == 0.1
    assert sample_cube_task("stack_cube", 3) == sample_cube_task("stack_cube", 3)
    assert sample_cube_task("stack_cube", 3) != sample_cube_task("stack_cube", 4)
    with pytest.raises(ScenarioError, match="unknown task"):
        sample_cube_task("juggle_cube", 0)


def test_joint_path_transit_respects_its_speed_and_ends():
    q0, q1 = np.zeros(9), np.r_[1.0, -0.5, np.zeros(7)]
    path = JointPath.transit(q0, q1, 2.0, speed=1.0)
    np.testing.assert_allclose(path.value(2.0), q0)
    np.testing.assert_allclose(path.value(path.t_end + 1.0), q1)
    t = np.linspace(path.t_start, path.t_end, 400)
    speed = np.abs(np.diff([path.value(ti) for ti in t], axis=0)).max(axis=0) / np.diff(t)[0]
    assert speed.max() <= 1.0 + 0.05


# -- scenario and command line ------------------------------------------------------------------
def test_unknown_task_and_task_with_object_are_refused(capsys):
    from relafford_drake.cli import main
    from relafford_drake.scenes.scenario import load_scenario

    with pytest.raises(ScenarioError, match="unknown task"):
        load_scenario("", task="juggle_cube")
    # Both segmenters run the rigid tasks (the geometric one by colour and known shape).
    for segmenter in ("geometric", "label"):
        text = f"{{perception: {{segmenter: {segmenter}}}}}"
        assert load_scenario("stack_cube", scenario_text=text).perception.segmenter == segmenter
    assert main(["run", "--task", "stack_cube", "--object", "microwave"]) != 0
    assert "exclusive" in capsys.readouterr().err


def test_a_cube_instruction_without_its_task_is_refused():
    from relafford_drake.episode import make_episode_diagram
    from relafford_drake.scenes.scenario import load_scenario

    with pytest.raises(ScenarioError, match="--task stack_cube"):
        make_episode_diagram(
            load_scenario("microwave", instruction="stack the red cube on the green one")
        )
    with pytest.raises(ScenarioError, match="not the rigid task"):
        make_episode_diagram(load_scenario("push_cube", instruction="open the microwave door"))


# -- rendered episodes ---------------------------------------------------------------------------
def test_a_rendered_stack_cube_episode_succeeds(capsys):
    """The whole loop, from the instruction and the camera to the stacked cube (the default
    suite's one rigid episode)."""
    from relafford_drake.cli import main

    assert (
        main(["run", "stack the red cube on the green one", "--task", "stack_cube", "--json"]) == 0
    )
    result = json.loads(capsys.readouterr().out)
    assert result["success"], result["failure_reason"]
    assert result["task"] == "stack_cube"
    assert "joint_delta" not in result  # the task's own measures replace the joint fields
    assert abs(result["task_metrics"]["vertical_offset_m"] - 0.04) < 0.005
    assert result["task_metrics"]["released"]


@pytest.mark.slow
@pytest.mark.parametrize("task", ["pick_cube", "push_cube"])
def test_rendered_pick_and_push_episodes_succeed(task):
    from relafford_drake.episode import run_episode
    from relafford_drake.scenes.scenario import load_scenario

    result = run_episode(load_scenario(task, seed=1))
    assert result.success, result.failure_reason


def _run_with_harness(task, seed, phase, delay, shift, on_table=False, **config):
    """One episode of ``task`` in which, ``delay`` s after the sequencer enters ``phase``,
    the harness moves the red cube by ``shift`` (a teleport the pipeline does not know; with
    ``on_table``, onto the table there, upright and turned)."""
    import dataclasses

    from pydrake.systems.analysis import Simulator

    from relafford_drake.episode import make_episode_diagram
    from relafford_drake.evaluation_cubes import measure_cube_task
    from relafford_drake.graph import Phase
    from relafford_drake.scenes.scenario import load_scenario

    scenario = load_scenario(task, seed=seed)
    scenario = dataclasses.replace(
        scenario, cube_task=dataclasses.replace(scenario.cube_task, **config)
    )
    episode = make_episode_diagram(scenario)
    simulator = Simulator(episode.diagram)
    root = simulator.get_mutable_context()
    simulator.Initialize()
    t = 0.0
    while episode.pipeline_output("status", root).phase != phase:
        t += 0.05
        simulator.AdvanceTo(t)
    t += delay
    simulator.AdvanceTo(t)
    station = episode.station
    body = station.cubes.bodies["red_cube"]
    plant_context = station.plant.GetMyMutableContextFromRoot(root)
    X = station.plant.EvalBodyPoseInWorld(plant_context, body)
    p = X.translation() + np.asarray(shift)
    if on_table:  # put down on the table, upright
        p[2], X = H, RigidTransform(RollPitchYaw(0, 0, 0.3), p)
    station.plant.SetFreeBodyPose(plant_context, body, RigidTransform(X.rotation(), p))
    station.plant.SetFreeBodySpatialVelocity(plant_context, body, SpatialVelocity(np.zeros(6)))
    while t < scenario.max_sim_time:
        t += 0.25
        simulator.AdvanceTo(t)
        if episode.pipeline_output("status", root).phase in (Phase.DONE, Phase.FAILED):
            simulator.AdvanceTo(t + scenario.settle_time)
            break
    return measure_cube_task(episode, root, False, 0.0)


def test_a_cube_knocked_before_the_grasp_is_grasped_where_it_now_is():
    """Closed loop: the cube is moved 5 cm while the arm reaches for it; the sequencer sees
    it in the camera, plans the grasp again from the live pose and still lifts it to the
    goal. With re-planning disabled (a re-reach threshold beyond any move, one grasp
    attempt) the same episode misses. (With re-reaching off but three attempts, the miss is
    detected from the finger joints and the cube grasped again: the second loop.)"""
    from relafford_drake.graph import Phase

    result = _run_with_harness("pick_cube", 5, Phase.REACH, 0.5, [0.0, 0.05, 0.0])
    assert result.success, result.failure_reason
    assert any(p.get("event", "").startswith("cube_moved") for p in result.phases)
    assert result.replans >= 1
    # Open loop (no re-reach, one grasp): it closes the fingers where the cube was (it
    # misses, or catches an edge and drops it).
    blind = _run_with_harness(
        "pick_cube",
        5,
        Phase.REACH,
        0.5,
        [0.0, 0.05, 0.0],
        replan_distance=1.0,
        max_grasp_attempts=1,
    )
    assert not blind.success and blind.failure_reason in ("grasp_missed", "cube_dropped")


def test_a_cube_lost_from_the_fingers_is_perceived_and_grasped_again():
    """The cube is taken out of the fingers while carried (put back on the table 8 cm
    away): the finger joints close past its width, the sequencer names it ``cube_dropped``,
    perceives the cube where it now lies and stacks it after all."""
    from relafford_drake.graph import Phase

    result = _run_with_harness("stack_cube", 6, Phase.EXECUTE, 0.6, [0.0, -0.08, 0.0], True)
    assert any(p.get("event") == "cube_dropped" for p in result.phases), result.phases
    assert result.success, result.failure_reason


def test_the_diagram_scripts_build_draw_and_simulate_a_short_horizon(tmp_path):
    """diagrams/: the articulated and the rigid family's scripts and the hardware station's
    (against the simulated LCM driver) build through the one builder, write their Graphviz
    text and simulate (a 1 s horizon: they time out)."""
    import runpy
    import sys
    from pathlib import Path

    scripts = Path(__file__).resolve().parents[1] / "diagrams"
    sys.path.insert(0, str(scripts))
    try:
        for name, extra in (
            ("open_microwave", []),
            ("disturbed_microwave", []),
            ("cube_tasks", ["--task", "push_cube"]),
            ("hardware_station", []),
        ):
            main = runpy.run_path(str(scripts / f"{name}.py"))["main"]
            dot = tmp_path / f"{name}.dot"
            result = main(
                [*extra, "--graphviz", str(dot), "--scenario_text", "{max_sim_time: 1.0}"]
            )
            text = dot.read_text()
            assert "station" in text and "pipeline" in text
            assert ("pusher" in text) == (name == "disturbed_microwave")
            # The hardware station: Drake's LCM systems in place of the simulated robot, and
            # the pipeline, knowing only what came over LCM, perceived and began its reach.
            hardware = name == "hardware_station"
            assert ("panda_command_publisher" in text) == hardware
            assert ("plant" in text) == (not hardware)
            assert result.ground_truth == (not hardware)
            if hardware:
                phases = [p["phase"] for p in result.phases]
                assert phases[:2] == ["perceive", "reach"], phases
    finally:
        sys.path.remove(str(scripts))


@pytest.mark.parametrize("name", ["microwave", "stack_cube"])
def test_an_occluder_hides_the_asked_share_of_the_task_part(name):
    """scenes/occluder.py: a real (visual-only) panel between the camera and the task part
    hides 30 % of the part's pixels in the first frame, and the clean scene has none."""
    from relafford_drake.scenes.occluder import part_mask
    from relafford_drake.scenes.scenario import load_scenario
    from relafford_drake.scenes.station import make_station

    clean = make_station(load_scenario(name, seed=4))
    assert clean.occlusion is None
    occluded = make_station(load_scenario(name, seed=4, scenario_text="{occlusion: 0.3}"))
    assert occluded.occlusion == pytest.approx(0.3, abs=0.03)
    labels = occluded.part_labels["red cube"] if name == "stack_cube" else occluded.grasp_labels
    seen, _ = part_mask(occluded, "static_camera", labels)
    whole, _ = part_mask(clean, "static_camera", labels)
    assert seen.sum() == pytest.approx(0.7 * whole.sum(), rel=0.06)
    assert not (seen & ~whole).any()  # the panel only hides; the scene is otherwise the same
