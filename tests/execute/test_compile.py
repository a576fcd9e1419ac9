"""Compilation: the demo's true plan into motion primitives, and the input errors it reports."""

import copy
import json
import math

import numpy as np
import pytest

from foonkit.check.load import load_document
from foonkit.compile import compile_plan, compile_plan_file, read_program, write_program
from foonkit.compile.cell import nominal_placements
from foonkit.compile.compiler import max_turns_per_grasp
from foonkit.errors import InputError
from foonkit.geometry import (
    compose,
    make_transform,
    matrix_to_pose,
    pose_to_matrix,
    relative_pose,
    transform_points,
)
from foonkit.io.furniture import load_furniture
from foonkit.resources import example, furniture_dir
from foonkit.schema.common import Pose
from foonkit.schema.plan import Plan

PLAN = example("ikea/demo") / "plan.json"
SCENE = furniture_dir("side_table") / "scene.json"


@pytest.fixture(scope="module")
def program():
    return compile_plan_file(PLAN, SCENE)


def plan_data() -> dict:
    return json.loads(PLAN.read_text(encoding="utf-8"))


def test_every_unit_becomes_its_domain_primitive(program):
    assert [u.primitive for u in program.units[:6]] == [
        "flip", "pick", "align", "screw", "tighten", "pick",
    ]  # fmt: skip
    assert program.units[-1].primitive == "flip" and len(program.units) == 18
    assert program.anchor == "table_top" and program.domain == "ikea_lack_side_table"
    kinds = [p.kind for p in program.units[3].primitives]
    # spin: an axial grasp, then the turns in chunks the wrist can do, a regrasp between
    assert kinds[0] == "grasp" and kinds.count("screw") >= 2 and "regrasp" in kinds
    assert [p.kind for p in program.units[4].primitives][-1] == "tighten"


def test_screw_turns_follow_the_thread_and_the_wrist_range(program):
    spin, tighten = program.units[3], program.units[4]
    screws = [p for u in (spin, tighten) for p in u.primitives if p.kind == "screw"]
    advance = sum(p.params["advance"] for p in screws)
    turns = sum(p.params["turns"] for p in screws)
    pitch = screws[0].params["pitch"]
    assert math.isclose(turns, advance / pitch, rel_tol=1e-4)
    assert screws[-1].params.get("final") is True and screws[-1].params["depth"] == 0.0
    most = max_turns_per_grasp("ur5e", 4)
    assert 1.0 < most < 2.0
    # between regrasps the turns never exceed what one grasp allows
    done = 0.0
    for p in [p for u in (spin, tighten) for p in u.primitives]:
        if p.kind in ("grasp", "regrasp"):
            done = 0.0
        elif p.kind == "screw":
            done += p.params["turns"]
            assert done <= most + 1e-6


def test_targets_are_the_plans_poses_through_the_anchor(program):
    plan = load_document(PLAN, "plan")
    tighten = next(a for a in plan.actions if a.id == "a5")  # leg#3 in the demo
    T_top_leg = pose_to_matrix(Pose.model_validate(tighten.params["target_pose"]))
    final = program.units[4].primitives[-1]
    assert final.kind == "tighten" and final.part == "leg#3"
    assert final.anchor_target.frame == "object:table_top"
    assert np.allclose(pose_to_matrix(final.anchor_target), T_top_leg, atol=1e-6)
    # in the world: through the top's nominal pose, turned over by the first unit
    T_world_top = pose_to_matrix(program.units[0].primitives[0].target)
    assert np.allclose(pose_to_matrix(final.target), T_world_top @ T_top_leg, atol=1e-5)
    # the aligned pose is the seated one, backed out along the screw axis and turned back
    align = program.units[2].primitives[0]
    T_seated_aligned = relative_pose(T_top_leg, pose_to_matrix(align.anchor_target))
    assert np.isclose(T_seated_aligned[2, 3], -align.params["depth"], atol=1e-6)


def test_flip_turns_the_top_over_in_place():
    scene = load_document(SCENE, "scene")
    T0 = nominal_placements(scene)["table_top"]
    program = compile_plan_file(PLAN, SCENE)
    T1 = pose_to_matrix(program.units[0].primitives[0].target)
    assert T1[:3, 2] @ T0[:3, 2] < -0.999  # upside down
    assert np.allclose(T1[:3, 3], T0[:3, 3], atol=1e-6)  # a symmetric slab rests where it was


