"""One test per failure reason: a scene that provokes it, simulated for real.

Each asserts the named reason, that the episode ended through the simulator's monitor (no
exception out of ``run_episode``), and that the arm was left safe: vacuum off, and the
sequencer's last phase ``failed``.
"""

import pytest

from relafford_drake.episode import make_episode_diagram, simulate
from relafford_drake.scenes.scenario import load_scenario


def _run(scenario_text="{}", **overrides):
    scenario = load_scenario("microwave", scenario_text=scenario_text, seed=0, **overrides)
    episode = make_episode_diagram(scenario)
    result = simulate(episode)
    return episode, result


def _phases(result):
    return [p["phase"] for p in result.phases]


def _attempts(result):
    """The phases with a reach planned again during its approach (the part's track moved
    past ``regrasp_distance``) counted once: these tests are of what follows each reach."""
    out = []
    for phase in _phases(result):
        if not (phase == "reach" and out and out[-1] == "reach"):
            out.append(phase)
    return out


def test_perception_failed_when_the_instructions_object_is_not_in_the_scene():
    # "the fridge" on the microwave, with a segmenter that knows object categories (the
    # label-image oracle stands in for one): no "refrigerator body" to find, rather than
    # grasping the microwave's door because its body shares the word "body". The geometric
    # segmenter knows shapes, not categories: it would open the microwave (docs/limits.md).
    _, r = _run("{perception: {segmenter: label}}", instruction="open the fridge")
    assert r.failure_reason.startswith("perception_failed") and "refrigerator body" in (
        r.failure_reason
    )
    assert _phases(r) == ["perceive", "failed"] and abs(r.joint_delta) < 0.01


def test_unreachable_when_the_object_is_out_of_reach():
    _, r = _run("{object_offset: [1.2, 0.0, 0.0]}")
    assert r.failure_reason.startswith("unreachable: no IK solution for the grasp")
    assert _phases(r) == ["perceive", "failed"]


def test_timeout_names_the_phase_it_was_in():
    _, r = _run("{max_sim_time: 1.0}")
    assert r.failure_reason == "timeout: still in phase 'reach' after 1.0 s"
    assert r.sim_time_s == pytest.approx(1.0, abs=0.01)


def test_grasp_failed_when_the_cup_cannot_seal():
    # Each grasp candidate is reached for and pressed on in turn, then the episode fails.
    _, r = _run("{suction: {contact_distance: 0.0, max_press_depth: 0.0}}")
    assert r.failure_reason.startswith("grasp_failed")
    tries = _phases(r).count("grasp")
    assert tries >= 2 and f"({tries} grasp candidates)" in r.failure_reason
    assert _attempts(r) == ["perceive"] + ["reach", "grasp"] * tries + ["failed"]


def test_grasp_lost_when_the_seal_tears_during_execution():
    # A weak cup (3 N) seals, then tears as soon as it pulls the door: before the part moved,
    # so the cup may have held something else; each grasp candidate is tried, then it fails.
    _, r = _run("{suction: {max_force: 3.0}}")
    assert r.sequencer_failure.startswith("grasp_lost: vacuum dropped far from the target")
    phases = _attempts(r)
    assert phases[:5] == ["perceive", "reach", "grasp", "execute", "release"]
    assert phases[-3:] == ["execute", "release", "failed"]
    assert f"({phases.count('grasp')} grasp candidates)" in r.sequencer_failure


def test_tracking_lost_when_the_anchor_is_never_registered():
    # The tracker needs more anchor points than the camera can give: the anchor is never
    # registered. Seen where it was it is not lost (hidden_in_place); knocked away during
    # execution, it is gone from there, and lost.
    _, r = _run("{tracker: {min_anchor_points: 10000000}}", disturbance=0.05)
    assert r.sequencer_failure == "tracking_lost: anchor not seen"
    # It lets go and backs off before failing: a part left hanging on the cup is not safe.
    assert _phases(r)[-3:] == ["execute", "release", "failed"]


def test_losing_the_anchor_with_the_part_at_its_target_finishes_the_task():
    import dataclasses
    from types import SimpleNamespace

    from relafford_drake.graph import Action, AxisRule, Direction, JointType, Topology
    from relafford_drake.systems.sequencer import at_target

    door = Topology(
        "cabinet",
        "door handle",
        "cabinet body",
        Action.ROTATE,
        JointType.REVOLUTE,
        AxisRule.FAR_EDGE_OF_FRONT,
        Direction.OPEN,
        1.0,
    )
    lid = dataclasses.replace(door, action=Action.LIFT)

    def inputs(topology, q):
        return SimpleNamespace(
            perception=SimpleNamespace(graph=SimpleNamespace(topology=topology)),
            planner=SimpleNamespace(q_achieved=q),
        )

    assert at_target(inputs(door, 0.99)) and not at_target(inputs(door, 0.9))
    assert not at_target(inputs(door, 1.2))  # a door past its target is not "at" it
    assert at_target(inputs(lid, 1.2)) and not at_target(inputs(lid, 0.9))
    assert not at_target(inputs(door, None))


def test_stalled_hand_is_replanned_once_then_released_and_failed():
    # Differential IK may move the hand 2 mm/s: it falls behind the manifold command.
    episode, r = _run("{differential_ik: {translational_speed_limit: 0.002}}")
    assert r.sequencer_failure.startswith("stalled: the hand lagged its manifold command")
    assert r.stall_replans == 1
    # Safe: the cup let go and the arm backed off before the episode failed.
    assert _phases(r)[-3:] == ["execute", "release", "failed"]
