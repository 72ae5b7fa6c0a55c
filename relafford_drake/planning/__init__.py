"""Grasp IK, reaching motions and manifold (re)planning."""
