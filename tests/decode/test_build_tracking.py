"""Instance tracking: from the action sequence, and from poses when detections carry them."""

from __future__ import annotations

import json

import numpy as np
import pytest

from foonkit.check.domain import check_plan_against_domain
from foonkit.decode.build import build_plan
from foonkit.domains import load_domain
from foonkit.errors import InputError
from foonkit.io.ikea_asm import ACTION_CLASSES, CLASS_INDEX
from foonkit.schema.common import Pose
from foonkit.schema.detections import ObjectDetection
from foonkit.schema.track import Track

SIDE = load_domain("ikea_lack_side_table")


def labels_track(seq, gap=3):
    """Label-only track (like ground truth): seq of labels, 20 frames each, NA gaps between."""
    starts, ends, lab, t = [], [], [], 0
    for label in seq:
        starts.append(t)
        ends.append(t + 19)
        lab.append(CLASS_INDEX[label])
        t += 20
        if gap:
            starts.append(t)
            ends.append(t + gap - 1)
            lab.append(0)
            t += gap
    return Track(
        video="seq",
        labels=ACTION_CLASSES,
        starts=np.array(starts),
        ends=np.array(ends),
        label_idx=np.array(lab),
    )


def frame_track(P, dets) -> Track:
    """Frame-form detections: one row of action scores per frame, with the posed objects."""
    return Track(
        video="posed",
        labels=ACTION_CLASSES,
        frame_index=np.arange(len(P)),
        frame_probs=np.array(P),
        objects=dets,
    )


def names(plan):
    objects = {o.id: o for o in plan.objects}
    return [f"{a.label}({objects[a.roles['part']].name})" for a in plan.actions]


def test_leg_picked_up_again_after_lay_down_is_the_same_leg():
    plan = build_plan(
        labels_track(
            [
                "pick up leg",
                "lay down leg",
                "pick up leg",
                "align leg screw with table thread",
                "spin leg",
            ]
        ),
        SIDE,
    ).plan
    assert names(plan) == [
        "pick_up(leg#1)",
        "lay_down(leg#1)",
        "pick_up(leg#1)",
        "align(leg#1)",
        "spin(leg#1)",
    ]
    assert [d for d in check_plan_against_domain(plan, SIDE) if d.is_error] == []


def test_repeated_segments_merge_and_new_legs_get_new_instances():
    seq = [
        "pick up leg",
        "align leg screw with table thread",
        "spin leg",
        "spin leg",
        "tighten leg",
        "pick up leg",
        "spin leg",
        "rotate table",
        "spin leg",
    ]
    plan = build_plan(labels_track(seq), SIDE).plan
    assert names(plan) == [
        "pick_up(leg#1)",
        "align(leg#1)",
        "spin(leg#1)",
        "tighten(leg#1)",
        "pick_up(leg#2)",
        "spin(leg#2)",
        "rotate(table_top)",
        "spin(leg#2)",
    ]
    # the merged spin spans both segments (and the NA gap between them)
    assert (plan.actions[2].span.start, plan.actions[2].span.end) == (46, 88)


def test_spin_after_align_without_pick_up_takes_a_fresh_leg_and_top_starts_upside_down():
    seq = [
        "align leg screw with table thread",
        "spin leg",
        "pick up leg",
        "align leg screw with table thread",
        "spin leg",
        "flip table",
    ]
    plan = build_plan(labels_track(seq), SIDE).plan
    assert names(plan) == [
        "align(leg#1)",
        "spin(leg#1)",
        "pick_up(leg#2)",
        "align(leg#2)",
        "spin(leg#2)",
        "flip_table(table_top)",
    ]
    top = [o for o in plan.objects if o.label == "table_top"]
    assert [o.states[0].label for o in top] == ["upside down", "upright"]
    assert [d for d in check_plan_against_domain(plan, SIDE) if d.is_error] == []


def test_units_carry_states_roles_and_moving_flags():
    plan = build_plan(
        labels_track(["flip table top", "pick up leg", "align leg screw with table thread"]), SIDE
    ).plan
    objects = {o.id: o for o in plan.objects}
    align = plan.units[2]
    ins = {
        objects[r.object].name: (objects[r.object].states[0].label, r.moving) for r in align.inputs
    }
    outs = {
        objects[r.object].name: (
            objects[r.object].states[0].label,
            objects[r.object].states[0].related,
        )
        for r in align.outputs
    }
    assert ins == {"leg#1": ("in hand", True), "table_top": ("upside down", False)}
    assert outs == {"leg#1": ("aligned", "table_top"), "table_top": ("upside down", None)}
    base_in = [r.object for r in align.inputs if objects[r.object].label == "table_top"]
    assert base_in[0] in [r.object for r in align.outputs]  # unchanged base: same node


