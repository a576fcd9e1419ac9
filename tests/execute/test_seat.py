"""Seating demonstrated targets on the anchor's connection sites, and judging an assembly
whose identical parts went to each other's places."""

from __future__ import annotations

import math

import numpy as np

from foonkit.compile import compile_plan
from foonkit.compile.assembly import assembly_results
from foonkit.compile.seat import box_symmetries, seat_target
from foonkit.geometry import make_transform, matrix_to_pose, relative_pose, rotation_transform
from foonkit.io.furniture import load_furniture
from foonkit.resources import default_scene, example, furniture_dir

SIDE = load_furniture(furniture_dir("side_table"))
TOP, LEG = SIDE.part("table_top").model, SIDE.part("leg#1").model
FLIP = rotation_transform((1.0, 0.0, 0.0), math.pi)  # the slab read upside down


def test_a_square_slab_has_eight_symmetries():
    names = [name for name, _ in box_symmetries(TOP.size)]
    assert len(names) == 8 and names[0] == "none"
    assert len(box_symmetries(LEG.size)) == 8  # 4 x 4 cm section: square about z too
    assert len(box_symmetries((0.9, 0.55, 0.05))) == 4


def test_a_near_miss_read_through_the_flipped_slab_is_seated_on_its_hole():
    hole = next(s for s in TOP.sites if s.name == "hole3")
    true = make_transform(hole.position)
    seen = FLIP @ true  # the estimator's frame for the top is the flipped one
    seen[:3, 3] += (0.006, -0.004, 0.035)  # 6 mm across, 3.5 cm short of home
    seat = seat_target(seen, LEG, TOP)
    assert seat.site == "hole3" and seat.symmetry != "none"
    np.testing.assert_allclose(seat.T_anchor_part[:3, 3], hole.position, atol=1e-9)
    # through another symmetry the same estimate sits on another hole; with all taken, none
    assert seat_target(seen, LEG, TOP, taken={"hole3"}).site != "hole3"
    assert seat_target(seen, LEG, TOP, taken={"hole1", "hole2", "hole3", "hole4"}) is None
    # read through the identity alone, the next hole is too far
    assert seat_target(seen, LEG, TOP, {"hole3"}, [("none", np.eye(3))]) is None
    assert seat_target(make_transform((0.6, 0.0, 0.0)), LEG, TOP) is None  # on the bench


def test_compile_seats_every_leg_of_a_flipped_demonstration():
    from foonkit.check.load import load_document

    plan = load_document(example("ikea/demo") / "plan.json", "plan")
    for action in plan.actions:
        pose = action.params.get("target_pose")
        if pose is not None:  # read through the flipped top, a few millimetres off
            T = FLIP @ make_transform(pose["position"], pose["quaternion"])
            T[:3, 3] += (0.004, 0.003, 0.02)
            seen = matrix_to_pose(T, pose["frame"]).model_dump(mode="json")
            action.params["target_pose"] = seen
    for node in plan.objects:
        node.pose = None
    program = compile_plan(plan, default_scene("side_table"))
    seated = program.extra["seated"]
    assert sorted(n["site"] for n in seated.values()) == ["hole1", "hole2", "hole3", "hole4"]
    assert len({n["anchor_symmetry"] for n in seated.values()}) == 1  # one frame for the plan


def test_identical_parts_in_each_others_places_are_assembled():
    top = make_transform((0.1, 0.2, 0.7))
    quarter = rotation_transform((0.0, 0.0, 1.0), math.pi / 2)
    final = {"table_top": top}
    order = {"leg#1": "leg#2", "leg#2": "leg#1", "leg#3": "leg#4", "leg#4": "leg#3"}
    for leg, place in order.items():
        final[leg] = top @ SIDE.part(place).T_top_part @ quarter  # swapped and turned
    results = assembly_results(final, SIDE, "table_top")
    assert all(r.ok for r in results) and {r.part: r.matched for r in results} == order
    final["leg#4"] = final["leg#4"] @ rotation_transform((1.0, 0.0, 0.0), 0.3)  # tilted
    tilted = {r.part: r for r in assembly_results(final, SIDE, "table_top")}
    assert not tilted["leg#4"].ok and tilted["leg#1"].ok
    assert relative_pose(top, final["leg#1"]).shape == (4, 4)
