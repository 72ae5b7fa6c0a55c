"""Full rendered, simulated episodes."""

import json
import subprocess
import sys

import pytest

from relafford_drake.episode import run_episode
from relafford_drake.scenes.scenario import load_scenario


def test_open_the_microwave_door_end_to_end():
    result = run_episode(load_scenario("microwave", seed=1, instruction="open the microwave door"))
    assert result.success, result.failure_reason
    assert result.reached_target, result.joint_delta  # 60° ± 5°, not only the 0.1 rad
    assert [p["phase"] for p in result.phases] == [
        "perceive",
        "reach",
        "grasp",
        "execute",
        "release",
        "done",
    ]
    assert result.topology["primary"] == "door handle"
    # No oracle, noisy depth: the hinge line within 4 cm (2.7 cm on this seed at issue 28).
    assert result.axis_error_deg < 2.0 and result.axis_distance_cm < 4.0
    assert result.latency_ms["perception"] is not None and result.failure_reason is None
    # The wall time to the first motion: after the build and the first perception.
    lat = result.latency_ms
    assert lat["init"] + lat["perception"] <= lat["first_motion"] < 1e3 * result.wall_time_s


def test_a_probe_finds_the_hinge_of_a_box_whose_edge_was_guessed_wrong():
    """A procedural box turned aside (its hinge to the robot's right): its closed lid shows no
    hinge cue to the camera, and the prior (lids hinge at the back) is 90° off. The probe's
    pull tips the light box up on its lid held level; read against the tipped body, the hand
    turned about the real hinge; the hand goes back, the box settles, and the lid opens about
    that hinge past vertical to its stop."""
    result = run_episode(load_scenario("", seed=30, object="box", instruction="open the box"))
    assert result.axis_error_deg > 45.0  # the guess
    assert result.probe["source"].startswith("hypothesis"), result.probe
    assert result.axis_error_refined_deg < 5.0
    assert result.success and result.reached_target, result.failure_reason
    assert result.object_displacement_m < 0.05  # opened, not dragged


def test_a_run_result_names_the_perception_its_scenario_ran_with(capsys):
    """``relafford run --json`` prints the result: its ``perception`` is the scenario's, set
    here both ways against whatever the defaults are."""
    from relafford_drake.cli import main
    from relafford_drake.episode import perception_of

    text = "{max_sim_time: 0.2, perception: {segmenter: geometric}, depth_noise: {enabled: true}}"
    argv = ["run", "open the microwave door", "--seed", "0", "--scenario_text", text, "--json"]
    assert main(argv) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["perception"] == {
        "segmenter": "geometric",
        "depth_noise": True,
        "oracle": False,
        "oracles": [],
    }
    oracle = load_scenario(
        "microwave",
        scenario_text="{perception: {segmenter: label}, depth_noise: {enabled: "
        "false}, oracle: true}",
    )
    assert perception_of(oracle) == {
        "segmenter": "label",
        "depth_noise": False,
        "oracle": True,
        "oracles": ["label image", "ground-truth poses and axis"],
    }


@pytest.mark.parametrize("track_anchor", [True, False], ids=["tracked", "anchor_free"])
def test_knocked_microwave_reaches_its_target_only_with_the_anchor_tracked(track_anchor):
    """Closed loop: the microwave is shoved 15 cm sideways mid-motion. Tracking the anchor,
    the replanner re-instantiates the manifold and the door reaches 60° ± 5°; without anchor
    tracking the plan stays where the microwave was, and the door ends well short, while the
    pipeline wrongly believes it reached the target."""
    # The generator's own spot for the microwave (the scene this test was set up on). The
    # knock comes 2 s into the motion, after the probe: a knock during the probe is taken in
    # by the plan the probe makes from the live anchor, with no replan to count (with the
    # scenario's 1 s it reached the target that way, replans 0).
    text = "{placement: generated, tracker: {track_anchor: %s}, disturbance: {delay: 2.0}}" % (
        "true" if track_anchor else "false"
    )
    r = run_episode(load_scenario("microwave_disturbed", scenario_text=text, seed=0))
    assert r.object_displacement_m > 0.1  # the knock happened
    if track_anchor:
        assert r.replans >= 1 and r.reached_target, (r.replans, r.joint_delta)
    else:
        assert r.replans == 0 and not r.reached_target, r.joint_delta
        assert abs(r.joint_delta_estimated - r.q_target) < abs(r.joint_delta - r.q_target)


