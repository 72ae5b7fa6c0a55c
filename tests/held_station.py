"""A station simulated alone, its arm held still and its suction cup off (shared by tests)."""

import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource


def held_simulator(station, q=None):
    """(Simulator, the station's system in it): the arm's PD holding ``q`` (default: the
    robot's home) at rest and the suction command off."""
    q = np.array(station.robot.spec.q_home if q is None else q, float)
    builder = DiagramBuilder()
    st = builder.AddSystem(station.diagram)
    hold = builder.AddSystem(ConstantVectorSource(np.r_[q, np.zeros(len(q))]))
    builder.Connect(hold.get_output_port(), st.GetInputPort("robot.desired_state"))
    off = builder.AddSystem(ConstantVectorSource([0.0]))
    builder.Connect(off.get_output_port(), st.GetInputPort("suction.command"))
    return Simulator(builder.Build()), st
