"""SE(3) helpers, screw axes, constraint manifolds and axis rules (docs/architecture.md)."""
