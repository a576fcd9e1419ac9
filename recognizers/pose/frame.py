"""The part instances of one frame and their poses, from predicted class masks.

1. Each class mask is split into pieces (:func:`.instances.split_instances`), and pieces that
   are the mask spilling onto the background behind a part are dropped
   (:func:`.instances.drop_bleed`).
2. Every piece gets a pose (one network batch for the frame) and is checked against the
   image (:func:`.verify.check_pose`).
3. A piece that holds several instances (legs lying side by side come out as one piece from a
   coarse mask) is explained only in part by its pose: the pixels the pose does not explain
   become pieces again and get poses of their own, up to the class's instance count.
4. Pieces of one instance (a leg cut in two by the hand holding it) are merged: when the pose
   of one explains most of the other's points, or, for a single-instance class (the table
   top), when the union's pose explains more of the image than either piece's.
5. Poses that do not explain their piece (:data:`MIN_FIT`) are dropped; the rest are ranked
   by how much of the image they explain and at most the class's instance count are kept.
   A pose the image contradicts (:data:`MIN_COVERAGE`) is refined both ways
   (:meth:`FrameEstimator.repair`) and checked again, and stays weak (:class:`FrameParts`)
   if it still fails. Two instances cannot be in one place: a pose whose model lies inside
   one ranked before it (:data:`OVERLAP`) is a second estimate of that instance and dropped.
6. A piece can be cut short by another class's mask: the coarse recognizer labels the lower
   half of a leg held in front of the table top "table top" (they look alike), and the
   network, given the upper half, slides the leg 7-14 cm along its axis. Where every
   instance of a class has a verified pose, the pixels of its mask that lie in front of
   those poses are not that class; a class short of verified instances splits its mask with
   those pixels added and estimates the new pieces (:meth:`FrameEstimator.reclaim`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .estimate import Estimator, Result
from .instances import MIN_PIECE, drop_bleed, split_instances
from .verify import (
    DEPTH_TOLERANCE,
    MASK_SLACK,
    Check,
    box_grid,
    check_pose,
    dilate,
    inside_share,
    on_surface,
    render_depth,
)

#: Fewest of a piece's points its pose must put on the model surface.
MIN_FIT = 0.5
#: Fewest of the model's seen points that must fall in the class mask.
MIN_COVERAGE = 0.7
#: A piece whose pose leaves this share of its pixels unexplained may hold more instances.
SPLIT_UNEXPLAINED = 0.25
#: Fewest pixels a left-over part of a piece needs to be estimated on its own.
MIN_RESIDUAL = 2 * MIN_PIECE
#: Steps of the two-way refinement that repairs a pose the image contradicts.
REPAIR_STEPS = 15
#: Two pieces are one instance when one's pose explains this share of the other's points.
MERGE_COVER = 0.6
#: A pose with this share of its model's volume inside the model of another instance of its
#: class estimated in the same frame is an estimate of that instance.
OVERLAP = 0.4


@dataclass
class FrameData:
    """What the estimates of one frame are checked against."""

    rgb: np.ndarray  #: (H, W, 3) uint8
    depth: np.ndarray  #: (H, W) float32 metres, 0 where unknown
    K: np.ndarray  #: (3, 3) intrinsics
    masks: dict[str, np.ndarray]  #: class label -> (H, W) bool class mask
    seed: int = 0
    #: (H, W) bool: pixels of a class mask known not to be that class, set by
    #: :meth:`FrameEstimator.instances` (:meth:`FrameEstimator.spare_pixels`)
    spare: np.ndarray | None = None

    def __post_init__(self) -> None:
        self.slack = {lab: dilate(m, MASK_SLACK) for lab, m in self.masks.items()}


@dataclass
class Candidate:
    label: str
    mask: np.ndarray  #: (H, W) bool: the instance's pixels
    result: Result
    check: Check
    centre: np.ndarray  #: model centre in the camera frame

    @property
    def score(self) -> float:
        return self.check.score()

    @property
    def possible(self) -> bool:
        return self.check.fit >= MIN_FIT and self.check.coverage >= MIN_COVERAGE


@dataclass
class FrameParts:
    """The instances of one class in a frame: ``good`` poses passed verification (at most the
    class's instance count, best first); ``weak`` ones put the piece's points on the model
    (:data:`MIN_FIT`) but the image contradicts them (:data:`MIN_COVERAGE`): their position is
    wrong, their rotation is often right (a table top turned over in a hand that hides half
    of it), and :mod:`.smooth` uses it to follow the part's symmetric representative."""

    good: list[Candidate]
    weak: list[Candidate]


class FrameEstimator:
    """``instances(frame)``: :class:`FrameParts` per class of ``frame.masks``; ``check(frame,
    label, T, piece)``: the verification of any pose. ``keys``: class label -> object model
    key; ``counts``: class label -> instances."""

    def __init__(self, estimator: Estimator, keys: dict[str, str], counts: dict[str, int]):
        self.estimator, self.keys, self.counts = estimator, keys, counts
        self.centres, self.boxes = {}, {}
        for key in set(keys.values()):
            pts = estimator.models[key].points
            self.centres[key] = (pts.min(0) + pts.max(0)) / 2
            self.boxes[key] = (pts.min(0), pts.max(0))

    def centre(self, label: str, T: np.ndarray) -> np.ndarray:
        """The centre of the model's bounding box at pose ``T`` (camera frame): it does not
        move under the part's symmetries."""
        return T[:3, :3] @ self.centres[self.keys[label]] + T[:3, 3]

    def check(
        self,
        frame: FrameData,
        label: str,
        T: np.ndarray,
        piece: np.ndarray,
        extra: np.ndarray | None = None,
    ) -> Check:
        """The verification of pose ``T`` of ``piece`` (``extra``: pixels of other classes'
        masks the piece has taken, :meth:`reclaim`; they count as its class's)."""
        key = self.keys[label]
        model = self.estimator.models[key]
        slack = frame.slack.get(label)
        if slack is None:
            slack = np.zeros(frame.depth.shape, dtype=bool)
        if extra is not None:
            slack = slack | dilate(extra, MASK_SLACK)
        return check_pose(
            T, model.points, self.estimator.trees[key], piece, slack, frame.depth, frame.K
        )

    def _estimate(
        self,
        frame: FrameData,
        jobs: list[tuple[str, np.ndarray]],
        extras: list[np.ndarray] | None = None,
    ) -> list[Candidate | None]:
        """Poses and checks of (label, piece) jobs, one network batch (``extras``: per job,
        the pixels of other classes the piece took, :meth:`check`)."""
        results = self.estimator.estimate(
            frame.rgb,
            frame.depth,
            frame.K,
            [(m, self.keys[lab]) for lab, m in jobs],
            seed=frame.seed,
        )
        extras = extras or [None] * len(jobs)
        out: list[Candidate | None] = []
        for (label, m), r, extra in zip(jobs, results, extras, strict=True):
            if r is None:
                out.append(None)
                continue
            check = self.check(frame, label, r.T, m, extra)
            out.append(Candidate(label, m, r, check, self.centre(label, r.T)))
        return out

    def instances(self, frame: FrameData) -> dict[str, FrameParts]:
        labels = [lab for lab in sorted(frame.masks) if lab in self.keys]
        everything = np.zeros(frame.depth.shape, dtype=bool)
        for m in frame.masks.values():
            everything |= m
        jobs = []
        for label in labels:
            pieces = split_instances(frame.masks[label], frame.depth)
            jobs += [(label, p) for p in drop_bleed(pieces, everything, frame.depth)]
        found = [c for c in self._estimate(frame, jobs) if c is not None]
        found = self._split(frame, found)
        out = {}
        for label in labels:
            mine = [c for c in found if c.label == label]
            mine = self._merge(frame, mine, self.counts.get(label, 1))
            out[label] = self._select(frame, mine, self.counts.get(label, 1))
        return self.reclaim(frame, out)

    def spare_pixels(self, frame: FrameData, parts: dict[str, FrameParts]) -> np.ndarray:
        """(H, W) bool: pixels that a class mask gives to a class every instance of which
        has a verified pose here, inside the silhouette of one of those poses and at least
        :data:`.verify.DEPTH_TOLERANCE` in front of its surface (:func:`.verify.
        render_depth`), on the surface of none (:func:`.verify.on_surface`): something in
        front of that part, which the mask gave the part; whatever it is, it is not that
        class. (The mask's outline spilling onto the bench is outside every silhouette.)"""
        depth = frame.depth
        spare = np.zeros(depth.shape, dtype=bool)
        for label, found in parts.items():
            if not found.good or len(found.good) < self.counts.get(label, 1):
                continue
            mask = frame.masks[label] & (depth > 0)
            key = self.keys[label]
            points, tree = self.estimator.models[key].points, self.estimator.trees[key]
            front = np.zeros_like(mask)
            explained = np.zeros_like(mask)
            for c in found.good:
                surface = render_depth(c.result.T, points, depth.shape, frame.K)
                front |= mask & np.isfinite(surface) & (depth < surface - DEPTH_TOLERANCE)
                explained |= on_surface(c.result.T, tree, mask, depth, frame.K)
            spare |= front & ~explained
        return spare

    def reclaim(self, frame: FrameData, parts: dict[str, FrameParts]) -> dict[str, FrameParts]:
        """``parts`` with the classes that have fewer verified instances than they have
        instances given another chance on the spare pixels of other classes
        (:meth:`spare_pixels`): the class mask with those pixels added is split again
        (:func:`.instances.split_instances`), and each new piece that holds at least
        :data:`.instances.MIN_PIECE` of them and no pixel of a verified instance of its
        class is estimated (those pixels counting as its class's in the verification). The
        new poses that pass, best first, become verified instances while the class has room
        and they share no space with one; weak estimates of the same instance (sharing
        pixels or space with it) are dropped. A leg whose lower half the top's mask took
        and whose middle the hand hides is seen again from its lower half."""
        spare = self.spare_pixels(frame, parts)
        frame.spare = spare
        if not spare.any():
            return parts
        jobs, extras = [], []
        for label, found in sorted(parts.items()):
            if len(found.good) >= self.counts.get(label, 1):
                continue
            mask = frame.masks[label]
            other = spare & ~mask
            if int(other.sum()) < MIN_PIECE:
                continue
            taken = np.zeros(mask.shape, dtype=bool)
            for c in found.good:
                taken |= c.mask
            everything = np.zeros(mask.shape, dtype=bool)
            for m in frame.masks.values():
                everything |= m
            pieces = split_instances(mask | other, frame.depth)
            for piece in drop_bleed(pieces, everything, frame.depth):
                extra = piece & other
                if int(extra.sum()) >= MIN_PIECE and not (piece & taken).any():
                    jobs.append((label, piece))
                    extras.append(extra)
        if not jobs:
            return parts
        new = [c for c in self._estimate(frame, jobs, extras) if c is not None and c.possible]
        out = {label: FrameParts(list(f.good), list(f.weak)) for label, f in parts.items()}
        for c in sorted(new, key=lambda c: -c.score):
            found = out[c.label]
            if len(found.good) >= self.counts.get(c.label, 1):
                continue
            if any(self.overlaps(c.label, c.result.T, g.result.T) for g in found.good):
                continue
            found.good.append(c)
            found.weak = [
                w
                for w in found.weak
                if not (w.mask & c.mask).any()
                and not self.overlaps(c.label, c.result.T, w.result.T)
            ]
        return out

    def repair(self, frame: FrameData, c: Candidate) -> Candidate:
        """``c`` with its pose refined both ways, when that passes verification; ``c``
        otherwise. The estimator's ICP pulls the piece's points onto the model, which cannot
        move a flat face along itself: a table top estimated from half its mask stays
        centimetres off, sticking out of the mask. Here the model's points that the camera
        would see outside the piece are pulled onto the piece's points too (the silhouette
        pulls the model back in), over :data:`REPAIR_STEPS` point-to-plane steps."""
        from scipy.spatial import cKDTree

        from .refine import _plane_step, invert_small
        from .samples import backproject

        depth, K = frame.depth, frame.K
        # a part of which there is one: all of its class mask is the part (the depth split
        # cuts a table top seen edge-on into strips)
        mask = frame.masks[c.label] if self.counts.get(c.label, 1) == 1 else c.mask
        ys, xs = np.nonzero(mask & (depth > 0))
        if len(xs) < MIN_PIECE:
            return c
        if len(xs) > 500:
            pick = np.linspace(0, len(xs) - 1, 500).astype(int)
            ys, xs = ys[pick], xs[pick]
        observed = backproject(xs, ys, depth[ys, xs], K)
        observed_tree = cKDTree(observed)
        inside = dilate(mask, MASK_SLACK)
        key = self.keys[c.label]
        model, tree = self.estimator.models[key], self.estimator.trees[key]
        H, W = depth.shape
        T = c.result.T.copy()
        for _ in range(REPAIR_STEPS):
            R, t = T[:3, :3], T[:3, 3]
            local = (observed - t) @ R
            dist, idx = tree.query(local)
            near = dist < 0.05
            # model points the camera would see (not behind the observed surface) off the piece
            X = model.points @ R.T + t
            z = np.maximum(X[:, 2], 1e-6)
            u = np.floor(K[0, 0] * X[:, 0] / z + K[0, 2] + 0.5).astype(np.int64)
            v = np.floor(K[1, 1] * X[:, 1] / z + K[1, 2] + 0.5).astype(np.int64)
            ok = (X[:, 2] > 1e-3) & (u >= 0) & (u < W) & (v >= 0) & (v < H)
            d = np.full(len(X), np.inf)
            d[ok] = depth[v[ok], u[ok]]
            d = np.where(d > 0, d, np.inf)
            outside = ok & (X[:, 2] <= d + DEPTH_TOLERANCE)
            outside[ok] &= ~inside[v[ok], u[ok]]
            _, nearest = observed_tree.query(X[outside])
            local_b = (observed[nearest] - t) @ R  # the observed points, in the part frame
            M = _plane_step(
                local[near],
                model.points[idx[near]],
                model.normals[idx[near]],
                local_b,
                model.points[outside],
            )
            T = T @ invert_small(M)
            if np.linalg.norm(M[:3, 3]) < 1e-4:
                break
        check = self.check(frame, c.label, T, mask)
        if check.fit >= MIN_FIT and check.coverage >= MIN_COVERAGE:
            result = Result(T, c.result.confidence, c.result.pixels, c.result.box)
            return Candidate(c.label, mask, result, check, self.centre(c.label, T))
        return c

    def _split(self, frame: FrameData, found: list[Candidate]) -> list[Candidate]:
        """Pieces explained only in part by their pose give their unexplained pixels a pose
        of their own (classes with several instances), round by round."""
        depth = frame.depth
        for _ in range(max(self.counts.values(), default=1) - 1):
            jobs, owners = [], []
            for k, c in enumerate(found):
                if self.counts.get(c.label, 1) < 2 or not c.possible:
                    continue
                pixels = int((c.mask & (depth > 0)).sum())
                rest = c.mask & ~dilate(c.check.explained, 1)
                if rest.sum() < max(MIN_RESIDUAL, SPLIT_UNEXPLAINED * pixels):
                    continue
                for p in split_instances(rest, depth, min_pixels=MIN_RESIDUAL):
                    jobs.append((c.label, p))
                    owners.append(k)
            if not jobs:
                break
            new = self._estimate(frame, jobs)
            for k, (_, p), c in zip(owners, jobs, new, strict=True):
                if c is not None and c.possible:
                    found[k] = _with_mask(found[k], found[k].mask & ~p)
                    found.append(c)
        return found

    def _covers(self, frame: FrameData, a: Candidate, b: Candidate) -> bool:
        """Whether the model at ``a``'s pose explains :data:`MERGE_COVER` of ``b``'s points."""
        from .samples import backproject

        depth = frame.depth
        ys, xs = np.nonzero(b.mask & (depth > 0))
        if len(xs) == 0:
            return False
        if len(xs) > 300:
            pick = np.linspace(0, len(xs) - 1, 300).astype(int)
            ys, xs = ys[pick], xs[pick]
        pts = backproject(xs, ys, depth[ys, xs], frame.K)
        T = a.result.T
        dist, _ = self.estimator.trees[self.keys[a.label]].query((pts - T[:3, 3]) @ T[:3, :3])
        return float(np.mean(dist < 0.015)) >= MERGE_COVER

    def _merge(self, frame: FrameData, mine: list[Candidate], count: int) -> list[Candidate]:
        while len(mine) > 1:
            pair = None
            for x, a in enumerate(mine):
                for b in mine[x + 1 :]:
                    if self._covers(frame, a, b) or self._covers(frame, b, a):
                        pair = (a, b)
                        break
                if pair:
                    break
            if pair is None and count == 1:
                ranked = sorted(mine, key=lambda c: -c.score)
                a, b = ranked[0], ranked[1]
                if b.check.fit >= MIN_FIT and b.mask.sum() >= 0.2 * a.mask.sum():
                    pair = (a, b)
            if pair is None:
                break
            a, b = pair
            merged = self._estimate(frame, [(a.label, a.mask | b.mask)])[0]
            rest = [c for c in mine if c is not a and c is not b]
            best = max((a, b), key=lambda c: c.score)
            if merged is not None and merged.possible and merged.score >= best.score:
                mine = [*rest, merged]
            elif count == 1:
                mine = [*rest, best]  # the two could not be one: keep the better
            else:
                mine = [*rest, a, b]
                break
        return mine

    def overlaps(self, label: str, T_a: np.ndarray, T_b: np.ndarray) -> bool:
        """Whether two instances of ``label`` at these poses would interpenetrate
        (:data:`OVERLAP` of either model inside the other's bounding box)."""
        lo, hi = self.boxes[self.keys[label]]
        volume = box_grid(lo, hi)
        return (
            max(inside_share(volume, T_a, T_b, lo, hi), inside_share(volume, T_b, T_a, lo, hi))
            >= OVERLAP
        )

    def _select(self, frame: FrameData, mine: list[Candidate], count: int) -> FrameParts:
        """The best candidates of a class that do not overlap: good ones up to ``count``, and
        as many weak ones, each first given a chance to be repaired (:meth:`repair`)."""
        good: list[Candidate] = []
        weak: list[Candidate] = []
        for c in sorted(mine, key=lambda c: (not c.possible, -c.score)):
            if c.check.fit < MIN_FIT:
                continue
            if any(self.overlaps(c.label, c.result.T, k.result.T) for k in good + weak):
                continue
            if not c.possible and len(weak) < count:
                c = self.repair(frame, c)
                if c.possible and any(
                    self.overlaps(c.label, c.result.T, k.result.T) for k in good + weak
                ):
                    continue
            if c.possible and len(good) < count:
                good.append(c)
            elif not c.possible and len(weak) < count:
                weak.append(c)
        return FrameParts(good, weak)


def _with_mask(c: Candidate, mask: np.ndarray) -> Candidate:
    return Candidate(c.label, mask, c.result, c.check, c.centre)
