"""Measuring a rigid-task episode against the simulator's ground truth (evaluation only).

The success predicates are ManiSkill3's (docs/architecture.md, Rigid tasks), as pure
functions of plain states so that each threshold is tested on hand-made states just inside
and just outside it:

- PickCube: the cube within 0.025 m of the goal and every arm joint slower than 0.2 rad/s.
- StackCube: the top cube's horizontal offset from the bottom one ≤ √2·h + 0.005 (0.0333 m
  for h = 0.02), its vertical offset within 0.005 of 2h, the top cube static (< 0.01 m/s,
  < 0.5 rad/s) and released (no finger touches it).
- PushCube: the cube's centre within the goal disc's 0.1 m radius (horizontally) and the cube
  still on the table (z < 0.025).

:func:`measure_cube_task` reads the cubes' true poses, velocities and finger contacts from
``Station.cubes`` (scenes/cubes.py) and returns the EpisodeResult.
"""

from __future__ import annotations

import math

import numpy as np

from relafford_drake.evaluation import contact_body_pairs, occlusion_hidden
from relafford_drake.graph import EpisodeResult, SequencerStatus

PICK_GOAL_THRESHOLD = 0.025
ROBOT_STATIC_SPEED = 0.2
STACK_Z_TOLERANCE = 0.005
STATIC_LINEAR_SPEED = 0.01
STATIC_ANGULAR_SPEED = 0.5
PUSH_ON_TABLE_Z = 0.025


def pick_cube_success(cube, goal, arm_speeds) -> tuple[bool, dict]:
    """PickCube's predicate: (success, metrics)."""
    distance = float(np.linalg.norm(np.asarray(cube, float) - np.asarray(goal, float)))
    speed = float(np.max(np.abs(arm_speeds))) if len(arm_speeds) else 0.0
    ok = distance <= PICK_GOAL_THRESHOLD and speed <= ROBOT_STATIC_SPEED
    return ok, {"distance_to_goal_m": distance, "arm_max_speed": speed}


def stack_cube_success(
    top, bottom, top_linear_speed, top_angular_speed, released: bool, half_size: float = 0.02
) -> tuple[bool, dict]:
    """StackCube's predicate for the top cube at ``top`` on the bottom one at ``bottom``."""
    offset = np.asarray(top, float) - np.asarray(bottom, float)
    horizontal = float(np.linalg.norm(offset[:2]))
    vertical = float(offset[2])
    xy_ok = horizontal <= math.sqrt(2.0) * half_size + 0.005
    z_ok = abs(vertical - 2 * half_size) <= STACK_Z_TOLERANCE
    static = top_linear_speed <= STATIC_LINEAR_SPEED and top_angular_speed <= STATIC_ANGULAR_SPEED
    ok = bool(xy_ok and z_ok and static and released)
    return ok, {
        "horizontal_offset_m": horizontal,
        "vertical_offset_m": vertical,
        "static": bool(static),
        "released": bool(released),
    }


def push_cube_success(cube, goal, goal_radius: float = 0.1) -> tuple[bool, dict]:
    """PushCube's predicate for the cube's centre ``cube`` and the disc's centre ``goal``."""
    cube, goal = np.asarray(cube, float), np.asarray(goal, float)
    distance = float(np.linalg.norm(cube[:2] - goal[:2]))
    on_table = float(cube[2]) < PUSH_ON_TABLE_Z
    return bool(distance < goal_radius and on_table), {
        "distance_to_goal_m": distance,
        "on_table": bool(on_table),
    }


def fingers_touch(station, root_context, body) -> bool:
    """Whether a finger link of the robot touches ``body`` (the contact results)."""
    plant = station.plant
    fingers = {
        int(plant.GetBodyByName(name, station.robot.instance).index())
        for name in ("panda_leftfinger", "panda_rightfinger")
        if plant.HasBodyNamed(name, station.robot.instance)
    }
    target = int(body.index())
    for a, b in contact_body_pairs(station, root_context):
        pair = {int(a.index()), int(b.index())}
        if target in pair and pair & fingers:
            return True
    return False


def judge_cube_task(station, root_context) -> tuple[bool, dict]:
    """The task's predicate on the simulator's state now: (success, metrics)."""
    cubes = station.cubes
    task = cubes.task
    red = cubes.pose(root_context, "red_cube").translation()
    if task.task == "pick_cube":
        plant_context = station.plant.GetMyContextFromRoot(root_context)
        v = station.plant.GetVelocities(plant_context, station.robot.instance)
        n_arm = len(station.robot_spec.arm_joints)
        ok, metrics = pick_cube_success(red, task.goal, v[:n_arm])
        metrics["final_error_m"] = metrics["distance_to_goal_m"]
    elif task.task == "stack_cube":
        green = cubes.pose(root_context, "green_cube").translation()
        w, v = cubes.velocity(root_context, "red_cube")
        released = not fingers_touch(station, root_context, cubes.bodies["red_cube"])
        ok, metrics = stack_cube_success(
            red,
            green,
            float(np.linalg.norm(v)),
            float(np.linalg.norm(w)),
            released,
            task.half_size,
        )
        metrics["final_error_m"] = float(
            np.hypot(
                metrics["horizontal_offset_m"], metrics["vertical_offset_m"] - 2 * task.half_size
            )
        )
    else:
        ok, metrics = push_cube_success(red, task.goal, task.goal_radius)
        metrics["final_error_m"] = metrics["distance_to_goal_m"]
    return ok, {k: round(v, 4) if isinstance(v, float) else v for k, v in metrics.items()}


def measure_cube_task(episode, root_context, timed_out: bool, wall_time_s: float) -> EpisodeResult:
    """The EpisodeResult of a rigid-task episode at the end of its simulation."""
    scenario = episode.scenario
    topology = episode.topology
    status: SequencerStatus = episode.pipeline_output("status", root_context)
    success, metrics = judge_cube_task(episode.station, root_context)
    failure = status.failure
    if timed_out and failure is None:
        failure = f"timeout: still in phase '{status.phase.value}' after {scenario.max_sim_time} s"
    if failure is None and not success:
        failure = "task_not_achieved: " + ", ".join(f"{k}={v}" for k, v in metrics.items())
    latency = episode.latency
    return EpisodeResult(
        instruction=scenario.instruction,
        seed=scenario.random_seed,
        robot=episode.station.robot_spec.name,
        category=topology.category,
        task=scenario.task,
        task_metrics=metrics,
        success=success,
        reached_target=success,
        joint_type=topology.joint.value,
        joint_delta=0.0,
        q_target=0.0,
        topology={
            k: v
            for k, v in topology.to_dict().items()
            if k in ("category", "primary", "anchor", "action", "joint", "direction")
        },
        phases=list(status.log),
        # Plans redone from the live poses (the cube moved, was missed, dropped, turned).
        replans=sum(1 for p in status.log if "event" in p),
        latency_ms={
            **{
                stage: latency.mean(stage)
                for stage in ("init", "first_motion", "topology", "perception", "plan")
            },
            "detail": latency.summary(),
        },
        failure_reason=None if success else failure,
        sequencer_failure=status.failure,
        object_displacement_m=None,
        sim_time_s=round(root_context.get_time(), 3),
        wall_time_s=round(wall_time_s, 3),
        occlusion=occlusion_hidden(episode.station),
    )
