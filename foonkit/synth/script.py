"""The scripted demonstration: an IKEA-ASM-style assembly by a hand proxy, frame by frame.

The hand proxy is a kinematic box. A part moves only while the hand holds it (or while it is
attached to a held part: legs move with the table top when the table is flipped); parts that
are not held stay where they are. Each segment of the script has an IKEA ASM label (``NA``
for the hand moving between actions) and, for labelled segments, the domain action and the
part it acts on. No physics: poses are computed, which makes the ground truth exact.

The sequence (side table): flip table top; then for each leg in a random order: reach (NA),
pick up leg (now and then: lay down leg and pick it up again), align leg screw with table
thread, spin leg, tighten leg, let go (NA); then flip table. The coffee table adds pick up
shelf and attach shelf to table before the final flip.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from ..errors import InputError
from ..geometry import compose, interpolate, invert, make_transform, rotation_transform
from ..io.furniture import Furniture
from ..io.limits import MAX_SYNTH_FRAMES

#: Seconds per segment before the per-seed jitter.
DURATIONS = {
    "idle": 0.6,
    "reach": 1.0,
    "flip table top": 2.4,
    "pick up leg": 1.4,
    "align leg screw with table thread": 1.6,
    "spin leg": 2.4,
    "tighten leg": 1.4,
    "lay down leg": 1.2,
    "pick up shelf": 1.4,
    "attach shelf to table": 2.0,
    "flip table": 3.0,
}

#: IKEA ASM label -> domain action.
DOMAIN_ACTIONS = {
    "flip table top": "flip_top",
    "pick up leg": "pick_up",
    "align leg screw with table thread": "align",
    "spin leg": "spin",
    "tighten leg": "tighten",
    "lay down leg": "lay_down",
    "pick up shelf": "pick_up",
    "attach shelf to table": "attach_shelf",
    "flip table": "flip_table",
}

SPIN_TURNS = 2.0  # turns of the leg during "spin leg"
TIGHTEN_TURNS = 0.5  # turns during "tighten leg"
HAND_SIZE = (0.09, 0.06, 0.03)


@dataclass
class Frame:
    """The world at one frame: part poses ``T_world_part``, the hand pose, what the hand moves."""

    T_world: dict[str, np.ndarray]
    T_world_hand: np.ndarray
    held: tuple[str, ...]  # the grasped part and every part attached to it
    label: str  # IKEA ASM label or "NA"


@dataclass
class Segment:
    label: str
    start: int
    end: int  # inclusive
    action: str | None = None
    part: str | None = None


@dataclass
class Demonstration:
    furniture: Furniture
    fps: float
    frames: list[Frame] = field(default_factory=list)
    segments: list[Segment] = field(default_factory=list)
    order: list[str] = field(default_factory=list)  # the order the legs were assembled in


class Script:
    """Builds a :class:`Demonstration` segment by segment."""

    def __init__(
        self,
        furniture: Furniture,
        T_world_init: dict[str, np.ndarray],
        T_world_hand_rest: np.ndarray,
        fps: float,
        rng: np.random.Generator,
        duration_scale: float = 1.0,
        duration_jitter: float = 0.25,
        lay_down_probability: float = 0.0,
        min_action_frames: int = 2,
    ) -> None:
        self.furniture = furniture
        self.poses = {k: np.array(v, dtype=float) for k, v in T_world_init.items()}
        self.hand = np.array(T_world_hand_rest, dtype=float)
        self.rest = np.array(T_world_hand_rest, dtype=float)
        self.fps, self.rng = fps, rng
        self.scale, self.jitter = duration_scale, duration_jitter
        self.lay_down_probability = lay_down_probability
        self.min_action_frames = min_action_frames
        self.children: dict[str, dict[str, np.ndarray]] = {}  # parent -> child -> T_parent_child
        self.demo = Demonstration(furniture, fps)
        self.planned = 0  # frames scripted so far (bounded by MAX_SYNTH_FRAMES)

    # ------------------------------------------------------------------ bookkeeping

    def _count(self, key: str, labelled: bool) -> int:
        seconds = DURATIONS[key] * self.scale * self.rng.uniform(1 - self.jitter, 1 + self.jitter)
        least = self.min_action_frames if labelled else 2
        count = max(least, int(round(seconds * self.fps)))
        self.planned += count
        if self.planned > MAX_SYNTH_FRAMES:  # stop before the frames are made
            raise InputError(
                f"the recording would have more than {MAX_SYNTH_FRAMES:,} frames; lower --fps, "
                "--duration-scale or --min-action-frames"
            )
        return count

    def _group(self, part: str) -> list[str]:
        out, todo = [], [part]
        while todo:
            p = todo.pop()
            out.append(p)
            todo += sorted(self.children.get(p, {}))
        return out

    def _set_part(self, part: str, T: np.ndarray) -> None:
        """Move ``part`` and, rigidly with it, everything attached to it."""
        self.poses[part] = T
        for child, T_part_child in self.children.get(part, {}).items():
            self._set_part(child, T @ T_part_child)

    def _segment(
        self, key: str, label: str, part: str | None, motion: Callable[[float], None]
    ) -> None:
        n = self._count(key, label != "NA")
        start = len(self.demo.frames)
        held = tuple(sorted(self._group(part))) if part else ()
        for i in range(n):
            motion((i + 1) / n)
            self.demo.frames.append(
                Frame({k: v.copy() for k, v in self.poses.items()}, self.hand.copy(), held, label)
            )
        action = DOMAIN_ACTIONS.get(label)
        self.demo.segments.append(
            Segment(label, start, start + n - 1, action, part if action else None)
        )

    # ------------------------------------------------------------------ motions

    def idle(self) -> None:
        self._segment("idle", "NA", None, lambda s: None)

    def reach(self, T_goal: np.ndarray, key: str = "reach") -> None:
        """Move the empty hand along an arc (NA)."""
        T0 = self.hand.copy()

        def motion(s: float) -> None:
            T = interpolate(T0, T_goal, _ease(s))
            T[2, 3] += 0.08 * np.sin(np.pi * s)
            self.hand = T

        self._segment(key, "NA", None, motion)

    def grasp_pose(self, part: str) -> np.ndarray:
        """Where the hand grips ``part``: beside it, on the side facing up most."""
        model = self.furniture.part(part).model
        T = self.poses[part]
        sx, sy, sz = model.size
        if model.label == "leg":
            along = -0.6 * sz  # legs hang from their top end towards -z
            candidates = [(0, sx), (1, sy)]
        else:
            along = 0.0
            candidates = [(0, sx), (1, sy)]
        best, best_up = None, -2.0
        for axis, extent in candidates:
            for sign in (1.0, -1.0):
                up = sign * T[2, axis]
                if up > best_up:
                    best, best_up = (axis, sign, extent), up
        axis, sign, extent = best
        offset = np.zeros(3)
        offset[axis] = sign * (extent / 2 + HAND_SIZE[2] / 2 + 0.002)
        if model.label == "leg":
            offset[2] = along
        return T @ make_transform(offset)

    def carry(self, key: str, label: str, part: str, path: Callable[[float], np.ndarray]) -> None:
        """The hand holds ``part`` and moves it along ``path(s) -> T_world_part``."""
        T_part_hand = invert(self.poses[part]) @ self.hand

        def motion(s: float) -> None:
            T = path(s)
            self._set_part(part, T)
            self.hand = T @ T_part_hand

        self._segment(key, label, part, motion)

    def arc(self, part: str, T_goal: np.ndarray, lift: float) -> Callable[[float], np.ndarray]:
        T0 = self.poses[part].copy()

        def path(s: float) -> np.ndarray:
            T = interpolate(T0, T_goal, _ease(s))
            T[2, 3] += lift * np.sin(np.pi * s)
            return T

        return path

    def attach(self, parent: str, child: str) -> None:
        self.children.setdefault(parent, {})[child] = invert(self.poses[parent]) @ self.poses[child]

    # ------------------------------------------------------------------ the assembly

    def flip(self, label: str, lift: float, end_height: float) -> None:
        """Turn the table top (and what is attached to it) over about its own x axis."""
        top = "table_top"
        T0 = self.poses[top].copy()
        axis = T0[:3, 0]

        def path(s: float) -> np.ndarray:
            e = _ease(s)
            T = np.eye(4)
            T[:3, :3] = rotation_transform(axis, np.pi * e)[:3, :3] @ T0[:3, :3]
            T[:3, 3] = T0[:3, 3]
            T[2, 3] = (1 - e) * T0[2, 3] + e * end_height + lift * np.sin(np.pi * s)
            return T

        self.reach(self.grasp_pose(top))
        self.carry(label, label, top, path)
        self.reach(self.rest)

    def leg(self, leg_id: str) -> None:
        part = self.furniture.part(leg_id)
        screw = _screw_length(part)
        T_top_leg = part.T_top_part
        turns = SPIN_TURNS + TIGHTEN_TURNS

        def on_hole(depth: float, turn: float) -> np.ndarray:
            """The leg ``depth`` metres out of its hole, turned ``turn`` turns back."""
            return compose(
                self.poses["table_top"],
                T_top_leg,
                make_transform((0.0, 0.0, -depth)),
                rotation_transform((0, 0, 1), -2 * np.pi * turn),
            )

        hover = on_hole(screw + 0.15, turns)
        while True:
            self.reach(self.grasp_pose(leg_id))
            # pick up: lift and turn upright, part of the way towards the top
            T0 = self.poses[leg_id].copy()
            mid = interpolate(T0, hover, 0.35)
            mid[2, 3] = max(T0[2, 3], hover[2, 3] - 0.05)
            self.carry("pick up leg", "pick up leg", leg_id, self.arc(leg_id, mid, 0.05))
            if self.rng.random() >= self.lay_down_probability:
                break
            # now and then the leg is put back (IKEA ASM has "lay down leg") and picked up again
            shift = np.append(self.rng.uniform(-0.015, 0.015, 2), 0.0)
            back = make_transform(shift) @ T0
            self.carry("lay down leg", "lay down leg", leg_id, self.arc(leg_id, back, 0.04))
            self.reach(make_transform((0.0, 0.0, 0.12)) @ self.hand)
        self.carry(
            "align leg screw with table thread",
            "align leg screw with table thread",
            leg_id,
            self.arc(leg_id, on_hole(screw + 0.002, turns), 0.04),
        )
        self.carry(
            "spin leg",
            "spin leg",
            leg_id,
            lambda s: on_hole(screw + 0.002 - s * (screw * 0.75 + 0.002), turns - s * SPIN_TURNS),
        )
        self.carry(
            "tighten leg",
            "tighten leg",
            leg_id,
            lambda s: on_hole(screw * 0.25 * (1 - s), TIGHTEN_TURNS * (1 - s)),
        )
        self.attach("table_top", leg_id)
        self.demo.order.append(leg_id)

    def shelf(self) -> None:
        part = self.furniture.part("shelf")
        goal = self.poses["table_top"] @ part.T_top_part
        self.reach(self.grasp_pose("shelf"))
        T0 = self.poses["shelf"].copy()
        lifted = interpolate(T0, goal, 0.3)
        lifted[2, 3] = max(T0[2, 3], goal[2, 3]) + 0.12
        self.carry("pick up shelf", "pick up shelf", "shelf", self.arc("shelf", lifted, 0.05))
        self.carry(
            "attach shelf to table", "attach shelf to table", "shelf", self.arc("shelf", goal, 0.05)
        )
        self.attach("table_top", "shelf")
        self.reach(self.rest)


def _ease(s: float) -> float:
    """Smooth start and stop (cubic ease in-out)."""
    return s * s * (3.0 - 2.0 * s)


def _screw_length(part) -> float:
    """How far the leg goes into its hole: the screw's length (what sticks out above the leg
    frame's origin), at least 2 cm for legs modelled without a screw."""
    return max(float(part.model.mesh.vertices[:, 2].max()), 0.02)


