"""Runnable diagram script: one rigid-task episode (PickCube, StackCube or PushCube).

    python diagrams/cube_tasks.py --task stack_cube --seed 3 [--meshcat] [--record out.html]
        [--graphviz out.svg] [--scenario_text '{max_sim_time: 2.0}'] [--no-simulate]

Builds the whole episode through the one builder (``make_episode_diagram``): the cube station
(the Panda's fingers, the task's cubes and goal, the cameras) and the cube pipeline
(CubePerception → CubeTaskSequencer → desired state), writes its Graphviz picture when asked,
and simulates.
"""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from open_microwave import main as run  # noqa: E402 (the diagrams' shared script)


def main(argv=None):
    tasks = ("pick_cube", "stack_cube", "push_cube")
    return run(argv, "stack_cube", __doc__.split("\n")[0], tasks=tasks)


if __name__ == "__main__":
    main()
