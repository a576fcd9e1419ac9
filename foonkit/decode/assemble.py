"""From a sequence of action steps to a FOON plan: instance tracking and unit assembly.

Each step is one unit: a label class (which action, which object class per role), its frame
span and confidence. The tracker decides which instance a step acts on (leg#1..leg#4):

1. when detections carry poses with track ids or instances, a track names the instance (the
   same track is always the same instance; a track the detections number, ``leg#3``, keeps
   that number when it is free): at a step that attaches a part (leaves it in its class's
   last declared state, a leg ``attached``), the track whose estimates give the assembled
   pose -- the well supported estimate nearest the anchor at the end of the step that is
   neither where an attached instance already is nor where a part has lain since before the
   candidates were taken (a leg screwed in turns in place while a leg held or moved nearby
   travels, and one on the bench lies still); at any other step, the track that moved most
   during it (a leg picked up), if any moved;
2. otherwise, among the instances whose state the action accepts: the *focus* (the instance
   acted on last) when the step is canonical for it or leaves it unchanged -- a leg laid down
   and picked up again is the same leg, spin segments after an align continue that leg; then
   an instance in the canonical pre-state (lowest untouched first, then most recent); then an
   irregular change of the focus, then of another instance; a no-op on another instance last.

When poses are present, the step that leaves a part in its assembled state (its class's last
declared state: a leg ``attached``) stores the part's pose relative to the anchor (the table
top) on the output node and as the action's ``params["target_pose"]``. When the detections
have no estimate of the part in the step (a hand hides it), the instance's own nearest
reliable pose after the step is taken (attached, it stays where it was put), else the one
before it since it reached the anchor, and the plan says so (``metadata.extra.pose_notes``);
when there is none, the build stops with an error naming the part and the frames.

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
from ..errors import FoonkitError, InputError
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
    #: first frame of the step since which its state has been related to the anchor (aligned,
    #: inserted, attached); None while it is not
    at_anchor_from: int | None = None
    #: first frame of the step that took it out of an initial state (a leg picked up); None
    #: while it is in one
    away_from: int | None = None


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
        #: where an assembled pose came from when not from its step (see the module docstring)
        self.notes: list[str] = []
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
        instance number the detections give it (None when they give none); None when no
        track moved further than two estimates of a still part may disagree
        (:data:`AGREE_RADIUS`): a leg lying still does not name the leg picked up while the
        hand hid it."""
        first: dict[str, np.ndarray] = {}
        last: dict[str, np.ndarray] = {}
        instance: dict[str, int | None] = {}
        for frame, det in self.poses:
            if det.label != cls or det.pose is None or not (start <= frame <= end):
                continue
            key = _key(det)
            if key is None:
                continue
            p = np.asarray(det.pose.position, float)
            first.setdefault(key, p)
            last[key] = p
            instance.setdefault(key, det.instance)
        if not first:
            return None
        moved = {k: float(np.linalg.norm(last[k] - first[k])) for k in first}
        key = max(sorted(first), key=lambda k: moved[k])
        if moved[key] <= AGREE_RADIUS:
            return None
        return key, instance[key]

    def _attaches(self, cls: str, emap: dict | None, cands: list[_Obj]) -> bool:
        """Whether the step moves a candidate of ``cls`` (not the anchor) into the class's
        assembled state (its last declared state) from another state."""
        anchor = self.domain.anchor
        if emap is None or anchor is None or cls == anchor or cls not in self.domain.objects:
            return False
        final = state_labels(self.domain, cls)[-1]
        return any(o.state != final and emap.get(o.state) == final for o in cands)

    def _attached_poses(self, cls: str, but: int | None = None) -> list[np.ndarray]:
        """The assembled poses already given to instances of ``cls`` (other than ``but``)."""
        return [
            pose_to_matrix(node.pose)
            for node in self.nodes.values()
            if node.label == cls and node.pose is not None and node.instance != but
        ]

    def _tracks_of(self, cls: str, k: int) -> set[str]:
        """The detection tracks bound to instance ``k`` of ``cls``."""
        return {key for (c, key), bound in self.track_of.items() if c == cls and bound == k}

    def _lying_before(self, cls: str, frame: int | None) -> np.ndarray:
        """(N, 3) camera positions of estimates of ``cls`` before ``frame``: where parts lay
        before the part now being attached was taken (None: nowhere)."""
        if frame is None:
            return np.zeros((0, 3))
        pts = [
            det.pose.position
            for f, det in self.poses
            if f < frame and det.label == cls and det.pose is not None
        ]
        return np.asarray(pts, dtype=float).reshape(-1, 3)

    def _assembled(self, cls: str, start: int, end: int, objs: list[_Obj], but=None):
        """:func:`assembled_estimate` of ``cls`` at the end of frames [start, end], leaving
        out where attached instances other than ``but`` are, and the places where a part lay
        since before every instance of ``objs`` was taken (a leg lying on the bench while
        another is screwed in is not that one)."""
        since = [o.away_from for o in objs]
        first = None if any(f is None for f in since) else min(since)
        return assembled_estimate(
            self.poses,
            cls,
            self.domain.anchor,
            start,
            end,
            self.domain.objects[cls].count > 1,
            taken=self._attached_poses(cls, but=but),
            anchor_from=min(self.anchor_still_from, start),
            lying=self._lying_before(cls, first),
        )

    def _attaching(self, cls: str, cands: list[_Obj], span: tuple[int, int]) -> _Obj:
        """The instance a step that attaches a part acts on: the candidate bound to the track
        whose estimates give the assembled pose (:meth:`_assembled`: nearest the anchor at
        the end of the step, not where an attached instance or a part lying since before is;
        a leg screwed in ends on the top, a leg moved nearby does not); else the sequence's
        choice (:meth:`_rank`), which takes that track when no track is bound to it yet."""
        found = self._assembled(cls, *span, cands)
        key = found[1] if found is not None else None
        bound = self.track_of.get((cls, key)) if key is not None else None
        hit = [o for o in cands if o.k == bound]
        if hit:
            return hit[0]
        pick = self._rank(cls, cands)
        if key is not None and bound is None and not self._tracks_of(cls, pick.k):
            self.track_of[(cls, key)] = pick.k
        return pick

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
        found = None
        if self.poses and self._attaches(cls, emap, cands):
            if cands:
                return self._attaching(cls, cands, span)
        elif self.poses:
            found = self._pose_track(cls, *span)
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
        before = [obj.state for _, obj, _, _ in chosen]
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
                    at_anchor = (
                        self.domain.anchor is not None
                        and cls in self.domain.objects
                        and related_of(self.domain, cls, post) == self.domain.anchor
                    )
                    if not at_anchor:
                        obj.at_anchor_from = None
                    elif obj.at_anchor_from is None:
                        obj.at_anchor_from = step.start
                    initial = (
                        cls in self.domain.objects and post in self.domain.objects[cls].initial
                    )
                    if initial:
                        obj.away_from = None
                    elif obj.away_from is None:
                        obj.away_from = step.start
            obj.last_used = self.step_no
            self.focus[cls] = obj.k
        action_id = self.action_ids.next()
        params = {"primitive": schema.primitive}
        if step.inferred:
            params["inferred"] = True
        target = self._target_pose(chosen, step, changed=before[0] != chosen[0][1].state)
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

    def _target_pose(self, chosen, step: Step, changed: bool = True) -> Pose | None:
        """Relative pose of the moved part to the anchor when the step leaves the part in its
        assembled state (the class's last declared state, e.g. leg ``attached``); when it
        puts it there (``changed``) and the detections have no estimate of it in the step,
        the instance's nearest reliable pose outside the step (:meth:`_nearest_pose`, with a
        note), or an InputError when there is none."""
        anchor = self.domain.anchor
        if not self.poses or anchor is None:
            return None
        role, obj, emap, cls = chosen[0]
        if emap is None or cls == anchor or obj.state != state_labels(self.domain, cls)[-1]:
            return None
        multi = self.domain.objects[cls].count > 1
        anchor_id = anchor if self.domain.objects[anchor].count == 1 else f"{anchor}#1"
        taken = self._attached_poses(cls, but=obj.k)
        found = self._assembled(cls, step.start, step.end, [obj], but=obj.k)
        if found is not None:
            return matrix_to_pose(found[0], object_frame(anchor_id))
        if not changed:
            return None
        name = f"{cls}#{obj.k}" if multi else cls
        label = self.cd.labels[step.cls - 1].label
        nearest = self._nearest_pose(cls, obj, step, multi, taken)
        if nearest is None:
            before = (
                f"or before it since it reached the {anchor} (frames "
                f"{obj.at_anchor_from}-{step.start - 1})"
                if obj.at_anchor_from is not None and obj.at_anchor_from < step.start
                else f"(it was not at the {anchor} before the step)"
            )
            raise InputError(
                f"{name}: the detections have no pose of it in its {label!r} step (frames "
                f"{step.start}-{step.end}), nor a reliable one of it after that step {before}, "
                f"so the plan cannot say where it is assembled; expected poses of {cls} and "
                f"{anchor} in those frames"
            )
        T, first, last, side = nearest
        self.notes.append(
            f"{name}: no pose of it in its {label!r} step (frames {step.start}-{step.end}); its "
            f"assembled pose is its pose in frames {first}-{last}, {side} the step"
        )
        return matrix_to_pose(T, object_frame(anchor_id))

    def _nearest_pose(self, cls: str, obj: _Obj, step: Step, multi: bool, taken):
        """(T_anchor_part, first frame, last frame, "after" | "before") of the instance's own
        estimates nearest the step (the tracks bound to it; every estimate of a class of
        which there is one) where it stands still relative to the anchor: the first frames
        after the step that have one (an attached part stays where it was put), else the
        last ones before it since the instance reached the anchor (aligned, inserted), as
        many as the step's own window (:func:`assembled_estimate`: a third of its frames,
        at least 3), the most supported estimate, which at least two thirds of those frames
        (and at least 2) must agree with (:data:`AGREE_RADIUS`); estimates where another
        attached instance is (``taken``) do not count, nor, with several instances, those
        in a place where parts of the class lay before this one was taken
        (:data:`LYING_FRAMES`, as :meth:`_assembled`): a track that swapped to a leg still
        lying on the bench after the step is not the leg attached. None when there is none."""
        keys = self._tracks_of(cls, obj.k)
        if multi and not keys:
            return None
        anchor = self.domain.anchor
        lying = self._lying_before(cls, obj.away_from) if multi else np.zeros((0, 3))
        tops: dict[int, list[np.ndarray]] = {}
        for f, det in self.poses:
            if det.label == anchor and det.pose is not None:
                tops.setdefault(f, []).append(pose_to_matrix(det.pose))
        estimates: list[tuple[int, np.ndarray]] = []
        for f, det in self.poses:
            if det.label != cls or det.pose is None or f not in tops:
                continue
            if multi and _key(det) not in keys:
                continue
            if _lay_there(lying, det.pose.position):
                continue
            T = geometry.relative_pose(tops[f][0], pose_to_matrix(det.pose))
            if any(np.linalg.norm(T[:3, 3] - t[:3, 3]) <= TAKEN_RADIUS for t in taken):
                continue
            estimates.append((f, T))
        size = max(3, -(-(step.end - step.start + 1) // 3))
        since = step.start if obj.at_anchor_from is None else obj.at_anchor_from
        sides = (
            ("after", sorted({f for f, _ in estimates if f > step.end})),
            ("before", sorted({f for f, _ in estimates if since <= f < step.start}, reverse=True)),
        )
        for side, frames in sides:
            window = set(frames[:size])
            group = [(f, T) for f, T in estimates if f in window]
            if len(window) < 2:
                continue
            f, T = _best_supported(group)
            if _support(group, T) >= max(2, -(-2 * len(window) // 3)):
                return T, min(window), max(window), side
        return None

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
#: A place that held this many estimates of a class before a part was taken holds a part that
#: lay there, not the part taken.
LYING_FRAMES = 3


def _key(det) -> str | None:
    """The track a detection belongs to: its id, else its instance number."""
    return det.id or (str(det.instance) if det.instance is not None else None)


def assembled_estimate(
    poses,
    cls,
    anchor,
    start,
    end,
    multi,
    taken: list[np.ndarray] | None = None,
    anchor_from: int | None = None,
    lying: np.ndarray | None = None,
) -> tuple[np.ndarray, str | None] | None:
    """``(T_anchor_part, track)``: the assembled pose of a part of ``cls`` relative to the
    anchor at the end of the step [start, end], and the detection track of the estimate it
    is; None when the detections there lack the part or the anchor.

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
    symmetric part could give a pose it never had). ``lying``: (N, 3) camera positions of
    parts of the class lying somewhere before the part was taken; an estimate in a place
    (:data:`AGREE_RADIUS`) that :data:`LYING_FRAMES` of them held is such a part, not this
    one."""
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
    mine = [(f, det) for f, det in in_step if det.label == cls and f in window]
    if multi and lying is not None:
        mine = [(f, det) for f, det in mine if not _lay_there(lying, det.pose.position)]
    found = [
        (f, _key(det), geometry.relative_pose(T_anchor, pose_to_matrix(det.pose)))
        for f, det in mine
    ]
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
            pick = _best_supported([c for c in found if _close(c[2], nearest[2])])
    if pick is None:
        pick = _best_supported(found)
    return pick[-1], pick[1]


def _lay_there(lying: np.ndarray, position) -> bool:
    """Whether :data:`LYING_FRAMES` of the ``lying`` positions ((N, 3), camera frame) are
    within :data:`AGREE_RADIUS` of ``position``: a part lay there before."""
    if not len(lying):
        return False
    near = np.linalg.norm(lying - np.asarray(position, dtype=float), axis=1) <= AGREE_RADIUS
    return int(near.sum()) >= LYING_FRAMES


def _close(T_a: np.ndarray, T_b: np.ndarray) -> bool:
    return float(np.linalg.norm(T_a[:3, 3] - T_b[:3, 3])) <= AGREE_RADIUS


def _support(estimates, T: np.ndarray) -> int:
    """How many frames hold an estimate within :data:`AGREE_RADIUS` of ``T``."""
    return len({est[0] for est in estimates if _close(est[-1], T)})


def _best_supported(estimates: list[tuple]) -> tuple:
    """The estimate (frame, ..., pose) that most frames agree with; the later one on a tie."""
    return max(estimates, key=lambda est: (_support(estimates, est[-1]), est[0]))
