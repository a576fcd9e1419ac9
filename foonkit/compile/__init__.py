"""Compilation: a plan and a robot cell's scene in, a program of motion primitives out.

Each functional unit of the plan, in execution order, becomes the motion primitives of its
domain action's ``primitive`` template (pick, place, align, screw, tighten, flip, rotate,
push, ...), with the target pose of the part it moves. Target poses the plan stores relative
to the anchor object (the table top) are kept relative to it (``anchor_target``) and also
resolved into the world frame through the anchor's nominal pose in the scene (``target``):
an executor that observes the anchor in its setup camera re-resolves them
(:func:`foonkit.geometry.interpret_pose`). Nothing here needs a simulator.
"""

from .compiler import bundled_scene_for, compile_plan, compile_plan_file
from .files import read_program, write_program
from .thread import Thread

__all__ = [
    "Thread",
    "bundled_scene_for",
    "compile_plan",
    "compile_plan_file",
    "read_program",
    "write_program",
]
