"""Names of every element of the MuJoCo robot, in one place (the playground ``*_constants``
pattern): code that reads the model looks its ids up by these names once, never by index.

Legs are named by position; ``LEGS`` fixes their order everywhere (actuators, sensors, the
controller's arrays). The two tripods of alternating-tripod running are ``TRIPOD_A`` (front
left, middle right, hind left) and ``TRIPOD_B`` (the other three).
"""

from __future__ import annotations

MODEL_NAME = "rhex"
ROBOT_XML = "rhex.xml"
SCENE_XML = "scene.xml"
ASSETS_DIR = "assets"
"""Mesh files, relative to the model files (MJCF ``meshdir``)."""

LEGS = ("front_left", "middle_left", "hind_left", "front_right", "middle_right", "hind_right")
TRIPOD_A = ("front_left", "middle_right", "hind_left")
TRIPOD_B = ("front_right", "middle_left", "hind_right")
LEG_VARIANTS = ("flexible", "rslip", "rigid")

# bodies
CHASSIS = "chassis"
ROOT_JOINT = "root"
CHASSIS_GEOM = "chassis_shell"
FLOOR = "floor"


def leg_body(leg: str) -> str:
    """The leg's hip-fixed body (hub plus the rim piece clamped to it)."""
    return f"leg_{leg}"


def segment_body(leg: str, k: int) -> str:
    """Rim piece ``k`` >= 1 (counted from the hip toward the toe) of a jointed leg."""
    return f"leg_{leg}_seg{k}"


def segment_geom(leg: str, k: int) -> str:
    return f"leg_{leg}_rim{k}"


def hip_joint(leg: str) -> str:
    return f"hip_{leg}"


def rim_joint(leg: str, k: int) -> str:
    """Hinge between rim piece k-1 and k: the R-SLIP spring (rslip) or a flexure (flexible)."""
    return f"rim_{leg}_{k}"


def motor(leg: str) -> str:
    return f"motor_{leg}"


# sites and sensors
MARKERS = ("marker_front", "marker_rear_left", "marker_rear_right")
"""Motion-capture LEDs on top of the shell (the paper's GTMS has three)."""
IR_SITE = "ir_rangefinder"
IR_SENSOR = "ir_range"
IR_DOWN_SITE = "ir_down"
"""The downward rangefinder (GP2Y0A41SK0F) on its bracket ahead of the front face."""
IR_DOWN_SENSOR = "ir_down_range"
IMU_SITE = "imu"
IMU_QUAT = "imu_quat"
IMU_GYRO = "imu_gyro"
IMU_ACCEL = "imu_accel"
COM_POS_SENSOR = "com_pos"
"""subtreecom of the chassis: the whole robot's centre of mass (world frame)."""
COM_VEL_SENSOR = "com_vel"
"""subtreelinvel of the chassis: the whole robot's COM velocity (world frame)."""
HOME_KEY = "home"
"""Keyframe: standing, legs straight down, toes on the floor, motors at 0 V."""


def marker_sensor(marker: str) -> str:
    return f"{marker}_pos"


def hip_angle_sensor(leg: str) -> str:
    return f"hip_angle_{leg}"


def hip_speed_sensor(leg: str) -> str:
    return f"hip_speed_{leg}"


def motor_torque_sensor(leg: str) -> str:
    return f"motor_torque_{leg}"


# cameras (scene)
TRACKING_CAMERA = "side_tracking"
OVERVIEW_CAMERA = "overview"
