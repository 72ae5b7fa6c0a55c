"""Runnable diagram script: the closed loop under a disturbance (``microwave_disturbed``).

    python diagrams/disturbed_microwave.py --seed 0 [--meshcat] [--record out.html]
        [--graphviz out.svg] [--no-simulate]

The articulated episode with the evaluation harness's ``Pusher`` wired in: one second into
the door's motion it shoves the microwave 8 cm sideways (the pipeline is not told); the
tracker sees the anchor move and the replanner re-instantiates the manifold from the live
poses. Same options as ``open_microwave.py``; the diagram drawn includes the pusher.
"""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from open_microwave import main as run  # noqa: E402 (the diagrams' shared script)


def main(argv=None):
    return run(argv, "microwave_disturbed", __doc__.split("\n")[0])


if __name__ == "__main__":
    main()
