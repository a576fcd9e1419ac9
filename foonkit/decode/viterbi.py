"""Grammar-constrained decoding of action scores (``foonkit build --decode viterbi``).

Model
-----
The input is compressed into runs of constant argmax over the domain's label classes
(``Track.project``); segment boundaries are restricted to run boundaries. Each run k has a
length n_k and a score E[k, c] = w * sum over its frames of log p(c) (for the segment form,
n_k * log of the run's mean probability). Class 0 is background (NA + other); labels of other
furniture are dropped.

Hidden state at a run boundary: (s, a, phase) with s the domain state (per object class, the
multiset of its instances' states; see ``compiled``), a the label class of the last unit (or
none) and phase = inside that unit's segment, or in background after it. Moves, each scored:

* stay in the segment or in background (free);
* unit -> background, or background -> the same unit again (a continuation: no new unit,
  the domain state does not change): ``switch_penalty`` each;
* start a new unit of class c != a: only if the domain allows c in state s (preconditions,
  requires, effects, instance counts); s becomes the effect's state; cost ``switch_penalty``
  plus ``irregular_penalty`` per irregular step (a non-canonical pre-state: a leg spun without
  being aligned). The new unit's first piece spans 1..``max_entry_runs`` runs and at least the
  action's ``min_frames`` frames (a semi-Markov duration constraint on each new unit).

The start state is any combination of allowed initial states (``initial_penalty`` for each
non-default one: a table top may already lie upside down when the video starts).

Priors for weak recognizers (all off by default; ``DecodeParams.robust()``, ``foonkit build
--robust``, turns on the values chosen on IKEA ASM's C3D predictions):

* goal (``priors``): the end state scores ``-goal_weight`` per instance short of the domain's
  goal (``soft``) or ``-1e6`` (``hard``), so steps the recognizer missed are put back where the
  grammar needs them -- a leg spun must have been aligned, the table must end upright;
* calibrated background (``evidence``): ``background_weight`` scales the background
  probability and every action may take ``hide_rate`` of it, so a background run can hide a
  step at a price set by how strongly it says "nothing happens"; ``split_frames`` cuts long
  runs so that several missed steps fit into one background stretch;
* durations (``durations``): per action a shifted geometric length model learned from ground
  truth replaces the domain's ``min_frames``: every frame in a unit adds log(1 - q), every new
  unit log q - min * log(1 - q).

A step placed where none of its runs favours its class is marked inferred (the assembler writes
``params["inferred"]``; its confidence is its class's mean probability over its frames, low).
The priors change the run scores, the entry scores and the end scores only: the search below
stays exact with them (tests/decode/test_build_priors.py).

Search (exact)
--------------
Viterbi over all hidden states costs O(K * S * C * B) per video (K runs, S domain states, C
classes, B the most predecessors of a state): 86,400 hidden states per boundary for the Kallax
drawer. Nearly all of them are hopeless, so the decoder keeps only nodes whose *optimistic*
score f = V + U can still reach the optimum, where V is the node's Viterbi score and U an upper
bound on the best score of the remaining runs from that node:

* compiled pass (numba installed, ``viterbi_kernel``): U is computed by a backward pass of
  the same model without the minimum-duration limits over an *abstract domain*
  (``_abstraction``: at most ``ABSTRACT_STATES`` states; all IKEA lack domains are exact,
  the drawer merges the states of its two one-state-per-class panels; with a goal prior,
  states that miss the goal by different counts stay apart, so the end scores are exact):
  every real move maps to an abstract move that scores at least as much, so U never
  underestimates;
* numpy pass (fallback, the same bound as array operations): same result, ~5x slower.

Pass 1 cuts nodes ``DELTA`` nats below the best f and ends at a real path of score R (a lower
bound on the optimum). If every node it cut had f < R, no cut node could lie on an optimal
path, and the result is the exact one; otherwise pass 2 cuts only nodes with f < R (always
safe). A node on an optimal path is never cut, and its value and back-pointers are formed by
the same float operations with the same tie-breaking (stay before continuation before entry,
shortest first piece, first predecessor, first (a, phase)) as the dense recursion, so the
decoded path -- not just its score -- equals full Viterbi's
(tests/decode/test_build_viterbi_exact.py compares with the dense reference on random cases
with ties). Work per boundary is proportional to the few live rows (tens, of 2,700), the
backward pass to K * (abstract moves + abstract states * C). ``beam`` (not the default) is an
approximation: it drops rows ``beam`` nats behind the best V.

Every path the decoder can return is legal in the domain, and the assembler follows its
pre-state choices, so every decoded plan validates against its domain.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass
from pathlib import Path
from types import SimpleNamespace

import numpy as np

from . import viterbi_kernel as kernel
from .assemble import Step
from .compiled import CompiledDomain
from .params import DecodeParams
from .priors import duration_terms, goal_scores, missing_per_state
from .track import Runs

NEG = -1e18
USE_KERNEL = True  #: use the compiled forward pass when numba is installed
ABSTRACT_STATES = 500  #: the compiled pass's bound uses at most this many abstract states
DELTA = 20.0  #: pass 1 keeps nodes whose optimistic score is within this many nats of the best


@dataclass
class Decoded:
    steps: list[Step]
    initial: dict[str, list[str]]
    score: float
    labels: np.ndarray  #: (K,) decoded class per run


def decode(runs: Runs, cd: CompiledDomain, params: DecodeParams = DecodeParams()) -> Decoded:
    """Exact Viterbi decode (``params.beam`` None) or a beam search (see module doc)."""
    prob = _Problem(runs, cd, params)
    if params.beam is not None:
        return _backtrack(runs, cd, _forward(prob, beam=params.beam), params.priors_on)
    # pass 1: prune on the optimistic score f = V + bound, DELTA nats behind the best f
    trace = _forward(prob, delta=DELTA)
    lb = trace.score  # the score of a real path: a lower bound on the optimum
    floor = lb - _tolerance(lb)
    if trace.pruned_max >= floor:
        # pass 1 may have cut a node that could still reach the optimum: exact pass
        trace = _forward(prob, floor=floor)
    return _backtrack(runs, cd, trace, params.priors_on)


def _tolerance(score: float) -> float:
    """Slack for rounding in the bound comparison (pruning less is always safe)."""
    return 1e-3 + 1e-7 * abs(score)


class _Problem:
    """Per-video arrays shared by the passes: scores, cumulative sums, bound, domain tables."""

    def __init__(self, runs: Runs, cd: CompiledDomain, params: DecodeParams):
        self.cd, self.params = cd, params
        self.K = len(runs.n)
        self.S, self.C = len(cd.states), cd.n_label_classes
        lam = params.switch_penalty
        self.E = params.emission_weight * runs.logp
        self.entry = None  #: per-class score of a new unit (the duration model), or None
        if params.durations is None:
            dmin = np.maximum(1, np.round(cd.min_frames() * params.min_frames_scale))
        else:
            dmin, per_frame, self.entry = duration_terms(
                cd, params.durations, params.duration_weight, params.min_frames_scale
            )
            self.E = self.E + runs.n[:, None] * per_frame[None, :]
        self.cumE = np.vstack([np.zeros((1, self.C)), np.cumsum(self.E, axis=0)])
        self.cumN = np.concatenate(([0], np.cumsum(runs.n)))
        self.dmin = dmin.astype(np.int64)
        self.tables = _tables(cd, lam, params.irregular_penalty, self.entry)
        self.final = goal_scores(cd, params.goal, params.goal_weight)  #: (S,) end scores
        self.by_goal = bool(self.final.any())  #: the bound must tell end scores apart
        self._G = None

    @property
    def G(self) -> np.ndarray:
        """The bound U as G[j, phase, abstract state, a] (see ``viterbi_kernel._backward``),
        computed on first use; compiled when numba is installed."""
        if self._G is None:
            p = self.params
            alpha, n_abs, *moves = _abstraction(
                self.cd, p.switch_penalty, p.irregular_penalty, self.entry, self.by_goal
            )
            final_abs = np.full(n_abs, NEG)
            np.maximum.at(final_abs, alpha, self.final)  # the best end score each x stands for
            backward = kernel.backward if USE_KERNEL and kernel.backward else _backward_numpy
            self._G = backward(self.E, float(p.switch_penalty), n_abs, *moves, final_abs)
        return self._G


def _backward_numpy(E, lam, n_abs, ab_ptr, ab_cls, ab_dst, ab_cost, final_abs):
    """``viterbi_kernel._backward`` as array operations (one set per run)."""
    K, C = E.shape
    A = C
    src = np.repeat(np.arange(n_abs), np.diff(ab_ptr))
    key = src * C + ab_cls
    first = np.flatnonzero(np.r_[True, key[1:] != key[:-1]]) if len(key) else key
    G = np.empty((K + 1, 2, n_abs, A))
    G[K] = final_abs[None, :, None]
    G[K, 0, :, 0] = NEG
    cols = np.arange(A)
    for j in range(K - 1, -1, -1):
        e = E[j]
        G0, G1 = G[j + 1, 0], G[j + 1, 1]
        Y = np.full(n_abs * C, NEG)
        if len(key):
            Y[key[first]] = np.maximum.reduceat(ab_cost + G0[ab_dst, ab_cls], first)
        Y = Y.reshape(n_abs, C) + e
        Y[:, 0] = NEG
        b1 = np.argmax(Y, axis=1)
        y1 = Y[np.arange(n_abs), b1]
        Y[np.arange(n_abs), b1] = NEG
        y2 = Y.max(axis=1)
        ent = np.where(cols[None, :] == b1[:, None], y2[:, None], y1[:, None])
        G[j, 0] = np.maximum(np.maximum(e + G0, e[0] - lam + G1), ent)
        G[j, 1] = np.maximum(np.maximum(e[0] + G1, e - lam + G0), ent)
        G[j, 0, :, 0] = NEG
        G[j, 1, :, 0] = np.maximum(e[0] + G1[:, 0], y1)
    return G


@dataclass
class _Trace:
    """One forward pass, back-tracked (``viterbi_kernel._walk``): the class per run, the
    pieces (first run, last run, class, kind, predecessor slot, state after), the start state,
    the best final score and the best optimistic score among the nodes the pass cut."""

    labels: np.ndarray
    pieces: np.ndarray
    s0: int
    score: float
    pruned_max: float


def _forward(
    prob: _Problem, *, delta: float | None = None, floor: float | None = None, beam=None
) -> _Trace:
    """One forward pass (see ``_forward_numpy``), compiled when numba is installed."""
    if kernel.forward is None or not USE_KERNEL:
        return _forward_numpy(prob, delta=delta, floor=floor, beam=beam)
    cd, p = prob.cd, prob.params
    init: dict[int, float] = {}
    for s0, irr in cd.initial:
        init[s0] = max(init.get(s0, NEG), -p.initial_penalty * irr)
    rows0 = np.array(sorted(init), dtype=np.int64)
    vals0 = np.array([init[s] for s in rows0.tolist()])
    if beam is not None:
        mode, param = kernel.MODE_BEAM, float(beam)
    elif floor is not None:
        mode, param = kernel.MODE_FLOOR, float(floor)
    else:
        mode, param = kernel.MODE_DELTA, float(delta)
    _, costT, pred1, _, _ = prob.tables
    push_ptr, push_dst, push_b, push_cost = _push_tables(
        cd, p.switch_penalty, p.irregular_penalty, prob.entry
    )
    alpha = _abstraction(cd, p.switch_penalty, p.irregular_penalty, prob.entry, prob.by_goal)[0]
    out = kernel.forward(
        prob.E,
        prob.cumE,
        prob.cumN,
        prob.dmin,
        prob.G,
        alpha,
        float(p.switch_penalty),
        int(p.max_entry_runs),
        pred1,
        costT,
        push_ptr,
        push_dst,
        push_b,
        push_cost,
        rows0,
        vals0,
        mode,
        param,
        prob.final,
    )
    labels, pieces, s0, score, pruned_max = out
    return _Trace(labels, pieces, int(s0), float(score), float(pruned_max))


def _forward_numpy(
    prob: _Problem, *, delta: float | None = None, floor: float | None = None, beam=None
) -> _Trace:
    """The Viterbi recursion over live rows only. A node (s, a, phase) at boundary j is cut
    when its optimistic score V + G[j, phase, alpha(s), a] is below ``floor`` (fixed) or ``delta``
    behind the best such score; with ``beam``, rows whose best V is ``beam`` behind the best."""
    cd, K, S, C = prob.cd, prob.K, prob.S, prob.C
    A = C  # a = 0: no unit yet; a = c >= 1: last unit's class
    lam, M = prob.params.switch_penalty, prob.params.max_entry_runs
    E, cumE, cumN, dmin, G = prob.E, prob.cumE, prob.cumN, prob.dmin, prob.G
    alpha = _abstraction(cd, lam, prob.params.irregular_penalty, prob.entry, prob.by_goal)[0]
    gidx, costT, pred1, succ_ptr, succ_idx = prob.tables
    cls = np.arange(C - 1)

    V = np.full((S, A, 2), NEG)  # dense values at boundary j (live rows only, rest NEG)
    rows0 = np.unique([s0 for s0, _ in cd.initial])
    for s0, irr in cd.initial:
        V[s0, 0, 1] = max(V[s0, 0, 1], -prob.params.initial_penalty * irr)
    sub = np.full(((S + 1), C), NEG)  # best entry source score per (source state, class)
    sub_flat = sub.reshape(-1)
    subL = np.zeros((S, C), dtype=np.int16)
    mark = np.zeros(S, dtype=bool)
    tr = SimpleNamespace(rows=[rows0], Wa=[], bp_act=[], bp_L=[], bp_src=[], bp_k=[], bp_bg=[])
    Wv0, Wa0 = _w(V[rows0])
    Wv = [Wv0]
    tr.Wa.append(Wa0)
    pruned_max = NEG
    for j in range(K):
        e = E[j]
        # entry sources: states live at boundaries i = j+1-L, L = 1..M (best L per (s, c))
        srcs = []
        for L in range(1, min(M, j + 1) + 1):
            i = j + 1 - L
            Ri = tr.rows[i]
            ok = (cumN[j + 1] - cumN[i]) >= dmin
            seg = np.where(ok, cumE[j + 1] - cumE[i], NEG)
            cand = Wv[i] + seg
            cur = sub[Ri]
            better = cand > cur
            sub[Ri] = np.where(better, cand, cur)
            sl = subL[Ri]
            sl[better] = L
            subL[Ri] = sl
            srcs.append(Ri)
        src_rows = np.concatenate(srcs)
        # rows that can be live after run j: live ones and successors of entry sources
        lo, hi = succ_ptr[src_rows], succ_ptr[src_rows + 1]
        mark[tr.rows[j]] = True
        mark[_ranges(succ_idx, lo, hi)] = True
        D = np.flatnonzero(mark)
        mark[D] = False
        Vr = V[D]
        stay = Vr[:, 1:, 0] + e[1:]
        cont = Vr[:, 1:, 1] + e[1:] - lam
        act = np.maximum(stay, cont)
        kind = (cont > stay).astype(np.int8)
        vals = sub_flat[gidx[D]] + costT[D]  # (|D|, C-1, B); first best predecessor wins
        k = np.argmax(vals, axis=2)
        entry = np.take_along_axis(vals, k[:, :, None], axis=2)[:, :, 0]
        better = entry > act
        act = np.where(better, entry, act)
        kind = np.where(better, 2, kind).astype(np.int8)
        src = pred1[D[:, None], cls[None, :], k]
        srcS = np.where(better, src, 0)
        srcL = np.where(better, subL[np.minimum(src, S - 1), cls[None, :] + 1], 0).astype(np.int16)
        srcK = np.where(better, k, 0).astype(np.int16)
        sub[src_rows] = NEG
        stay_bg = Vr[:, :, 1] + e[0]
        from_act = Vr[:, :, 0] + e[0] - lam
        bg = np.maximum(stay_bg, from_act)
        Vn = np.empty((len(D), A, 2))
        Vn[:, 0, 0] = NEG
        Vn[:, 1:, 0] = act
        Vn[:, :, 1] = bg
        # pruning
        alive = Vn > NEG / 2
        if beam is None:
            f = np.empty_like(Vn)
            x = alpha[D]
            f[:, :, 0] = Vn[:, :, 0] + G[j + 1, 0, x]
            f[:, :, 1] = Vn[:, :, 1] + G[j + 1, 1, x]
            cut = floor if delta is None else f[alive].max() - delta
            keep = alive & (f >= cut)
            gone = alive & ~keep
            if gone.any():
                pruned_max = max(pruned_max, float(f[gone].max()))
        else:
            best = Vn.reshape(len(D), -1).max(axis=1)
            keep = alive & (best > max(NEG / 2, best.max() - beam))[:, None, None]
        Vn[~keep] = NEG
        live = keep.reshape(len(D), -1).any(axis=1)
        R = D[live]
        Vn = Vn[live]
        V[tr.rows[j]] = NEG
        V[R] = Vn
        tr.rows.append(R)
        tr.bp_bg.append((from_act > stay_bg)[live])
        tr.bp_act.append(kind[live])
        tr.bp_L.append(srcL[live])
        tr.bp_src.append(srcS[live])
        tr.bp_k.append(srcK[live])
        Wn, Wan = _w(Vn)
        Wv.append(Wn)
        tr.Wa.append(Wan)
    labels, pieces, s0, score = kernel.walk_py(
        tr.rows,
        tr.Wa,
        tr.bp_act,
        tr.bp_L,
        tr.bp_src,
        tr.bp_k,
        tr.bp_bg,
        V[tr.rows[K]] + prob.final[tr.rows[K], None, None],  # the goal prior's end score
    )
    return _Trace(labels, pieces, int(s0), float(score), float(pruned_max))


def _ranges(idx: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """Concatenation of idx[lo[i]:hi[i]] over i, without a Python loop."""
    n = hi - lo
    total = int(n.sum())
    if total == 0:
        return idx[:0]
    starts = np.repeat(lo - np.concatenate(([0], np.cumsum(n)[:-1])), n)
    return idx[starts + np.arange(total)]


def _entry_cost(cd: CompiledDomain, lam: float, rho: float, entry: tuple | None) -> np.ndarray:
    """(C, S, B) score of entering class c into state s from predecessor slot b: the switch
    and irregular penalties, plus the duration model's per-class entry score when given."""
    cost = -lam - rho * cd.cost
    if entry is not None:
        cost = cost + np.asarray(entry)[:, None, None]
    return cost