def posed_track(moving_track_per_step, seq):
    """Frames with two leg tracks A and B and the top; the named track moves during the first
    12 frames of each step and then rests (a part ends a step still)."""
    P, dets, t = [], [], 0
    for label, mover in zip(seq, moving_track_per_step, strict=False):
        for k in range(20):
            row = np.full(len(ACTION_CLASSES), 0.01)
            row[CLASS_INDEX[label]] = 0.9
            P.append(row / row.sum())
            for tid, x in (("A", 0.0), ("B", 1.0)):
                dx = 0.02 * min(k, 12) if tid == mover else 0.0
                dets.append(
                    (
                        t,
                        ObjectDetection(
                            id=tid,
                            label="leg",
                            pose=Pose(
                                position=(x + dx, 0.0, 0.0),
                                quaternion=(0, 0, 0, 1),
                                frame="demo_camera",
                            ),
                        ),
                    )
                )
            dets.append(
                (
                    t,
                    ObjectDetection(
                        id="top",
                        label="table_top",
                        pose=Pose(
                            position=(0.5, 0.5, 0.0), quaternion=(0, 0, 0, 1), frame="demo_camera"
                        ),
                    ),
                )
            )
            t += 1
    return frame_track(P, dets)


def test_poses_name_the_leg_acted_on():
    seq = ["pick up leg", "lay down leg", "pick up leg"]
    by_sequence = build_plan(posed_track([None, None, None], seq), SIDE, decode_mode="none").plan
    assert names(by_sequence) == ["pick_up(leg#1)", "lay_down(leg#1)", "pick_up(leg#1)"]
    # poses say the second pick-up moved the other leg: a different instance
    by_pose = build_plan(posed_track(["B", "B", "A"], seq), SIDE, decode_mode="none").plan
    assert names(by_pose) == ["pick_up(leg#1)", "lay_down(leg#1)", "pick_up(leg#2)"]


def test_tighten_output_carries_the_pose_relative_to_the_top():
    seq = [
        "flip table top",
        "pick up leg",
        "align leg screw with table thread",
        "spin leg",
        "tighten leg",
    ]
    plan = build_plan(posed_track([None, "A", "A", "A", "A"], seq), SIDE, decode_mode="none").plan
    tighten = plan.actions[-1]
    pose = tighten.params["target_pose"]
    assert pose["frame"] == "object:table_top"
    np.testing.assert_allclose(pose["position"], [0.02 * 12 - 0.5, -0.5, 0.0], atol=1e-9)
    out = {o.id: o for o in plan.objects}[plan.units[-1].outputs[0].object]
    assert out.states[0].label == "attached" and out.pose is not None
    assert all("target_pose" not in a.params for a in plan.actions[:-1])


def _det(tid, label, x, y=0.0, z=0.0):
    return ObjectDetection(
        id=tid,
        label=label,
        pose=Pose(position=(x, y, z), quaternion=(0, 0, 0, 1), frame="demo_camera"),
    )


def test_assembled_pose_survives_wrong_estimates_and_swapped_tracks():
    """The tighten step's pose comes from what most frames agree on: the top's pose when a
    third of its estimates are metres off, the leg that rests beside the top, not the free leg
    whose track the detections mixed up with it."""
    from foonkit.decode.assemble import assembled_estimate

    poses = []
    for f in range(30):
        top = (0.0, 0.0, 3.7) if f % 3 == 0 else (0.0, 0.0, 1.5)  # a third 2.2 m off
        poses.append((f, _det("top", "table_top", *top)))
        near, far = ("A", "B") if f % 2 else ("B", "A")  # the two tracks swap every frame
        poses.append((f, _det(near, "leg", 0.155, 0.155, 1.48)))  # the attached leg
        poses.append((f, _det(far, "leg", 0.6, -0.3, 1.5)))  # a free leg on the bench
        if f == 29:
            poses.append((f, _det("C", "leg", 2.0, 2.0, 4.0)))  # a fragment, metres away
    T_top_leg, _ = assembled_estimate(poses, "leg", "table_top", 0, 29, True)
    np.testing.assert_allclose(T_top_leg[:3, 3], [0.155, 0.155, -0.02], atol=1e-9)
    # a pose another leg already has is not this leg's
    taken = [np.array([[1, 0, 0, 0.155], [0, 1, 0, 0.155], [0, 0, 1, -0.02], [0, 0, 0, 1.0]])]
    T_top_other, _ = assembled_estimate(poses, "leg", "table_top", 0, 29, True, taken=taken)
    np.testing.assert_allclose(T_top_other[:3, 3], [0.6, -0.3, 0.0], atol=1e-9)


