"""Robot parameters, kinematics and operational-space dynamics (NumPy only, no MuJoCo)."""

from .params import RobotParams, read_params
from .robot import ModelState, Robot, load_robot

__all__ = ["Robot", "RobotParams", "ModelState", "load_robot", "read_params"]
