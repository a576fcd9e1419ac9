"""The rendered images agree with the recorded ground truth, and the ground truth with itself."""

from __future__ import annotations

import json

import numpy as np
import pytest

from foonkit.geometry import (
    invert,
    make_transform,
    pose_to_matrix,
    rotation_angle,
    transform_points,
)
from foonkit.io.furniture import load_furniture
from foonkit.io.mesh import point_to_mesh_distance, sample_surface
from foonkit.io.recording import Recording
from foonkit.schema.common import Pose
from foonkit.synth.generate import default_scene_path


def _load(folder):
    rec = Recording(folder)
    ann = rec.annotations()
    synth = json.loads((folder / "synth.json").read_text())
    furniture = load_furniture(default_scene_path(synth["furniture"]).parent)
    return rec, ann, synth, furniture


def _T(d):
    return pose_to_matrix(Pose.model_validate(d))


def _frames_to_check(rec, step=7):
    return range(0, len(rec), step)


def test_masks_agree_with_projected_part_models(tiny_recording):
    rec, ann, _, furniture = _load(tiny_recording[0])
    K = rec.camera.K
    rng = np.random.default_rng(0)
    agree = total = 0
    for i in _frames_to_check(rec):
        mask, depth = rec.mask(i), rec.depth(i)
        for obj in ann["frames"][i]["objects"]:
            part = furniture.part(obj["id"])
            pts = transform_points(_T(obj["pose"]), sample_surface(part.model.mesh, 3000, rng))
            uv = pts @ K.T
            u = np.round(uv[:, 0] / uv[:, 2]).astype(int)
            v = np.round(uv[:, 1] / uv[:, 2]).astype(int)
            inside = (u >= 0) & (u < rec.camera.width) & (v >= 0) & (v < rec.camera.height)
            u, v, z = u[inside], v[inside], pts[inside, 2]
            visible = np.abs(depth[v, u] - z) < 0.004  # the point is what the pixel sees
            agree += int((mask[v[visible], u[visible]] == part.model.class_id).sum())
            total += int(visible.sum())
    assert total > 1000
    # disagreements are silhouette pixels where a touching part lies at the same depth
    assert agree / total > 0.95, (agree, total)


def test_depth_back_projects_onto_the_part_surfaces(tiny_recording):
    rec, ann, _, furniture = _load(tiny_recording[0])
    K_inv = np.linalg.inv(rec.camera.K)
    errors = []
    for i in _frames_to_check(rec):
        mask, depth = rec.mask(i), rec.depth(i)
        by_class = {}
        for obj in ann["frames"][i]["objects"]:
            by_class.setdefault(furniture.part(obj["id"]).model.class_id, []).append(obj)
        for cls, objs in by_class.items():
            v, u = np.nonzero((mask == cls) & (depth > 0))
            rays = np.stack([u, v, np.ones_like(u)], axis=1) @ K_inv.T
            pts = rays * depth[v, u][:, None]
            nearest = np.full(len(pts), np.inf)
            for obj in objs:
                local = transform_points(invert(_T(obj["pose"])), pts)
                nearest = np.minimum(
                    nearest, point_to_mesh_distance(furniture.part(obj["id"]).model.mesh, local)
                )
            errors.append(nearest)
    errors = np.concatenate(errors)
    assert len(errors) > 500
    assert np.median(errors) < 0.002 and np.quantile(errors, 0.95) < 0.005, np.quantile(
        errors, [0.5, 0.95, 1]
    )


def test_parts_move_only_while_held(tiny_recording):
    _, _, synth, furniture = _load(tiny_recording[0])
    frames = synth["frames"]
    moved_while_held = set()
    for prev, cur in zip(frames, frames[1:], strict=False):
        for part_id, pose in cur["parts"].items():
            a, b = _T(prev["parts"][part_id]), _T(pose)
            moved = np.linalg.norm(a[:3, 3] - b[:3, 3]) > 1e-6 or rotation_angle(a, b) > 1e-6
            if moved:
                assert part_id in cur["held"], (cur["index"], part_id)
                moved_while_held.add(part_id)
    assert moved_while_held == {p.id for p in furniture.parts}


