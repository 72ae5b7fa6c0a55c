"""Stand-in trial runners for the benchmark harness's tests (module level: they are sent to
spawned worker processes). They run no episode; the rows are shaped as ``run_trial``'s."""

import json
import time

from relafford_drake.bench.suite import Trial, run_trial, trial_row


def fake_result(trial: Trial) -> dict:
    """A made-up, seed-determined episode result (only the harness is under test)."""
    ok = trial.seed % 2 == 0
    return {
        "success": ok,
        "reached_target": ok and trial.seed % 4 == 0,
        "failure_reason": None if ok else "grasp_lost: made up",
        "axis_error_deg": 0.1 * (trial.seed % 3),
        "axis_distance_cm": 0.5,
        "object_displacement_m": 0.02 * (trial.seed % 8),
        "sim_time_s": 12.0,
        "wall_time_s": 24.0,
        "latency_ms": {
            "perception": 80.0,
            "tracking": 20.0,
            "replan": 0.2,
            "control": 1.0,
            "detail": {"tracking": {"mean": 20.0, "p95": 30.0}},
        },
    }


def fake_oracle_result(trial: Trial) -> dict:
    """An oracle trial's made-up result: every seed succeeds, its axis exact."""
    return {**fake_result(trial), "success": True, "reached_target": True,
            "failure_reason": None, "axis_error_deg": 0.0, "axis_distance_cm": 0.0,
            "oracle": True}  # fmt: skip


def fake_runner(trial: Trial) -> dict:
    """A made-up row whose scenario, and so its perception, is the label segmenter's."""
    scenario = "perception:\n  segmenter: label\n"
    noisy = bool(json.loads(trial.overrides).get("depth_noise", {}).get("enabled"))
    if noisy:
        scenario += "depth_noise:\n  enabled: true\n"
    perception = {"segmenter": "label", "depth_noise": noisy, "oracle": True,
                  "oracles": ["label image"]}  # fmt: skip
    if json.loads(trial.overrides).get("oracle"):
        perception["oracles"].append("ground-truth poses and axis")
        return trial_row(trial, fake_oracle_result(trial), scenario + "oracle: true\n", None,
                         perception)  # fmt: skip
    return trial_row(trial, fake_result(trial), scenario, None, perception)


def fake_partnet_episode(scenario) -> dict:
    """A made-up PartNet episode result: seed 0 opens and reaches the target, seed 1 opens
    short of it, seed 2 barely moves (success, but under 0.1), seed 3 fails its grasp."""
    outcomes = {
        0: (True, True, 1.0, None),
        1: (True, False, 0.4, None),
        2: (True, False, 0.05, None),
        3: (False, False, 0.0, "grasp_failed: made up"),
    }
    ok, reached, delta, reason = outcomes[scenario.random_seed % 4]
    return {"success": ok, "reached_target": reached, "joint_delta": delta,
            "failure_reason": reason, "instruction": scenario.instruction,
            "axis_error_deg": 1.0, "axis_distance_cm": 0.5}  # fmt: skip


def fake_partnet_runner(trial: Trial) -> dict:
    """``run_trial`` itself (resolution, a category K lacks, the row and its perception),
    with a made-up episode instead of a simulation."""
    return run_trial(trial, episode=fake_partnet_episode)


def slow_fake_runner(trial: Trial) -> dict:
    time.sleep(0.4)
    return fake_runner(trial)
