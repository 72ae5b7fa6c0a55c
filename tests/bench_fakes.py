"""Stand-in trial runners for the benchmark harness's tests (module level: they are sent to
spawned worker processes). They run no episode; the rows are shaped as ``run_trial``'s."""

import json
import time

from relafford_drake.bench.suite import Trial, trial_row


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
    scenario = "perception:\n  segmenter: label\n"
    if json.loads(trial.overrides).get("depth_noise", {}).get("enabled"):
        scenario += "depth_noise:\n  enabled: true\n"
    if json.loads(trial.overrides).get("oracle"):
        return trial_row(trial, fake_oracle_result(trial), scenario + "oracle: true\n")
    return trial_row(trial, fake_result(trial), scenario)


def slow_fake_runner(trial: Trial) -> dict:
    time.sleep(0.4)
    return fake_runner(trial)