# -- steps that attach a part ----------------------------------------------------------------

TOP = np.array([0.5, 0.5, 0.0])
HOLE = TOP + np.array([0.155, 0.155, -0.02])  # where leg A is screwed in


def scene_track(steps, where, after=0):
    """Per-frame scores of the labels ``steps`` (label, frames) followed by ``after`` NA
    frames, and poses: the top resting at :data:`TOP`, and legs ``leg#1`` and ``leg#2`` where
    ``where(leg, step_no, k)`` puts them (None: not detected; ``step_no`` is None after the
    steps, ``k`` the frame within the step)."""
    P, dets, t = [], [], 0
    frames = [(n, label, k) for n, (label, count) in enumerate(steps) for k in range(count)]
    frames += [(None, "NA", k) for k in range(after)]
    for n, label, k in frames:
        row = np.full(len(ACTION_CLASSES), 0.01)
        row[CLASS_INDEX[label]] = 0.9
        P.append(row / row.sum())
        dets.append((t, _det("top", "table_top", *TOP)))
        for leg in ("leg#1", "leg#2"):
            p = where(leg, n, k)
            if p is not None:
                det = _det(leg, "leg", *p).model_copy(update={"instance": int(leg[-1])})
                dets.append((t, det))
        t += 1
    return frame_track(P, dets)


ATTACH = [
    ("flip table top", 20),
    ("pick up leg", 20),
    ("align leg screw with table thread", 20),
    ("spin leg", 20),
    ("tighten leg", 20),
]


def leg_a(n, k):
    """Leg ``leg#1``: lies on the bench, is carried to the hole (pick up, align) and stays
    there (spin, tighten, after)."""
    bench = np.array([0.0, 0.0, 0.0])
    if n == 0:
        return bench
    if n == 1:
        return bench + (HOLE - bench) * 0.5 * min(k, 12) / 12
    if n == 2:
        return bench + (HOLE - bench) * (0.5 + 0.5 * min(k, 12) / 12)
    return HOLE


def target_position(plan):
    return [a.params["target_pose"]["position"] for a in plan.actions if "target_pose" in a.params]


def test_the_attached_leg_is_the_one_that_ends_on_the_top_not_the_one_moved_most():
    """While leg#1 turns in its hole, the other hand carries leg#2 across the bench: the
    leg that moved most during the tighten step is leg#2, the one screwed in is leg#1."""

    def where(leg, n, k):
        if leg == "leg#1":
            return leg_a(n, k)
        return np.array([1.0 + (0.3 * min(k, 12) / 12 if n == 4 else 0.0), 0.0, 0.0])

    plan = build_plan(scene_track(ATTACH, where), SIDE, decode_mode="none").plan
    assert names(plan) == [
        "flip_top(table_top)",
        "pick_up(leg#1)",
        "align(leg#1)",
        "spin(leg#1)",
        "tighten(leg#1)",
    ]
    np.testing.assert_allclose(target_position(plan), [HOLE - TOP], atol=1e-9)
    assert "pose_notes" not in plan.metadata.extra


def hidden_in_the_tighten_step(after_the_step: bool):
    """Leg#1 as :func:`leg_a`, undetected in the tighten step (the hand hides it); leg#2
    lies on the bench. Seen again after the step, or not."""

    def where(leg, n, k):
        if leg == "leg#2":
            return np.array([1.0, 0.0, 0.0])
        if n == 4 or (n is None and not after_the_step):
            return None
        return leg_a(n, k)

    return where