@pytest.mark.parametrize("open_loop", [False, True], ids=["closed_loop", "open_loop"])
def test_a_moved_base_defeats_the_open_loop_plan(open_loop):
    """The paper's no-replanning ablation: 0.3 s into the door motion the base under the
    microwave moves it 11 cm sideways and turns it in 1 s (``moved_base``, seed 30). The full
    system replans from the live anchor and reaches 60°; executing the first plan open loop,
    the compliant hand is dragged along with the door but the plan's arc is the old one, and
    the door ends far short of its target."""
    # The base moves 0.3 s into the door's motion: without the probe, which would take that
    # second (the probe re-bases its plan on the live anchor itself), and with the label
    # oracle's masks, so that the test is of replanning alone.
    text = "{replanner: {enabled: %s, probe: false}, perception: {segmenter: label}}" % (
        "false" if open_loop else "true"
    )
    r = run_episode(load_scenario("moved_base", scenario_text=text, seed=30))
    assert r.object_displacement_m > 0.05  # the base moved it
    if open_loop:
        assert r.replans == 0 and not r.reached_target, r.joint_delta
        assert abs(r.joint_delta - r.q_target) > 0.5, r.joint_delta  # over 28° short
    else:
        # It reaches 60° run alone (1.04 rad); in one full-suite run on loaded cores it ended at
        # 0.64 rad (Open3D's multi-threaded ICP is not bit-repeatable under load; issue 28's
        # closing note): replanning must at least carry it well past the open-loop plan.
        assert r.success and r.joint_delta > 0.5, (r.failure_reason, r.joint_delta)
        assert r.replans >= 1


@pytest.mark.parametrize("compliant", [True, False], ids=["compliant", "stiff"])
def test_a_fast_moved_base_tears_the_seal_off_a_stiff_arm(compliant):
    """The compliance while held (systems/compliance.py): the base moves the microwave 9 cm
    in 0.5 s (seed 32). The compliant arm is dragged along, the seal holds and the door
    reaches 60°; the joint PD alone holds the hand back, the cup's pull passes 150 N and the
    seal tears within the shove (what the door does by itself then is no success of the
    robot's; a second grasp's execution is)."""
    # Without the probe and with the label oracle's masks, as above: a test of compliance.
    text = (
        "{disturbance: {duration: 0.5}, compliance: {enabled: %s}, replanner: {probe: false}, "
        "perception: {segmenter: label}}"
    ) % ("true" if compliant else "false")
    r = run_episode(load_scenario("moved_base", scenario_text=text, seed=32))
    assert r.object_displacement_m > 0.05
    if compliant:
        assert r.success and r.reached_target, (r.failure_reason, r.joint_delta)
    else:
        # The seal tears within the shove, far from the target; the next candidate is tried
        # on the door where it went, and what that second execution opens counts (the joint
        # change while held sums the executions, not what moved between them).
        phases = [p["phase"] for p in r.phases]
        assert phases[:5] == ["perceive", "reach", "grasp", "execute", "release"], phases
        assert r.phases[4]["t"] - r.phases[3]["t"] < 1.5, r.phases
        assert "execute" in phases[5:] or not r.success, phases
        assert r.joint_delta_held is not None and r.joint_delta_held <= r.joint_delta + 0.02


def _cli(*args):
    return subprocess.run(
        [sys.executable, "-m", "relafford_drake.cli", *args],
        capture_output=True,
        text=True,
        timeout=600,
    )


@pytest.mark.parametrize("instruction", ["", "   ", "make me coffee"])
def test_cli_rejects_bad_instructions_with_exit_code_2(instruction):
    proc = _cli("run", instruction, "--json")
    assert proc.returncode == 2
    assert proc.stderr.startswith("relafford: error:") and len(proc.stderr.splitlines()) == 1
    assert proc.stdout == ""


def test_cli_rejects_unknown_object():
    proc = _cli("run", "open the microwave door", "--object", "spaceship")
    assert proc.returncode == 2 and "unknown object" in proc.stderr


@pytest.mark.slow
def test_cli_json_and_determinism():
    outs = [_cli("run", "open the microwave door", "--seed", "1", "--json") for _ in range(2)]
    results = [json.loads(o.stdout) for o in outs]
    for key in (
        "success",
        "joint_type",
        "joint_delta",
        "q_target",
        "topology",
        "phases",
        "replans",
        "latency_ms",
        "failure_reason",
    ):
        assert key in results[0]
    for key in ("success", "joint_delta", "phases", "replans"):
        assert results[0][key] == results[1][key]