def test_the_final_flip_stands_the_table_on_its_legs(program):
    T = pose_to_matrix(program.units[-1].primitives[0].target)
    furniture = load_furniture(furniture_dir("side_table"))
    lowest = min(
        float(transform_points(compose(T, p.T_top_part), p.model.mesh.vertices)[:, 2].min())
        for p in furniture.parts
    )
    assert abs(lowest) < 1e-6 and T[2, 2] > 0.999
    assert program.units[-1].primitives[0].params["carried"] == ["leg#1", "leg#2", "leg#3", "leg#4"]


def test_program_file_round_trip(program, tmp_path):
    path = tmp_path / "program.json"
    write_program(program, path)
    again = read_program(path)
    assert again == program
    write_program(again, tmp_path / "again.json")
    assert (tmp_path / "again.json").read_bytes() == path.read_bytes()


def test_a_pose_seen_in_the_demonstration_camera_is_taken_through_the_anchor():
    data = plan_data()
    T_demo_top = make_transform((0.1, -0.2, 0.9), (0.2, 0.1, 0.0, 0.97))
    tighten = next(a for a in data["actions"] if a["id"] == "a5")
    T_top_leg = pose_to_matrix(Pose.model_validate(tighten["params"]["target_pose"]))
    T_demo_leg = T_demo_top @ T_top_leg
    tighten["params"]["target_pose"] = matrix_to_pose(T_demo_leg, "demo_camera").model_dump()
    top_node = next(o for o in data["objects"] if o["id"] == "o6")
    top_node["pose"] = matrix_to_pose(T_demo_top, "demo_camera").model_dump()
    for o in data["objects"]:
        if o["id"] == "o10":
            o.pop("pose")
    program = compile_plan(Plan.model_validate(data), SCENE)
    final = program.units[4].primitives[-1]
    assert np.allclose(pose_to_matrix(final.anchor_target), T_top_leg, atol=1e-6)


# ---------------------------------------------------------------- bad input


def test_an_action_without_a_primitive_names_the_action_and_the_domain():
    data = plan_data()
    data["actions"][1]["label"] = "juggle"
    data["actions"][1]["params"].pop("primitive")
    with pytest.raises(InputError) as info:
        compile_plan(Plan.model_validate(data), SCENE)
    message = str(info.value)
    assert "'juggle'" in message and "ikea_lack_side_table" in message and "u2" in message


def test_a_primitive_foonkit_cannot_compile_is_named():
    data = plan_data()
    data["actions"][1]["label"] = "juggle"
    data["actions"][1]["params"]["primitive"] = "juggle_balls"
    with pytest.raises(InputError, match="'juggle_balls'.*cannot compile"):
        compile_plan(Plan.model_validate(data), SCENE)


def test_a_scene_missing_a_part_the_plan_needs_names_the_part(tmp_path):
    scene = json.loads(SCENE.read_text())
    scene["parts"] = [p for p in scene["parts"] if p["id"] != "leg#3"]
    folder = tmp_path / "cell"
    folder.mkdir()
    for f in furniture_dir("side_table").iterdir():
        if f.name != "scene.json":
            (folder / f.name).write_bytes(f.read_bytes())
    (folder / "scene.json").write_text(json.dumps(scene))
    with pytest.raises(InputError) as info:
        compile_plan_file(PLAN, folder / "scene.json")
    assert "'leg#3'" in str(info.value) and "scene" in str(info.value)


def test_a_plan_without_the_poses_the_executor_needs_is_refused():
    data = plan_data()
    for a in data["actions"]:
        a["params"].pop("target_pose", None)
    for o in data["objects"]:
        o.pop("pose", None)
    with pytest.raises(InputError) as info:
        compile_plan(Plan.model_validate(data), SCENE)
    message = str(info.value)
    assert "u3" in message and "leg#3" in message and "target pose" in message


def test_a_target_in_another_frame_is_refused():
    data = copy.deepcopy(plan_data())
    tighten = next(a for a in data["actions"] if a["id"] == "a5")
    tighten["params"]["target_pose"]["frame"] = "world"
    with pytest.raises(InputError, match="frame 'world'"):
        compile_plan(Plan.model_validate(data), SCENE)