def test_a_leg_hidden_in_its_tighten_step_takes_its_pose_after_the_step():
    track = scene_track(ATTACH, hidden_in_the_tighten_step(True), after=10)
    res = build_plan(track, SIDE, decode_mode="none")
    np.testing.assert_allclose(target_position(res.plan), [HOLE - TOP], atol=1e-9)
    assert len(res.notes) == 1 and res.plan.metadata.extra["pose_notes"] == res.notes
    note = res.notes[0]
    assert note.startswith("leg#1: no pose of it in its 'tighten leg' step (frames 80-99)")
    assert note.endswith("its pose in frames 100-106, after the step")


def test_without_a_pose_after_the_step_the_pose_before_it_at_the_top_is_taken():
    res = build_plan(
        scene_track(ATTACH, hidden_in_the_tighten_step(False)), SIDE, decode_mode="none"
    )
    np.testing.assert_allclose(target_position(res.plan), [HOLE - TOP], atol=1e-9)
    assert res.notes[0].endswith("its pose in frames 73-79, before the step")


def test_a_track_that_swapped_to_a_leg_lying_on_the_bench_is_not_the_attached_leg():
    """Leg#1 is hidden in its tighten step; after it, its track follows leg#2, which has
    lain on the bench all along: that place is not where leg#1 was screwed in, so the pose
    comes from before the step, at the top."""

    def where(leg, n, k):
        if leg == "leg#2" or n is None:
            return np.array([1.0, 0.0, 0.0])
        return None if n == 4 else leg_a(n, k)

    res = build_plan(scene_track(ATTACH, where, after=10), SIDE, decode_mode="none")
    np.testing.assert_allclose(target_position(res.plan), [HOLE - TOP], atol=1e-9)
    assert res.notes[0].endswith("its pose in frames 73-79, before the step")


def test_a_leg_never_seen_at_the_top_is_an_error_naming_it_and_the_frames():
    """Leg#1 is seen only on the bench and in the hand, never at the top: nothing says where
    it was screwed in (its pose on the bench, before it reached the top, is not that)."""

    def where(leg, n, k):
        return leg_a(n, k) if leg == "leg#1" and n in (0, 1) else None

    with pytest.raises(InputError) as err:
        build_plan(scene_track(ATTACH, where, after=10), SIDE, decode_mode="none")
    text = str(err.value)
    assert text.startswith("leg#1: the detections have no pose of it in its 'tighten leg' step")
    assert "(frames 80-99)" in text and "(frames 40-79)" in text


def detections_file(path, steps, where, after=0):
    """:func:`scene_track` as a detections file (decoded with ``--decode none``)."""
    track = scene_track(steps, where, after)
    labels = [label for label, _ in steps] + ["NA"]
    frames = []
    for t, row in enumerate(track.frame_probs):
        objects = [det.model_dump(mode="json", exclude_none=True) for f, det in track.objects
                   if f == t]  # fmt: skip
        frames.append(
            {
                "index": t,
                "actions": [
                    {"label": label, "score": round(float(row[CLASS_INDEX[label]]), 4)}
                    for label in dict.fromkeys(labels)
                ],
                "objects": objects,
            }
        )
    doc = {
        "schema_version": "1.0",
        "kind": "detections",
        "video": "posed",
        "fps": 25,
        "domain": "ikea_lack_side_table",
        "classes": {"actions": list(dict.fromkeys(labels))},
        "frames": frames,
    }
    path.write_text(json.dumps(doc))
    return path


def test_build_says_where_a_hidden_legs_pose_came_from_and_fails_without_one(cli, tmp_path):
    hidden = detections_file(
        tmp_path / "hidden.json", ATTACH, hidden_in_the_tighten_step(True), after=10
    )
    out = tmp_path / "plan.json"
    res = cli("build", hidden, "-o", out, "--decode", "none")
    assert res.code == 0, res
    assert "note: posed: leg#1: no pose of it in its 'tighten leg' step" in res.err
    assert json.loads(out.read_text())["metadata"]["extra"]["pose_notes"]

    def never(leg, n, k):
        return leg_a(n, k) if leg == "leg#1" and n in (0, 1) else None

    unseen = detections_file(tmp_path / "unseen.json", ATTACH, never, after=10)
    res = cli("build", unseen, "-o", tmp_path / "no.json", "--decode", "none")
    assert res.code == 2 and "leg#1: the detections have no pose of it" in res.err
    assert "Traceback" not in res.err and len(res.err.strip().splitlines()) == 1
    assert not (tmp_path / "no.json").exists()
