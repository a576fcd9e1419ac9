"""The ``pybullet`` executor: a UR5e with a Robotiq 2F-85 gripper in pybullet."""

from .executor import PyBulletExecutor

__all__ = ["PyBulletExecutor"]
