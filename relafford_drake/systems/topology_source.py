"""TopologySource: instruction → relational topology (RelAfford6D §3.1)."""

from __future__ import annotations

from pydrake.common.value import AbstractValue
from pydrake.systems.framework import LeafSystem

from relafford_drake.graph import Topology


class TopologySource(LeafSystem):
    """Publishes the topology of the instruction's first step.

    The reasoner runs once, at construction, so a bad instruction fails before any simulation
    (with the knowledge base's named error).

    .. pydrake_system::

        name: TopologySource
        output_ports:
        - topology
    """

    def __init__(
        self, instruction: str, reasoner: str | None = None, topology: Topology | None = None
    ):
        super().__init__()
        if topology is None:
            from relafford_drake.knowledge import resolve_topology

            topology = resolve_topology(instruction, reasoner or None)[0]
        self.topology = topology
        self.DeclareAbstractOutputPort(
            "topology",
            lambda: AbstractValue.Make(self.topology),
            lambda context, output: output.set_value(self.topology),
        )
