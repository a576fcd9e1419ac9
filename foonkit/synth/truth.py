"""Ground truth of a synthetic demonstration: the true plan and the annotations document.

The plan follows the furniture's domain (``ikea_lack_side_table`` /
``ikea_lack_coffee_table``): one functional unit per labelled segment, with the frame span it
was performed in (frames and FOON times), confidence 1.0, the domain's executor primitive in
``params["primitive"]``, and on the step that leaves a part assembled (its class's last state:
a leg ``attached``) the assembled pose relative to the anchor, the table top. The annotations
document is a detections file (per-frame action labels in the IKEA ASM vocabulary, objects
with bbox and camera-frame pose).
"""

from __future__ import annotations

import numpy as np

from ..domains import named_domain
from ..errors import InputError
from ..geometry import invert, matrix_to_pose, object_frame
from ..ids import IdMinter
from ..schema.domain import canonical_effect, related_of, state_labels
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
    """The plan the script performed, as :class:`foonkit.schema.plan.Plan`.

    Every state change is the domain's canonical effect of the action on the moved part; the
    action's other roles bind the current node of the part their class names (the table top).
    Objects start in their class's default initial state.
    """
    # the furniture file is data: it may name only a shipped domain
    domain = named_domain(demo.furniture.domain, str(demo.furniture.folder / "parts.json"))
    objects: list[ObjectNode] = []
    actions: list[ActionNode] = []
    units: list[FunctionalUnit] = []
    current: dict[str, str] = {}  # part id -> object node id of its current state
    state_of: dict[str, str] = {}  # object node id -> its state
    object_ids, action_ids, unit_ids = IdMinter("o"), IdMinter("a"), IdMinter("u")
    anchor = domain.anchor

    def node(part_id: str, state: str, pose=None) -> str:
        label, instance = _split(part_id)
        oid = object_ids.next()
        related = related_of(domain, label, state)
        objects.append(
            ObjectNode(
                id=oid,
                label=label,
                instance=instance,
                states=[State(label=state, related=related)],
                pose=pose,
            )
        )
        current[part_id], state_of[oid] = oid, state
        return oid

    for part in demo.furniture.parts:
        node(part.id, domain.objects[part.label].initial[0])

    for seg in demo.segments:
        if seg.action is None:
            continue
        schema = domain.actions[seg.action]
        part = demo.furniture.part(seg.part)
        role = next(r for r in schema.moving if part.label in schema.roles[r])
        pre, post = canonical_effect(domain, seg.action, role, part.label)
        before = current[seg.part]
        if state_of[before] != pre:
            raise InputError(
                f"the script's {seg.action!r} on {seg.part} starts from {state_of[before]!r}; "
                f"domain {domain.name!r} expects {pre!r}"
            )
        pose = None
        params = {"primitive": schema.primitive}
        assembled = post == state_labels(domain, part.label)[-1]
        if anchor is not None and part.label != anchor and assembled:
            # the step that leaves the part assembled: its pose relative to the anchor
            pose = matrix_to_pose(part.T_top_part, object_frame(anchor), 6)
            params["target_pose"] = pose.model_dump(mode="json")
        after = node(seg.part, post, pose)
        roles = {role: before}
        inputs = [UnitObject(object=before, moving=True)]
        outputs = [UnitObject(object=after, moving=True)]
        for other, classes in schema.roles.items():
            if other == role:
                continue
            (held,) = [p.id for p in demo.furniture.parts if p.label in classes]
            roles[other] = current[held]
            inputs.append(UnitObject(object=current[held], moving=other in schema.moving))
            outputs.append(UnitObject(object=current[held], moving=other in schema.moving))
        aid = action_ids.next()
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
        units.append(FunctionalUnit(id=unit_ids.next(), inputs=inputs, action=aid, outputs=outputs))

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
    """The ground truth as a detections document (frame form of the detections model):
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
