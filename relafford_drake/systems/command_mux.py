"""JointCommandMux: joint-space commands while reaching, differential IK while on the manifold."""

from __future__ import annotations

from pydrake.systems.framework import BasicVector, LeafSystem


class JointCommandMux(LeafSystem):
    """Passes ``q_joint`` when ``select`` is 1, else ``q_diff_ik``.

    Reaching follows IK-planned joint paths exactly (Cartesian tracking of them would let the
    redundant arm drift into its joint limits); execution tracks the manifold pose with
    differential IK, which integrates from the measured state while the joint path is in
    charge so that the hand-over is seamless.

    .. pydrake_system::

        name: JointCommandMux
        input_ports:
        - q_diff_ik
        - q_joint
        - select
        output_ports:
        - q_desired
    """

    def __init__(self, n: int):
        super().__init__()
        self._diff_ik = self.DeclareVectorInputPort("q_diff_ik", n)
        self._joint = self.DeclareVectorInputPort("q_joint", n)
        self._select = self.DeclareVectorInputPort("select", 1)
        self.DeclareVectorOutputPort("q_desired", n, self._calc)

    def _calc(self, context, output: BasicVector) -> None:
        use_joint = self._select.Eval(context)[0] > 0.5
        output.SetFromVector((self._joint if use_joint else self._diff_ik).Eval(context))