def standing_height(furniture: Furniture) -> float:
    """Height of the top's frame when the assembled table stands upright on z = 0."""
    lowest = 0.0
    for p in furniture.parts:
        z = (p.model.mesh.vertices @ p.T_top_part[:3, :3].T + p.T_top_part[:3, 3])[:, 2]
        lowest = min(lowest, float(z.min()))
    return -lowest


def run_script(
    furniture: Furniture,
    T_world_init: dict[str, np.ndarray],
    T_world_hand_rest: np.ndarray,
    fps: float,
    rng: np.random.Generator,
    duration_scale: float = 1.0,
    duration_jitter: float = 0.25,
    shuffle: bool = True,
    lay_down_probability: float = 0.0,
    min_action_frames: int = 2,
) -> Demonstration:
    """The whole demonstration for ``furniture`` from the initial poses."""
    script = Script(
        furniture,
        T_world_init,
        T_world_hand_rest,
        fps,
        rng,
        duration_scale,
        duration_jitter,
        lay_down_probability,
        min_action_frames,
    )
    top_height = float(T_world_init["table_top"][2, 3])
    legs = [p.id for p in furniture.legs]
    if shuffle:
        legs = [legs[i] for i in rng.permutation(len(legs))]
    script.idle()
    script.flip("flip table top", lift=0.22, end_height=top_height)
    for leg_id in legs:
        script.leg(leg_id)
        script.reach(script.rest)
    if any(p.label == "shelf" for p in furniture.parts):
        script.shelf()
    script.flip("flip table", lift=0.25, end_height=standing_height(furniture))
    script.idle()
    return script.demo
