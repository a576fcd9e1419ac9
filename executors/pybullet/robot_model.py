"""The arm and gripper as one URDF: a UR5e with a Robotiq 2F-85, both from airo-models.

airo-models ships the UR5e (``base_link`` REP-103: x forward) and the 2F-85 as separate URDFs
that pybullet loads. foonkit writes one URDF with the gripper's links renamed ``gripper_*`` and
fixed to ``tool0``, mesh paths made absolute, Drake's extensions dropped, real masses on the
gripper (0.925 kg in all, Robotiq's datasheet) and a tiny inertia on the frame-only links
that pybullet would otherwise give 1 kg each. The 2F-85's four-bar linkage is closed by
driving every finger joint from the one ``finger_joint`` angle (its mimic multipliers).
"""

from __future__ import annotations

import math
import re
import tempfile
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from functools import cache
from pathlib import Path

import numpy as np

from ...errors import InputError

#: Names of the six arm joints, base to wrist.
ARM_JOINTS = (
    "shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint", "wrist_1_joint",
    "wrist_2_joint", "wrist_3_joint",
)  # fmt: skip
#: Gripper joints driven from ``finger_joint`` and their multipliers (the URDF's mimic tags).
FINGER_MIMIC = {
    "gripper_finger_joint": 1.0,
    "gripper_left_inner_knuckle_joint": 1.0,
    "gripper_left_inner_finger_joint": -1.0,
    "gripper_right_outer_knuckle_joint": 1.0,
    "gripper_right_inner_knuckle_joint": 1.0,
    "gripper_right_inner_finger_joint": -1.0,
}
#: The links whose contact with a part makes a grasp: the finger pads and the inner fingers.
LEFT_FINGER = ("gripper_left_inner_finger_pad", "gripper_left_inner_finger")
RIGHT_FINGER = ("gripper_right_inner_finger_pad", "gripper_right_inner_finger")
#: Finger angle when open and fully closed (radians of ``finger_joint``).
FINGER_OPEN, FINGER_CLOSED = 0.0, 0.8
#: Gap between the finger pads against finger angle (measured from the URDF's kinematics).
PAD_GAP = ((0.0, 0.086), (0.1, 0.0771), (0.2, 0.0675), (0.3, 0.0572), (0.4, 0.0466),
           (0.5, 0.0356), (0.6, 0.0242), (0.7, 0.0128), (0.8, 0.0014))  # fmt: skip


def finger_angle_for(gap: float) -> float:
    """The finger angle that leaves ``gap`` metres between the pads (clipped to the range)."""
    angles, gaps = zip(*PAD_GAP, strict=True)
    return float(np.interp(gap, gaps[::-1], angles[::-1]))


#: Tool centre point: between the finger pads, along tool0's z axis (metres). The pads' centre
#: is at 0.130 m open and 0.142 m closed on a 4 cm part (measured from the URDF's kinematics).
TCP_OFFSET = 0.142
#: Robotiq 2F-85 mass (datasheet) and the mass of its links in airo-models' URDF.
GRIPPER_MASS = 0.925
#: UR5e joint limits (UR's ROS 2 joint_limits.yaml: pi rad/s, pi rad/s^2), scaled by 0.9.
LIMIT_SCALE = 0.9
VELOCITY_LIMIT = math.pi * LIMIT_SCALE
ACCELERATION_LIMIT = math.pi * LIMIT_SCALE
#: Link masses for links that only carry a frame.
FRAME_ONLY_MASS = 1e-4


def _urdf_root(path: Path) -> ET.Element:
    text = path.read_text(encoding="utf-8")
    # airo-models uses Drake's extensions without declaring their namespace
    text = re.sub(r"<robot\b", '<robot xmlns:drake="http://drake.mit.edu/ns"', text, count=1)
    root = ET.fromstring(text)
    for element in list(root):
        if element.tag.startswith("{") or element.tag == "transmission":
            root.remove(element)
    for element in root.iter():
        for key in [k for k in element.attrib if k.startswith("{")]:
            del element.attrib[key]
        if element.tag == "mesh":
            element.set("filename", str((path.parent / element.get("filename")).resolve()))
    return root


def _set_inertial(link: ET.Element, mass: float) -> None:
    inertial = link.find("inertial")
    if inertial is None:
        inertial = ET.SubElement(link, "inertial")
        ET.SubElement(inertial, "origin", xyz="0 0 0", rpy="0 0 0")
        i = 1e-8
        ET.SubElement(
            inertial, "inertia", ixx=f"{i}", iyy=f"{i}", izz=f"{i}", ixy="0", ixz="0", iyz="0"
        )  # noqa: E501
    node = inertial.find("mass")
    if node is None:
        node = ET.SubElement(inertial, "mass")
    node.set("value", f"{mass:.6g}")


