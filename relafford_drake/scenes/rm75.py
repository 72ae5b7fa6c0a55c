"""The Realman RM75-B arm, written from its published kinematics (modified / Craig DH).

Every joint has a = 0 and θ offset = 0; the table below is α(i−1), d(i). A Craig DH step is
``T(i−1, i) = RotX(α(i−1)) · TransX(a(i−1)) · RotZ(θi) · TransZ(di)``; RotZ and TransZ commute,
so each URDF joint carries the fixed origin ``RotX(α) · TransZ(d)`` and turns about its own z,
and the URDF link frames are exactly the DH frames (the flange is frame 7). At all-zero joints
the flange sits at (0, 0, 0.8505) m above the base.

Geometry is primitive: a cylinder along each link's segment and a joint housing at each axis.
Masses are a plausible split of the arm's 7.8 kg. Self-collision is filtered (one collision
filter group for the arm), so only contact with the world is modelled.

``python -m relafford_drake.scenes.rm75`` rewrites ``relafford_drake/models/rm75/rm75.urdf``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

ALPHA_DEG = (0.0, -90.0, 90.0, -90.0, 90.0, -90.0, 90.0)
D = (0.2405, 0.0, 0.256, 0.0, 0.210, 0.0, 0.144)
LIMITS_DEG = (178.0, 130.0, 178.0, 135.0, 178.0, 128.0, 360.0)
EFFORTS = (60.0, 60.0, 30.0, 30.0, 10.0, 10.0, 10.0)
VELOCITY = 3.14
# Base and links 1–7 (kg); they sum to 7.8 kg.
MASSES = (0.9, 1.4, 1.1, 1.2, 1.0, 0.9, 0.7, 0.6)
RADII = (0.06, 0.05, 0.05, 0.045, 0.045, 0.04, 0.04, 0.035)

URDF_PATH = Path(__file__).resolve().parents[1] / "models" / "rm75" / "rm75.urdf"
URL = "package://relafford_drake/models/rm75/rm75.urdf"


def _rot_x(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[1, 0, 0, 0], [0, c, -s, 0], [0, s, c, 0], [0, 0, 0, 1.0]])


def _rot_z(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0, 0], [s, c, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1.0]])


def _trans_z(d: float) -> np.ndarray:
    T = np.eye(4)
    T[2, 3] = d
    return T


def dh_forward_kinematics(q) -> np.ndarray:
    """4×4 pose of the flange (frame 7) in the base frame, straight from the DH table."""
    T = np.eye(4)
    for alpha, d, theta in zip(ALPHA_DEG, D, q, strict=True):
        T = T @ _rot_x(np.radians(alpha)) @ _rot_z(theta) @ _trans_z(d)
    return T


def _origin(i: int) -> tuple[np.ndarray, float]:
    """xyz and roll of joint i's origin in link i−1 (RotX(α) · TransZ(d))."""
    alpha = np.radians(ALPHA_DEG[i])
    return (_rot_x(alpha) @ _trans_z(D[i]))[:3, 3], alpha


def _fmt(v) -> str:
    return " ".join(f"{0.0 if abs(x) < 1e-12 else x:.6g}" for x in v)


def _cylinder_inertia(m: float, r: float, h: float) -> tuple[float, float, float]:
    side = m * (3 * r * r + h * h) / 12.0
    return side, side, m * r * r / 2.0


def _segment(name: str, p: np.ndarray, r: float, rgba: str) -> tuple[str, np.ndarray, float]:
    """Visual + collision cylinder from the link origin to ``p`` (in the link frame)."""
    length = float(np.linalg.norm(p))
    if length < 1e-9:
        return "", np.zeros(3), 0.0
    u = p / length
    # Rotation taking z to u, as roll-pitch-yaw.
    pitch = np.arccos(np.clip(u[2], -1, 1))
    yaw = np.arctan2(u[1], u[0])
    geometry = f'<geometry><cylinder radius="{r:.4g}" length="{length:.6g}"/></geometry>'
    origin = f'<origin xyz="{_fmt(p / 2)}" rpy="0 {pitch:.9g} {yaw:.9g}"/>'
    text = (
        f'<visual name="{name}_segment">{origin}{geometry}'
        f'<material name="{rgba}"/></visual>'
        f'<collision name="{name}_segment_collision">{origin}{geometry}</collision>'
    )
    return text, p / 2, length


