"""A floating parallel-jaw gripper: prismatic x, y, z, yaw, and two fingers (no arm, no IK).

Built from a URDF written from GripperConfig, so every size is a named constant. The
closing axis is the palm's y axis; each finger joint q in [0, stroke/2] is the gap
between that finger and the centre.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

from ..config import GripperConfig

_LINK = """  <link name="{name}">
    <inertial><mass value="{mass}"/><inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" iyz="0" izz="1e-4"/></inertial>
{body}  </link>
"""
_BOX = """    <{kind}><origin xyz="{xyz}"/><geometry><box size="{size}"/></geometry>{mat}</{kind}>
"""
_JOINT = """  <joint name="{name}" type="{type}"><parent link="{parent}"/><child link="{child}"/>
    <origin xyz="{xyz}"/><axis xyz="{axis}"/><limit lower="{lo}" upper="{hi}" effort="500" velocity="2"/></joint>
"""
JOINTS = ("x", "y", "z", "yaw", "left", "right")


def gripper_urdf(g: GripperConfig) -> str:
    half = g.stroke_m / 2
    palm = f"{g.finger_thick_m * 2 + g.stroke_m + 0.01} {g.finger_depth_m + 0.01} 0.02"
    finger = f"{g.finger_thick_m} {g.finger_depth_m} {g.finger_len_m}"
    fz = -(0.01 + g.finger_len_m / 2)
    grey = '<material name="grey"><color rgba="0.3 0.3 0.32 1"/></material>'
    links = [
        _LINK.format(name="base", mass=0, body=""),
        _LINK.format(name="lx", mass=0.1, body=""),
        _LINK.format(name="ly", mass=0.1, body=""),
        _LINK.format(name="lz", mass=0.1, body=""),
        _LINK.format(name="palm", mass=0.2, body=_BOX.format(kind="visual", xyz="0 0 0", size=palm, mat=grey)
                     + _BOX.format(kind="collision", xyz="0 0 0", size=palm, mat="")),
    ]
    for side in ("left", "right"):
        links.append(_LINK.format(name=side, mass=0.05,
                                  body=_BOX.format(kind="visual", xyz=f"0 0 {fz}", size=finger, mat=grey)
                                  + _BOX.format(kind="collision", xyz=f"0 0 {fz}", size=finger, mat="")))
    off = g.finger_thick_m / 2
    joints = [
        _JOINT.format(name="x", type="prismatic", parent="base", child="lx", xyz="0 0 0", axis="1 0 0", lo=-2, hi=2),
        _JOINT.format(name="y", type="prismatic", parent="lx", child="ly", xyz="0 0 0", axis="0 1 0", lo=-2, hi=2),
        _JOINT.format(name="z", type="prismatic", parent="ly", child="lz", xyz="0 0 0", axis="0 0 1", lo=-1, hi=3),
        _JOINT.format(name="yaw", type="revolute", parent="lz", child="palm", xyz="0 0 0", axis="0 0 1",
                      lo=-7, hi=7),
        _JOINT.format(name="left", type="prismatic", parent="palm", child="left", xyz=f"0 {off} 0", axis="0 1 0",
                      lo=0, hi=half),
        _JOINT.format(name="right", type="prismatic", parent="palm", child="right", xyz=f"0 {-off} 0",
                      axis="0 -1 0", lo=0, hi=half),
    ]
    return '<?xml version="1.0"?>\n<robot name="semba_gripper">\n' + "".join(links) + "".join(joints) + "</robot>\n"


def load_gripper(client, g: GripperConfig, park: tuple[float, float, float]) -> int:
    with tempfile.TemporaryDirectory() as d:
        path = Path(d) / "gripper.urdf"
        path.write_text(gripper_urdf(g))
        body = client.loadURDF(str(path), basePosition=(0, 0, 0), useFixedBase=True)
    for j in range(client.getNumJoints(body)):
        client.changeDynamics(body, j, lateralFriction=g.friction, spinningFriction=0.01, frictionAnchor=1)
        client.setJointMotorControl2(body, j, client.VELOCITY_CONTROL, force=0)
    return body