def _abstraction(
    cd: CompiledDomain,
    lam: float,
    rho: float,
    entry=None,
    by_goal: bool = False,
    cap: int = ABSTRACT_STATES,
):
    """A coarser domain for the compiled pass's bound: domain states that agree on all but the
    object classes with the fewest states are merged (fewest first, until at most ``cap``
    remain). With ``by_goal`` (a goal prior is on), states that miss the goal by different
    numbers of instances are never merged, so the bound knows each end score exactly (up to
    ``cap`` times the number of distinct counts). Abstract moves are the images of the real
    ones, each with the highest real entry score (-lam - rho * irregular) that maps onto it,
    so the abstract model scores every real path at least as high. Returns alpha (S,), n, and
    the moves by source x (CSR ptr; class, destination, entry score)."""
    key = ("abstract", lam, rho, entry, by_goal, cap)
    cache = cd.__dict__.setdefault("_decoder_tables", {})
    if key not in cache:
        sizes = [len({st[i] for st in cd.states}) for i in range(len(cd.classes))]
        keep = list(range(len(cd.classes)))
        n = len(cd.states)
        for i in sorted(keep, key=lambda i: sizes[i]):
            if n <= cap:
                break
            keep.remove(i)
            n = len({tuple(st[k] for k in keep) for st in cd.states})
        split = missing_per_state(cd).tolist() if by_goal else [0.0] * len(cd.states)
        index: dict[tuple, int] = {}
        alpha = np.array(
            [
                index.setdefault((*(st[k] for k in keep), m), len(index))
                for st, m in zip(cd.states, split, strict=True)
            ],
            dtype=np.int64,
        )
        pred = cd.pred
        S, C = pred.shape[1], pred.shape[0]
        cost = _entry_cost(cd, lam, rho, entry)
        c_idx, dst, b = np.nonzero(pred[1:] < S)
        src = pred[1:][c_idx, dst, b]
        best: dict[tuple[int, int, int], float] = {}
        for x, c, y, v in zip(
            alpha[src].tolist(),
            c_idx.tolist(),
            alpha[dst].tolist(),
            cost[1:][c_idx, dst, b].tolist(),
            strict=True,
        ):
            k = (x * (C - 1) + c, y)
            if k not in best or v > best[k]:
                best[k] = v
        items = sorted(best.items())  # by source x, then class, then destination
        keys = np.array([k[0] for k, _ in items], dtype=np.int64)
        ptr = np.searchsorted(keys // (C - 1), np.arange(len(index) + 1))
        cache[key] = (
            alpha,
            len(index),
            ptr.astype(np.int64),
            (keys % (C - 1) + 1).astype(np.int64),
            np.array([k[1] for k, _ in items], dtype=np.int64),
            np.array([v for _, v in items], dtype=np.float64),
        )
    return cache[key]


def _push_tables(cd: CompiledDomain, lam: float, rho: float, entry=None):
    """The transitions by source: for source state s and class c >= 1 (key s*(C-1) + c-1, CSR
    ptr) the destinations, their predecessor slot b and the entry cost. Cached like _tables."""
    key = ("push", lam, rho, entry)
    cache = cd.__dict__.setdefault("_decoder_tables", {})
    if key not in cache:
        pred = cd.pred
        S, C = pred.shape[1], pred.shape[0]
        cost = _entry_cost(cd, lam, rho, entry)
        c_idx, dst, b = np.nonzero(pred[1:] < S)
        src = pred[1:][c_idx, dst, b]
        keys = src * (C - 1) + c_idx
        order = np.argsort(keys, kind="stable")
        ptr = np.searchsorted(keys[order], np.arange(S * (C - 1) + 1))
        cache[key] = (
            ptr.astype(np.int64),
            dst[order].astype(np.int64),
            b[order].astype(np.int64),
            cost[1:][c_idx, dst, b][order],
        )
    return cache[key]


def _tables(cd: CompiledDomain, lam: float, rho: float, entry=None):
    """Per destination state s and class c >= 1 (arrays (S, C-1, B), B = most predecessors):
    gather indices of the predecessors into the flat (S+1, C) entry-source array (padding row
    S), entry costs and predecessor states; and the successor lists of every state over all
    classes (CSR: ptr, idx). Cached on the compiled domain per (lam, rho)."""
    key = ("pull", lam, rho, entry)
    cache = cd.__dict__.setdefault("_decoder_tables", {})
    if key not in cache:
        pred = cd.pred
        S, C = pred.shape[1], pred.shape[0]
        gidx = pred * C + np.arange(C)[:, None, None]  # (C, S, B)
        cost = _entry_cost(cd, lam, rho, entry)
        perm = (1, 0, 2)
        gidxT = np.ascontiguousarray(np.transpose(gidx[1:], perm))
        costT = np.ascontiguousarray(np.transpose(cost[1:], perm))
        pred1 = np.ascontiguousarray(np.transpose(pred[1:], perm))
        c_idx, dst, b = np.nonzero(pred < S)
        src = pred[c_idx, dst, b]
        pairs = np.unique(np.stack([src, dst], axis=1), axis=0)
        succ_ptr = np.searchsorted(pairs[:, 0], np.arange(S + 1))
        cache[key] = (gidxT, costT, pred1, succ_ptr, pairs[:, 1].copy())
    return cache[key]


def _w(V: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """W[s, c] = max over (a != c, phase) of V[s, a, phase], and its argmax as a*2+phase."""
    S, A, _ = V.shape
    ph = (V[:, :, 1] > V[:, :, 0]).astype(np.int64)  # (S, A)
    Va = np.maximum(V[:, :, 0], V[:, :, 1])
    rows = np.arange(S)
    b1 = np.argmax(Va, axis=1)
    v1 = Va[rows, b1]
    masked = Va.copy()
    masked[rows, b1] = NEG
    b2 = np.argmax(masked, axis=1)
    v2 = masked[rows, b2]
    is_b1 = b1[:, None] == np.arange(A)[None, :]
    W = np.where(is_b1, v2[:, None], v1[:, None])
    best_a = np.where(is_b1, b2[:, None], b1[:, None])
    arg = (best_a * 2 + ph[rows[:, None], best_a]).astype(np.int32)
    return W, arg


def _backtrack(runs, cd, tr: _Trace, mark_inferred: bool = False) -> Decoded:
    """Steps (one per entry, extended by its stays and continuations) from a trace's pieces.
    With ``mark_inferred``, a step none of whose runs has its class as the most probable one
    (the grammar or the goal put it there, not the evidence) is marked inferred."""
    pieces = []  # (first run, last run, class, kind, pre)
    for first, last, a, kind, k, s in tr.pieces.tolist():
        pre = int(cd.pre[a, s, k]) if kind == 2 else -1
        pieces.append((first, last, a, ("stay", "cont", "entry")[kind], pre))
    s0, score, labels = tr.s0, tr.score, tr.labels
    steps: list[Step] = []
    mass: list[float] = []
    n_list, starts, ends = runs.n.tolist(), runs.starts.tolist(), runs.ends.tolist()
    seen = np.argmax(runs.meanp, axis=1) if mark_inferred else None
    for first, last, c, kind, pre in pieces:
        n = n_list[first : last + 1]
        if last - first < 7:
            # np.sum of fewer than 8 values adds them in order from 0: same float, less
            # overhead (pieces are 1..max_entry_runs runs)
            p = 0.0
            for r, nr in enumerate(n, start=first):
                p += float(runs.meanp[r, c]) * nr
        else:
            p = float(np.sum(runs.meanp[first : last + 1, c] * runs.n[first : last + 1]))
        if kind == "entry":
            steps.append(Step(cls=int(c), start=int(starts[first]), end=int(ends[last]), pre=pre))
            mass.append(float(sum(n)))
            steps[-1].confidence = p
            steps[-1].inferred = mark_inferred
        else:
            steps[-1].end = int(ends[last])
            steps[-1].confidence += p
            mass[-1] += float(sum(n))
        if seen is not None and bool(np.any(seen[first : last + 1] == c)):
            steps[-1].inferred = False
    for step, m in zip(steps, mass, strict=False):
        step.confidence = step.confidence / m if m else None
    initial = {}
    for pos, cls in enumerate(cd.classes):
        names = [st.label for st in cd.domain.objects[cls].states]
        initial[cls] = [names[v] for v in cd.states[s0][pos]]
    return Decoded(steps, initial, score, labels)


def announce_compilation(say) -> None:
    """Call ``say`` with a note when this run will compile the decoder's kernels (numba, the
    ``fast`` extra): the first run on a machine pauses ~10 s for it; later runs load them from
    numba's cache (beside the module, or where ``NUMBA_CACHE_DIR`` or numba's fallback puts
    it: numba's own locator says where)."""
    if not (USE_KERNEL and kernel.numba is not None):
        return
    for dispatcher in (kernel.forward, kernel.backward):
        if not _kernel_index(dispatcher).is_file():
            say("compiling the decoder's kernels once (about 10 s); later runs load them cached")
            return


def _kernel_index(dispatcher) -> Path:
    """The index file numba's cache keeps for ``dispatcher``'s compiled versions."""
    cache_file = getattr(getattr(dispatcher, "_cache", None), "_cache_file", None)
    index = getattr(cache_file, "_index_path", None)
    if index is not None:
        return Path(index)
    func = dispatcher.py_func  # a numba without that locator: its default place
    version = f"py{sys.version_info.major}{sys.version_info.minor}"
    name = f"viterbi_kernel.{func.__name__}-{func.__code__.co_firstlineno}.{version}.nbi"
    return Path(kernel.__file__).parent / "__pycache__" / name
