"""Robot models shipped by the ``example-robot-data`` package, by name (no network).

``example-robot-data`` installs its URDF files under ``<prefix>/share/example-robot-data/robots``
(the cmeel prefix inside site-packages); this module finds them through the package's installed
file list, so nothing is downloaded at run time.  Only fixed-base arms are listed.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path as FilePath

from ..errors import SchemaError

__all__ = ["ROBOTS", "RobotModel", "robot_directory", "robot_urdf"]


@dataclass(frozen=True)
class RobotModel:
    """One shipped robot: its URDF file (relative to the data's ``robots/`` folder), the joints
    locked by default (e.g. gripper fingers, at their neutral value) and the tool frame."""

    urdf: str
    description: str
    locked: tuple[str, ...] = ()
    tool_frame: str = ""


ROBOTS: dict[str, RobotModel] = {
    "ur3": RobotModel("ur_description/urdf/ur3_robot.urdf", "Universal Robots UR3", (), "tool0"),
    "ur5": RobotModel("ur_description/urdf/ur5_robot.urdf", "Universal Robots UR5", (), "tool0"),
    "ur10": RobotModel("ur_description/urdf/ur10_robot.urdf", "Universal Robots UR10", (), "tool0"),
    "ur3_limited": RobotModel(
        "ur_description/urdf/ur3_joint_limited_robot.urdf", "UR3, joints limited to ±π", (), "tool0"
    ),
    "ur5_limited": RobotModel(
        "ur_description/urdf/ur5_joint_limited_robot.urdf", "UR5, joints limited to ±π", (), "tool0"
    ),
    "ur10_limited": RobotModel(
        "ur_description/urdf/ur10_joint_limited_robot.urdf",
        "UR10, joints limited to ±π",
        (),
        "tool0",
    ),
    "panda": RobotModel(
        "panda_description/urdf/panda.urdf",
        "Franka Emika Panda (7 joints; the two finger joints locked)",
        ("panda_finger_joint1", "panda_finger_joint2"),
        "panda_hand_tcp",
    ),
    "z1": RobotModel(
        "z1_description/urdf/z1.urdf",
        "Unitree Z1 (6 joints; the gripper locked)",
        ("jointGripper",),
    ),
    "xarm7": RobotModel("xarm_description/urdf/xarm7.urdf", "UFACTORY xArm 7", (), "link_eef"),
    "so101": RobotModel(
        "so_arm_description/urdf/so101.urdf",
        "SO-101 arm (5 joints; the gripper locked)",
        ("gripper",),
        "gripper_frame_link",
    ),
    "talos_arm": RobotModel(
        "talos_data/robots/talos_left_arm.urdf",
        "PAL TALOS left arm (6 joints; the gripper locked)",
        ("gripper_left_joint",),
    ),
    "double_pendulum": RobotModel(
        "double_pendulum_description/urdf/double_pendulum.urdf", "double pendulum (no limits)"
    ),
    "asr_twodof": RobotModel("asr_twodof_description/urdf/TwoDofs.urdf", "planar 2-DOF arm"),
    "finger_edu": RobotModel(
        "finger_edu_description/robots/finger_edu.urdf", "ODRI finger (3 joints)"
    ),
}


def robot_directory() -> FilePath:
    """The installed ``robots/`` folder of example-robot-data."""
    from importlib import metadata

    try:
        dist = metadata.distribution("example-robot-data")
    except metadata.PackageNotFoundError:
        raise SchemaError(
            "system.robot",
            "needs the example-robot-data package (pip install example-robot-data)",
            None,
            show_value=False,
        ) from None
    for f in dist.files or ():
        parts = f.parts
        if "example-robot-data" in parts and "robots" in parts:
            full = FilePath(str(dist.locate_file(f)))
            k = parts.index("robots")
            return full.parents[len(parts) - k - 2]
    raise SchemaError(
        "system.robot",
        "the installed example-robot-data package has no robots/ folder",
        None,
        show_value=False,
    )


def robot_urdf(name: str) -> tuple[FilePath, RobotModel]:
    """The URDF file of a shipped robot and its table entry."""
    if not isinstance(name, str) or name not in ROBOTS:
        raise SchemaError(
            "system.robot", f"unknown robot (known: {', '.join(sorted(ROBOTS))})", name
        )
    entry = ROBOTS[name]
    path = robot_directory() / entry.urdf
    if not path.is_file():
        raise SchemaError("system.robot", f"the URDF file {path} is not installed", name)
    return path, entry
