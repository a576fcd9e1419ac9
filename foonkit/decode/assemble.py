"""From a sequence of action steps to a FOON plan: instance tracking and unit assembly.

Each step is one unit: a label class (which action, which object class per role), its frame
span and confidence. The tracker decides which instance a step acts on (leg#1..leg#4):

1. when detections carry poses with track ids or instances, the track that moved most during
   the step names the instance (the same track is always the same instance; a track the
   detections number, ``leg#3``, keeps that number when it is free);
2. otherwise, among the instances whose state the action accepts: the *focus* (the instance
   acted on last) when the step is canonical for it or leaves it unchanged -- a leg laid down
   and picked up again is the same leg, spin segments after an align continue that leg; then
   an instance in the canonical pre-state (lowest untouched first, then most recent); then an
   irregular change of the focus, then of another instance; a no-op on another instance last.

When poses are present, the step that leaves a part in its assembled state (its class's last
declared state: a leg ``attached``) stores the part's pose relative to the anchor (the table
top) on the output node and as the action's ``params["target_pose"]``.

The decoder passes the pre-state it chose for each step (``pre``), so the tracker follows the
decoder's state exactly and every decoded plan validates. Objects with several allowed initial
states (a table top already upside down when the video starts) get the one their first use
needs. In ``strict=False`` mode (the paper's naive build) a step nothing accepts is still
built: a fresh instance beyond the domain's count (a fifth leg) or a unit whose precondition
fails; ``foonkit validate --domain`` then reports it.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .. import geometry
from ..errors import FoonkitError
from ..geometry import matrix_to_pose, object_frame, pose_to_matrix
from ..ids import IdMinter
from ..schema.common import FrameSpan, Pose
from ..schema.domain import effect_map, related_of, state_labels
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
from .compiled import CompiledDomain


@dataclass
class Step:
    cls: int  #: label class index (>= 1)
    start: int
    end: int
    confidence: float | None = None
    pre: int = -1  #: pre-state index for the multi-instance changed role, -1 = free choice
    inferred: bool = False  #: placed by the grammar or the goal, not seen in the evidence


@dataclass
class _Obj:
    cls: str
    k: int
    state: str
    node: str | None = None
    changed: bool = False
    uses: list[set] = field(default_factory=list)  #: accepted-state sets since the last change
    last_used: int = -1


class Assembler:
    def __init__(
        self,
        cd: CompiledDomain,
        *,
        strict: bool,
        initial: dict | None = None,
        poses: list | None = None,
        fps: float | None = None,
    ) -> None:
        self.cd, self.domain, self.strict, self.fps = cd, cd.domain, strict, fps
        self.objs: dict[str, list[_Obj]] = {}
        for cls, decl in self.domain.objects.items():
            starts = (initial or {}).get(cls) or [decl.initial[0]] * decl.count
            self.objs[cls] = [_Obj(cls, k + 1, starts[k]) for k in range(decl.count)]
        self.focus: dict[str, int | None] = {cls: None for cls in self.domain.objects}
        self.nodes: dict[str, ObjectNode] = {}  #: node id -> node, in the order made
        self.object_ids, self.action_ids, self.unit_ids = (
            IdMinter("o"),
            IdMinter("a"),
            IdMinter("u"),
        )
        self.node_state: dict[str, str] = {}
        self.actions: list[ActionNode] = []
        self.units: list[FunctionalUnit] = []
        self.warnings: list[str] = []
        self.poses = poses or []
        self.track_of: dict[tuple[str, str], int] = {}
        self.step_no = 0
        #: first frame since the anchor last moved (it stands still from there on)
        self.anchor_still_from = 0

    # -- nodes -----------------------------------------------------------------------------
    def _node(self, obj: _Obj, pose: Pose | None = None) -> str:
        node_id = self.object_ids.next()
        multi = self.domain.objects[obj.cls].count > 1 or obj.k > self.domain.objects[obj.cls].count
        rel = (
            related_of(self.domain, obj.cls, obj.state) if obj.cls in self.domain.objects else None
        )
        self.nodes[node_id] = ObjectNode(
            id=node_id,
            label=obj.cls,
            instance=obj.k if multi else None,
            states=[State(label=obj.state, related=rel)],
            pose=pose,
        )
        return node_id

    def _current(self, obj: _Obj) -> str:
        if obj.node is None:
            obj.node = self._node(obj)
        return obj.node

    def _rechoose_initial(self, obj: _Obj, accepted: set) -> bool:
        """Give an unchanged object another allowed initial state that all its uses accept."""
        if obj.changed:
            return False
        ok = [
            s
            for s in self.domain.objects[obj.cls].initial
            if s in accepted and all(s in use for use in obj.uses)
        ]
        if not ok:
            return False
        obj.state = ok[0]
        if obj.node is not None:
            node = self.nodes[obj.node]
            self.nodes[obj.node] = node.model_copy(
                update={
                    "states": [State(label=ok[0], related=related_of(self.domain, obj.cls, ok[0]))]
                }
            )
        return True

    # -- instance choice -------------------------------------------------------------------
    def _pose_track(self, cls: str, start: int, end: int) -> tuple[str, int | None] | None:
        """The detection track of ``cls`` that moved most during frames [start, end], and the
        instance number the detections give it (None when they give none)."""
        first: dict[str, np.ndarray] = {}
        last: dict[str, np.ndarray] = {}
        instance: dict[str, int | None] = {}
        for frame, det in self.poses:
            if det.label != cls or det.pose is None or not (start <= frame <= end):
                continue
            key = det.id or (str(det.instance) if det.instance is not None else None)
            if key is None:
                continue
            p = np.asarray(det.pose.position, float)
            first.setdefault(key, p)
            last[key] = p
            instance.setdefault(key, det.instance)
        if not first:
            return None
        key = max(sorted(first), key=lambda k: float(np.linalg.norm(last[k] - first[k])))
        return key, instance[key]

    def _choose(
        self,
        cls: str,
        accepted: set,
        pre: str | None,
        span: tuple[int, int],
        emap: dict | None = None,
    ) -> _Obj | None:
        objs = self.objs[cls]
        self._emap = emap
        cands = [o for o in objs if o.state in accepted and (pre is None or o.state == pre)]
        found = self._pose_track(cls, *span) if self.poses else None
        if found is not None:
            track, numbered = found
            bound = self.track_of.get((cls, track))
            if bound is not None:
                hit = [o for o in cands if o.k == bound]
                if hit:
                    return hit[0]
            else:
                taken = {k for (c, _), k in self.track_of.items() if c == cls}
                free = [o for o in cands if o.k not in taken]
                # a track the detections number (leg#3) keeps its number when it is free
                same = [o for o in free if o.k == numbered]
                if same or free:
                    pick = same[0] if same else self._rank(cls, free)
                    self.track_of[(cls, track)] = pick.k
                    return pick
        if cands:
            return self._rank(cls, cands)
        for o in objs:
            if self._rechoose_initial(o, accepted if pre is None else {pre}):
                return o
        return None

    def _rank(self, cls: str, cands: list[_Obj]) -> _Obj:
        """Focus continuing (canonical or unchanged), then a canonical step on another
        instance, then an irregular change on the focus, then on another, then a no-op."""
        emap = self._emap
        focus = self.focus[cls]

        def order(objs: list[_Obj]) -> _Obj:
            untouched = [o for o in objs if o.last_used < 0]
            if untouched:
                return min(untouched, key=lambda o: o.k)
            return max(objs, key=lambda o: o.last_used)

        if not emap:
            hit = [o for o in cands if o.k == focus]
            return hit[0] if hit else order(cands)
        canonical = next(k for k in emap if k in state_labels(self.domain, cls))
        same = [o for o in cands if emap[o.state] == o.state]
        regular = [o for o in cands if o.state == canonical]
        change = [o for o in cands if emap[o.state] != o.state]
        for o in cands:
            if o.k == focus and (o in regular or o in same):
                return o
        if regular:
            return order(regular)
        for o in change:
            if o.k == focus:
                return o
        return order(change or same)

    # -- steps -----------------------------------------------------------------------------
    def add(self, step: Step) -> None:
        self.step_no += 1
        lc = self.cd.labels[step.cls - 1]
        schema = self.domain.actions[lc.action]
        chosen: list[tuple[str, _Obj, dict | None, str]] = []
        for role, cls in lc.roles:
            emap = effect_map(schema, role, cls)
            names = state_labels(self.domain, cls)
            if emap is not None:
                accepted = {k for k in emap if k in names}
            else:
                accepted = set(schema.requires.get(role, names))
            pre = (
                names[step.pre]
                if (step.pre >= 0 and emap is not None and self.domain.objects[cls].count > 1)
                else None
            )
            obj = self._choose(cls, accepted, pre, (step.start, step.end), emap)
            if obj is None:
                if self.strict:
                    raise FoonkitError(
                        f"internal: decoded step {lc.label!r} at frame {step.start} has no instance"
                    )
                obj = self._violate(cls, lc.label, step.start)
            chosen.append((role, obj, emap, cls))
        inputs, outputs, roles = [], [], {}
        for role, obj, emap, cls in chosen:
            node_in = self._current(obj)
            roles[role] = node_in
            moving = role in schema.moving
            inputs.append(UnitObject(object=node_in, moving=moving))
            if emap is None:
                names = state_labels(self.domain, cls)
                obj.uses.append(set(schema.requires.get(role, names)))
                outputs.append(UnitObject(object=node_in, moving=moving))
            else:
                post = emap.get(obj.state)
                if post is None:  # naive build: precondition fails, take the canonical effect
                    post = (
                        next(v for k, v in emap.items() if k in state_labels(self.domain, cls))
                        if cls in self.domain.objects
                        else obj.state
                    )
                if post == obj.state:
                    obj.uses.append({k for k, v in emap.items() if k == v})
                    outputs.append(UnitObject(object=node_in, moving=moving))
                else:
                    obj.state, obj.changed, obj.uses = post, True, []
                    obj.node = self._node(obj)
                    outputs.append(UnitObject(object=obj.node, moving=moving))
            obj.last_used = self.step_no
            self.focus[cls] = obj.k
        action_id = self.action_ids.next()
        params = {"primitive": schema.primitive}
        if step.inferred:
            params["inferred"] = True
        target = self._target_pose(chosen, step)
        if any(cls == self.domain.anchor and role in schema.moving for role, _, _, cls in chosen):
            self.anchor_still_from = step.end + 1
        if target is not None:
            params["target_pose"] = target.model_dump(mode="json")
            out_id = outputs[0].object
            self.nodes[out_id] = self.nodes[out_id].model_copy(update={"pose": target})
        self.actions.append(
            ActionNode(
                id=action_id,
                label=lc.action,
                roles=roles,
                span=FrameSpan(start=int(step.start), end=int(step.end)),
                start_time=frame_time(step.start, self.fps),
                end_time=frame_time(step.end, self.fps),
                confidence=None
                if step.confidence is None
                else round(float(min(max(step.confidence, 0.0), 1.0)), 6),
                params=params,
            )
        )
        self.units.append(
            FunctionalUnit(
                id=self.unit_ids.next(), inputs=inputs, action=action_id, outputs=outputs
            )
        )

    def _violate(self, cls: str, label: str, frame: int) -> _Obj:
        decl = self.domain.objects[cls]
        objs = self.objs[cls]
        if decl.count > 1:
            obj = _Obj(cls, len(objs) + 1, decl.initial[0])
            objs.append(obj)
            self.warnings.append(
                f"frame {frame}: {label!r} needs a new {cls}: {cls}#{obj.k} exceeds the "
                f"domain's {decl.count}"
            )
            return obj
        self.warnings.append(f"frame {frame}: {label!r}: precondition of {cls} not met")
        return objs[0]

    def _target_pose(self, chosen, step: Step) -> Pose | None:
        """Relative pose of the moved part to the anchor when the step leaves the part in its
        assembled state (the class's last declared state, e.g. leg ``attached``)."""
        anchor = self.domain.anchor
        if not self.poses or anchor is None:
            return None
        role, obj, emap, cls = chosen[0]
        if emap is None or cls == anchor or obj.state != state_labels(self.domain, cls)[-1]:
            return None
        return relative_pose(
            self.poses,
            cls,
            obj.k,
            anchor,
            step.start,
            step.end,
            self.domain.objects[cls].count > 1,
            self.track_of,
            anchor_id=anchor if self.domain.objects[anchor].count == 1 else f"{anchor}#1",
            anchor_from=min(self.anchor_still_from, step.start),
            taken=[
                pose_to_matrix(node.pose)
                for node in self.nodes.values()
                if node.label == cls and node.pose is not None and node.instance != obj.k
            ],
        )

    def plan(self, metadata: Metadata) -> Plan:
        return Plan(
            metadata=metadata,
            objects=list(self.nodes.values()),
            actions=self.actions,
            units=self.units,
        )


#: A candidate within this distance (metres) of a pose already given to another instance of
#: the class is that instance, not this one.
TAKEN_RADIUS = 0.03
#: Estimates of one part in different frames agree when their positions are this close.
AGREE_RADIUS = 0.02


def relative_pose(
    poses,
    cls,
    k,
    anchor,
    start,
    end,
    multi,
    track_of,
    anchor_id: str | None = None,
    taken: list[np.ndarray] | None = None,
    anchor_from: int | None = None,
) -> Pose | None:
    """The assembled pose of instance ``k`` of ``cls`` relative to the anchor (class
    ``anchor``; its instance id ``anchor_id`` names the frame ``object:<anchor id>``):
    ``T_anchor_part`` at the end of the step [start, end]; None when the detections there
    lack the part or the anchor.

    Per-frame estimates can be wrong (a mask fragment placed metres away) and track ids can
    swap between identical parts, so poses are chosen by agreement, not from one frame. An
    estimate's support is the number of frames with an estimate within
    :data:`AGREE_RADIUS` of it. The anchor does not move while a part is attached to it:
    its pose is its best supported estimate from ``anchor_from`` (the first frame since it
    last moved; default ``start``) to the end of the step. The part's estimates come from
    the last third of the step (at least 3 frames), relative to that anchor pose; with
    several instances of the class, those near a pose already given to another instance
    (``taken``, :data:`TAKEN_RADIUS`) are left out and the well supported one nearest the
    anchor is taken (an attached part touches what it is attached to). The most supported
    estimate of the chosen group is returned, unaveraged (averaging the orientations of a
    symmetric part could give a pose it never had)."""
    in_step = [(f, det) for f, det in poses if start <= f <= end and det.pose is not None]
    still = start if anchor_from is None else anchor_from
    tops = [
        (f, pose_to_matrix(det.pose))
        for f, det in poses
        if still <= f <= end and det.pose is not None and det.label == anchor
    ]
    if not tops:
        return None
    T_anchor = _best_supported(tops)[1]
    frames = sorted({f for f, det in in_step if det.label == cls})
    if not frames:
        return None
    window = set(frames[-max(3, -(-len(frames) // 3)) :])
    found = [
        (f, det.id or (str(det.instance) if det.instance is not None else None),
         geometry.relative_pose(T_anchor, pose_to_matrix(det.pose)))
        for f, det in in_step
        if det.label == cls and f in window
    ]  # fmt: skip
    if multi and taken:
        found = [
            c
            for c in found
            if all(np.linalg.norm(c[2][:3, 3] - t[:3, 3]) > TAKEN_RADIUS for t in taken)
        ]
    if not found:
        return None
    pick = None
    if multi:
        scored = [(_support(found, c[2]), c) for c in found]
        enough = max(1, len({f for f, _, _ in found}) // 2)
        good = [c for n, c in scored if n >= enough]
        if good:
            nearest = min(good, key=lambda c: float(np.linalg.norm(c[2][:3, 3])))
            group = [(c[0], c[2]) for c in found if _close(c[2], nearest[2])]
            pick = _best_supported(group)[1]
    if pick is None:
        pick = _best_supported([(f, T) for f, _, T in found])[1]
    return matrix_to_pose(pick, object_frame(anchor_id or anchor))


def _close(T_a: np.ndarray, T_b: np.ndarray) -> bool:
    return float(np.linalg.norm(T_a[:3, 3] - T_b[:3, 3])) <= AGREE_RADIUS


def _support(estimates, T: np.ndarray) -> int:
    """How many frames hold an estimate within :data:`AGREE_RADIUS` of ``T``."""
    return len({est[0] for est in estimates if _close(est[-1], T)})


def _best_supported(estimates: list[tuple[int, np.ndarray]]) -> tuple[int, np.ndarray]:
    """The (frame, pose) that most frames agree with; the later one on a tie."""
    return max(estimates, key=lambda est: (_support(estimates, est[1]), est[0]))