def combined_urdf_text(arm: str = "ur5e", gripper: str = "robotiq_2f_85") -> str:
    """The URDF text of ``arm`` with ``gripper`` fixed to its ``tool0``."""
    try:
        import airo_models
    except ImportError:
        raise InputError(
            "the pybullet executor needs airo-models: pip install 'foonkit[sim]'"
        ) from None
    try:
        arm_root = _urdf_root(Path(airo_models.get_urdf_path(arm)))
        grip_root = _urdf_root(Path(airo_models.get_urdf_path(gripper)))
    except ValueError as exc:
        raise InputError(f"robot model not available: {exc}") from None
    for link in grip_root.findall("link"):
        link.set("name", "gripper_" + link.get("name"))
    for joint in grip_root.findall("joint"):
        joint.set("name", "gripper_" + joint.get("name"))
        for tag in ("parent", "child"):
            joint.find(tag).set("link", "gripper_" + joint.find(tag).get("link"))
        mimic = joint.find("mimic")
        if mimic is not None:
            joint.remove(mimic)  # pybullet ignores mimic; foonkit drives the joints together
    grip_links = grip_root.findall("link")
    moving = sum(
        float(link.find("inertial/mass").get("value"))
        for link in grip_links
        if link.find("inertial") is not None and link.get("name") != "gripper_base_link_inertia"
    )
    for link in grip_links:
        if link.get("name") == "gripper_base_link_inertia":
            _set_inertial(link, GRIPPER_MASS - moving)
        elif link.find("inertial") is None:
            _set_inertial(link, FRAME_ONLY_MASS)
    for link in arm_root.findall("link"):
        if link.find("inertial") is None:
            _set_inertial(link, FRAME_ONLY_MASS)
    for element in grip_root:
        if element.tag in ("link", "joint"):
            arm_root.append(element)
    mount = ET.SubElement(arm_root, "joint", name="tool0_gripper_mount", type="fixed")
    ET.SubElement(mount, "parent", link="tool0")
    ET.SubElement(mount, "child", link="gripper_base_link")
    ET.SubElement(mount, "origin", xyz="0 0 0", rpy="0 0 0")
    return ET.tostring(arm_root, encoding="unicode")


def display_urdf_text(arm: str = "ur5e", gripper: str = "robotiq_2f_85") -> str:
    """:func:`combined_urdf_text` for viewers, to write beside a motion record: the visual
    geometry only (collision shapes dropped), each mesh named ``package://airo_models/<path
    in that package>`` so that the file does not depend on where this process found it."""
    import airo_models

    package = Path(airo_models.__file__).resolve().parent
    root = ET.fromstring(combined_urdf_text(arm, gripper))
    for link in root.findall("link"):
        for collision in link.findall("collision"):
            link.remove(collision)
    for mesh in root.iter("mesh"):
        path = Path(mesh.get("filename")).resolve()
        if path.is_relative_to(package):
            mesh.set("filename", "package://airo_models/" + path.relative_to(package).as_posix())
    return ET.tostring(root, encoding="unicode")


@cache
def combined_urdf(arm: str = "ur5e", gripper: str = "robotiq_2f_85") -> Path:
    """A file with :func:`combined_urdf_text` (written once per process)."""
    folder = Path(tempfile.mkdtemp(prefix="foonkit-robot-"))
    path = folder / f"{arm}_{gripper}.urdf"
    path.write_text(combined_urdf_text(arm, gripper), encoding="utf-8")
    return path


@dataclass
class RobotIndex:
    """Joint and link indices of the loaded robot body."""

    body: int
    arm: list[int]
    fingers: list[int]  # the FINGER_MIMIC joints, in that order
    multipliers: np.ndarray
    links: dict[str, int]
    lower: np.ndarray  # arm joint limits
    upper: np.ndarray
    efforts: np.ndarray

    @classmethod
    def of(cls, p, body: int, client: int) -> RobotIndex:
        joints, links = {}, {}
        lower, upper, efforts = [], [], []
        for i in range(p.getNumJoints(body, physicsClientId=client)):
            info = p.getJointInfo(body, i, physicsClientId=client)
            joints[info[1].decode()] = i
            links[info[12].decode()] = i
        arm = [joints[n] for n in ARM_JOINTS]
        for i in arm:
            info = p.getJointInfo(body, i, physicsClientId=client)
            lower.append(info[8])
            upper.append(info[9])
            efforts.append(info[10])
        return cls(
            body=body,
            arm=arm,
            fingers=[joints[n] for n in FINGER_MIMIC],
            multipliers=np.array(list(FINGER_MIMIC.values())),
            links=links,
            lower=np.array(lower),
            upper=np.array(upper),
            efforts=np.array(efforts),
        )

    def finger_positions(self, angle: float) -> np.ndarray:
        return self.multipliers * angle