def test_labels_agree_with_what_the_parts_do(tiny_recording):
    rec, ann, synth, furniture = _load(tiny_recording[0])
    frames, segments = synth["frames"], synth["segments"]
    labels = [f["actions"][0]["label"] for f in ann["frames"]]
    assert len(labels) == len(rec) == len(frames)
    for seg in segments:
        assert set(labels[seg["start"] : seg["end"] + 1]) == {seg["label"]}
        first, last = frames[max(seg["start"] - 1, 0)], frames[seg["end"]]
        held = set(frames[seg["end"]]["held"])
        if seg["label"] == "NA":
            assert held == set()
            continue
        assert seg["part"] in held
        assert seg["end"] - seg["start"] + 1 >= synth["min_action_frames"] == 10
        T0, T1 = _T(first["parts"][seg["part"]]), _T(last["parts"][seg["part"]])
        T_top = _T(last["parts"]["table_top"])
        if seg["label"] in {"flip table top", "flip table"}:
            assert np.isclose(rotation_angle(T0, T1), np.pi, atol=1e-4)
        elif seg["label"] == "tighten leg":
            assembled = furniture.part(seg["part"]).T_top_part
            assert np.allclose(invert(T_top) @ T1, assembled, atol=1e-5)
            assert T1[2, 3] < T0[2, 3]  # screwed down into the upside-down top
        elif seg["label"] == "align leg screw with table thread":
            # the screw axis ends on the hole axis, pointing into the top
            assembled = furniture.part(seg["part"]).T_top_part
            rel = invert(assembled) @ invert(T_top) @ T1
            assert np.allclose(rel[:2, 3], 0, atol=1e-6) and -0.05 < rel[2, 3] < 0
            assert np.isclose(rel[2, 2], 1.0)
        elif seg["label"] == "spin leg":
            assert rotation_angle(T0, T1) > 0.5 or np.isclose(rotation_angle(T0, T1), 0, atol=1e-6)
    # every leg goes through the IKEA ASM order
    per_leg = {}
    for seg in segments:
        if seg["part"] and seg["part"].startswith("leg"):
            per_leg.setdefault(seg["part"], []).append(seg["label"])
    expected = ["pick up leg", "align leg screw with table thread", "spin leg", "tighten leg"]
    assert set(per_leg) == {p.id for p in furniture.legs}
    for labels_of_leg in per_leg.values():
        while labels_of_leg[:2] == ["pick up leg", "lay down leg"]:  # put back, picked up again
            labels_of_leg = labels_of_leg[2:]
        assert labels_of_leg == expected
    assert [s["label"] for s in segments if s["action"]][0] == "flip table top"
    assert [s["label"] for s in segments if s["action"]][-1] == "flip table"


def test_final_table_stands_assembled(tiny_recording):
    _, _, synth, furniture = _load(tiny_recording[0])
    last = synth["frames"][-1]["parts"]
    T_top = _T(last["table_top"])
    assert T_top[2, 2] > 0.999  # upright
    for part in furniture.legs:
        assert np.allclose(invert(T_top) @ _T(last[part.id]), part.T_top_part, atol=1e-5)
        assert np.isclose(_T(last[part.id])[2, 3] - 0.30, 0.0, atol=1e-5)  # leg foot on the bench


def test_annotation_poses_are_camera_frame_world_poses(tiny_recording):
    rec, ann, synth, _ = _load(tiny_recording[0])
    T_world_camera = rec.camera.T_world_camera
    for i in (0, len(rec) // 2, len(rec) - 1):
        for obj in ann["frames"][i]["objects"]:
            assert obj["pose"]["frame"] == "demo_camera" and obj["score"] == 1.0
            T_world = _T(synth["frames"][i]["parts"][obj["id"]])
            assert np.allclose(T_world_camera @ _T(obj["pose"]), T_world, atol=2e-5)
            x, y, w, h = obj["bbox"]  # [x, y, width, height], the detections schema's form
            assert 0 <= x and 0 <= y and w > 0 and h > 0
            assert x + w <= rec.camera.width and y + h <= rec.camera.height


def test_annotations_shape(tiny_recording):
    rec, ann, _, _ = _load(tiny_recording[0])
    assert ann["kind"] == "detections" and ann["schema_version"] == "1.0"
    assert ann["fps"] == rec.fps and ann["n_frames"] == len(rec) == len(ann["frames"])
    classes = ann["classes"]
    assert len(classes["actions"]) == 33 and classes["actions"][0] == "NA"
    assert classes["objects"][:3] == ["table_top", "leg", "shelf"]
    for i, frame in enumerate(ann["frames"]):
        assert frame["index"] == i and np.isclose(frame["t"], i / ann["fps"])
        assert all(a["label"] in classes["actions"] for a in frame["actions"])
        assert {o["label"] for o in frame["objects"]} <= set(classes["objects"])
        for o in frame["objects"]:
            assert o["id"] == "table_top" or o["id"] == f"leg#{o['instance']}"


def test_annotations_are_a_valid_detections_document(tiny_recording):
    from foonkit.check.load import document_from_data

    ann = json.loads((tiny_recording[0] / "annotations.json").read_text())
    doc = document_from_data(ann, "annotations.json")
    assert doc.kind == "detections" and doc.diagnostics == []


@pytest.mark.parametrize("unused", [None])
def test_assembled_leg_sits_on_its_hole(unused):
    furniture = load_furniture(default_scene_path("side_table").parent)
    holes = {s.name: s for s in furniture.models["table_top"].sites}
    for leg in furniture.legs:
        hole = holes[leg.site]
        screw = furniture.models["leg"].sites[0]
        assert np.allclose(leg.T_top_part @ [*screw.position, 1], [*hole.position, 1])
        # screw axis points into the top, against the hole's outward axis
        assert np.allclose(leg.T_top_part[:3, :3] @ screw.axis, -np.asarray(hole.axis))
    assert furniture.models["table_top"].size == (0.35, 0.35, 0.04)
    assert make_transform is not None
