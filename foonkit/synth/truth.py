"""Ground truth of a synthetic demonstration: the true plan and the annotations document.

The plan uses the fixed IKEA vocabulary (domain ``ikea_lack_side_table`` /
``ikea_lack_coffee_table``): one functional unit per labelled segment, with the frame span it
was performed in (frames and FOON times), confidence 1.0, the domain's executor primitive in
``params["primitive"]``, and on ``tighten`` (and ``attach`` for the shelf) the
assembled pose relative to the table top. The annotations document is a detections file
(per-frame action labels in the IKEA ASM vocabulary, objects with bbox and camera-frame pose).
"""

from __future__ import annotations

import numpy as np

from ..domains import load_domain
from ..geometry import invert, matrix_to_pose
from ..schema.plan import (
    ActionNode,
    FunctionalUnit,
    Metadata,
    ObjectNode,
    Plan,
    State,
    UnitObject,
    frame_time,
)
from .script import Demonstration

#: (pre-state, post-state) of the moved part per domain action; None: the state is unchanged.
STATE_CHANGES = {
    "flip_top": ("upright", "upside down"),
    "pick_up": ("free", "in hand"),
    "align": ("in hand", "aligned"),
    "spin": ("aligned", "inserted"),
    "tighten": ("inserted", "attached"),
    "lay_down": ("in hand", "free"),
    "attach_shelf": ("in hand", "attached"),
    "flip_table": ("upside down", "upright"),
}
#: Actions with a ``base`` role (the table top, unchanged).
WITH_BASE = {"align", "spin", "tighten", "attach_shelf"}
#: Post-states related to the table top.
RELATED_TO_TOP = {"aligned", "inserted", "attached"}

#: IKEA ASM part classes in class-id order (id = index + 1; 0 = background).
PART_CLASS_NAMES = [
    "table_top",
    "leg",
    "shelf",
    "side_panel",
    "front_panel",
    "bottom_panel",
    "rear_panel",
]


def _split(part_id: str) -> tuple[str, int | None]:
    label, _, k = part_id.partition("#")
    return label, int(k) if k else None


def true_plan(
    demo: Demonstration, name: str | None = None, source: str | None = None, extra=None
) -> Plan:
    """The plan the script performed, as :class:`foonkit.schema.plan.Plan`."""
    domain = load_domain(demo.furniture.domain)
    objects: list[ObjectNode] = []
    actions: list[ActionNode] = []
    units: list[FunctionalUnit] = []
    current: dict[str, str] = {}  # part id -> object node id of its current state

    def node(part_id: str, state: str, pose=None) -> str:
        label, instance = _split(part_id)
        oid = f"o{len(objects) + 1}"
        related = "table_top" if state in RELATED_TO_TOP else None
        objects.append(
            ObjectNode(
                id=oid,
                label=label,
                instance=instance,
                states=[State(label=state, related=related)],
                pose=pose,
            )
        )
        current[part_id] = oid
        return oid

    for part in demo.furniture.parts:
        node(part.id, "upright" if part.id == "table_top" else "free")

    for seg in demo.segments:
        if seg.action is None:
            continue
        pre, post = STATE_CHANGES[seg.action]
        part = demo.furniture.part(seg.part)
        before = current[seg.part]
        pose = None
        params = {"primitive": domain.actions[seg.action].primitive}
        if seg.action in {"tighten", "attach_shelf"}:
            pose = matrix_to_pose(part.T_top_part, "object:table_top", 6)
            params["target_pose"] = pose.model_dump(mode="json")
        after = node(seg.part, post, pose)
        aid = f"a{len(actions) + 1}"
        roles = {"part": before}
        inputs = [UnitObject(object=before, moving=True)]
        outputs = [UnitObject(object=after, moving=True)]
        if seg.action in WITH_BASE:
            base = current["table_top"]
            roles["base"] = base
            inputs.append(UnitObject(object=base, moving=False))
            outputs.append(UnitObject(object=base, moving=False))
        actions.append(
            ActionNode(
                id=aid,
                label=seg.action,
                roles=roles,
                span={"start": seg.start, "end": seg.end},
                start_time=frame_time(seg.start, demo.fps),
                end_time=frame_time(seg.end, demo.fps),
                confidence=1.0,
                params=params,
            )
        )
        units.append(
            FunctionalUnit(id=f"u{len(units) + 1}", inputs=inputs, action=aid, outputs=outputs)
        )
        assert objects[int(before[1:]) - 1].states[0].label == pre, (seg, pre)

    return Plan(
        metadata=Metadata(
            name=name,
            source=source,
            domain=demo.furniture.domain,
            recognizer="ground truth (foonkit synth)",
            extra=extra or {},
        ),
        objects=objects,
        actions=actions,
        units=units,
    )


def bbox_of(mask: np.ndarray) -> list[int] | None:
    """``[x, y, width, height]`` in pixels of a boolean mask (the detections schema's bbox),
    None if the mask is empty."""
    ys, xs = np.nonzero(mask)
    if len(xs) == 0:
        return None
    x, y = int(xs.min()), int(ys.min())
    return [x, y, int(xs.max()) + 1 - x, int(ys.max()) + 1 - y]


def frame_objects(
    demo: Demonstration, index: int, T_world_camera, seg: np.ndarray, body_of: dict[str, int]
) -> list[dict]:
    """The visible parts of one frame: id, label, instance, score 1, bbox and the pose in
    ``demo_camera``. Parts hidden in this frame are left out, as a detector would."""
    T_camera_world = invert(T_world_camera)
    frame = demo.frames[index]
    out = []
    for part in demo.furniture.parts:
        box = bbox_of(seg == body_of[part.id])
        if box is None:
            continue
        pose = matrix_to_pose(T_camera_world @ frame.T_world[part.id], "demo_camera", 6)
        obj = {"id": part.id, "label": part.label, "score": 1.0, "bbox": box}
        if part.instance is not None:
            obj["instance"] = part.instance
        obj["pose"] = pose.model_dump(mode="json")
        out.append(obj)
    return out


def annotations_document(
    demo: Demonstration,
    objects_per_frame: list[list[dict]],
    action_classes: list[str],
    video: str | None = None,
) -> dict:
    """The ground truth as a detections document (frame form, the [build] detections model):
    per frame the IKEA ASM action label with score 1 and the visible parts."""
    frames = []
    for i, frame in enumerate(demo.frames):
        frames.append(
            {
                "index": i,
                "t": round(i / demo.fps, 6),
                "actions": [{"label": frame.label, "score": 1.0}],
                "objects": objects_per_frame[i],
            }
        )
    doc = {
        "schema_version": "1.0",
        "kind": "detections",
        "source": "foonkit synth (ground truth)",
        "domain": demo.furniture.domain,
        "fps": float(demo.fps),
        "n_frames": len(frames),
        "classes": {"actions": list(action_classes), "objects": list(PART_CLASS_NAMES)},
        "frames": frames,
    }
    if video is not None:
        doc["video"] = video
    return doc