def urdf_text() -> str:
    """The RM75-B URDF (base ``rm75_base_link``, links ``rm75_link1..7``, flange = link 7)."""
    links = []
    joints = []
    names = ["rm75_base_link"] + [f"rm75_link{i}" for i in range(1, 8)]
    for k, name in enumerate(names):
        # Link k spans from its origin to the next joint's origin (the flange tip for link 7).
        if k < 7:
            p_next, _ = _origin(k)
        else:
            p_next = np.array([0.0, 0.0, 0.0])
        r = RADII[k]
        seg, com, length = _segment(name, p_next, r * 0.8, "grey" if k % 2 else "white")
        housing_h = 2.0 * r
        housing = (
            f'<visual name="{name}_housing"><origin xyz="0 0 0"/>'
            f'<geometry><cylinder radius="{r:.4g}" length="{housing_h:.4g}"/></geometry>'
            f'<material name="{"white" if k % 2 else "grey"}"/></visual>'
            f'<collision name="{name}_housing_collision"><origin xyz="0 0 0"/>'
            f'<geometry><cylinder radius="{r:.4g}" length="{housing_h:.4g}"/></geometry>'
            "</collision>"
        )
        if k == 0:
            housing = housing.replace('xyz="0 0 0"', f'xyz="0 0 {r:.4g}"')
            com = np.array([0.0, 0.0, 0.1])
        m = MASSES[k]
        ixx, iyy, izz = _cylinder_inertia(m, r, max(length, housing_h))
        links.append(
            f'<link name="{name}"><inertial><origin xyz="{_fmt(com)}"/><mass value="{m}"/>'
            f'<inertia ixx="{ixx:.6g}" ixy="0" ixz="0" iyy="{iyy:.6g}" iyz="0" izz="{izz:.6g}"/>'
            f"</inertial>{housing}{seg}</link>"
        )
    for i in range(7):
        xyz, alpha = _origin(i)
        lim = np.radians(LIMITS_DEG[i])
        joints.append(
            f'<joint name="rm75_joint{i + 1}" type="revolute">'
            f'<parent link="{names[i]}"/><child link="{names[i + 1]}"/>'
            f'<origin xyz="{_fmt(xyz)}" rpy="{alpha:.12g} 0 0"/><axis xyz="0 0 1"/>'
            f'<limit lower="{-lim:.9g}" upper="{lim:.9g}" effort="{EFFORTS[i]:g}" '
            f'velocity="{VELOCITY:g}"/><dynamics damping="0.5"/></joint>'
        )
    members = "".join(f'<drake:member link="{n}"/>' for n in names)
    return (
        '<?xml version="1.0"?>\n'
        "<!-- Realman RM75-B from its modified-DH table; generated by "
        "relafford_drake/scenes/rm75.py, do not edit. -->\n"
        '<robot name="rm75" xmlns:drake="http://drake.mit.edu">'
        '<material name="white"><color rgba="0.92 0.92 0.92 1"/></material>'
        '<material name="grey"><color rgba="0.35 0.36 0.4 1"/></material>'
        + "".join(links)
        + "".join(joints)
        + f'<drake:collision_filter_group name="rm75_arm">{members}'
        '<drake:ignored_collision_filter_group name="rm75_arm"/>'
        "</drake:collision_filter_group></robot>\n"
    )


def write_urdf(path: Path = URDF_PATH) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(urdf_text())
    return path


if __name__ == "__main__":
    print(write_urdf())
