"""The simulated world: scenario settings, the station, robots, cameras and objects.

Everything that reads the simulator's ground truth lives here (plus ``evaluation.py``).
"""

import logging

import pydrake.common  # noqa: F401 (configures the "drake" logger; we adjust it after)

# Parsing the Panda URDF and PartNet-Mobility objects makes Drake warn about harmless things
# (massless dummy links, safety_controller tags, links without inertia). Silenced once, here,
# where every model is parsed; errors still show.
logging.getLogger("drake").setLevel(logging.ERROR)
