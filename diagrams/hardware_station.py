"""Runnable diagram script: "open the microwave door" on the hardware station, over LCM.

    python diagrams/hardware_station.py --seed 0 [--meshcat] [--record out.html]
        [--graphviz out.svg] [--scenario_text '{max_sim_time: 2.0}'] [--no-simulate]

The episode built through the one builder (``make_episode_diagram``) on the hardware station
(``hardware: true``: Drake's LCM systems in place of the simulated robot and cameras), and
beside it, as a second process on the robot's network would be, the simulated driver
(``make_simulated_driver``: the simulated station answering ``lcmt_panda_command`` with
``lcmt_panda_status``, the suction signals and the cameras' ``lcmt_image_array``), over one
in-process ``memq://`` LCM; the two simulators advance in turns of 10 ms. The pipeline knows
only what comes over LCM; the line before the result is the driver's ground truth. The
diagram drawn is the pipeline's side (the station's LCM publishers and subscribers inside).
Same options as ``open_microwave.py``.
"""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from open_microwave import main as run  # noqa: E402 (the diagrams' shared script)


def main(argv=None):
    return run(argv, "microwave", __doc__.split("\n")[0], hardware=True)


if __name__ == "__main__":
    main()
