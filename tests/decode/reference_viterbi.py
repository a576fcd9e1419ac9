"""Reference decoder for the exactness tests: the straightforward dense Viterbi that
``foonkit.decode.viterbi`` replaced (every hidden state at every boundary, no bound pruning),
kept verbatim as the oracle; tests/decode/test_build_viterbi_exact.py checks that the optimised
decoder returns the same path, score and steps on random cases.

Original module documentation:

Grammar-constrained decoding of action scores (``foonkit build --decode viterbi``).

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
non-default one: a table top may already lie upside down when the video starts). Viterbi is
exact for this model; each boundary is a handful of numpy array
operations over all hidden states at once, so a video costs O(K * (S*C*M + S*C*B)) for K runs,
S domain states, C classes, M = max_entry_runs and B the most predecessors of a state.

Every path the decoder can return is legal in the domain, and the assembler follows its
pre-state choices, so every decoded plan validates against its domain.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from foonkit.decode.assemble import Step
from foonkit.decode.compiled import CompiledDomain
from foonkit.decode.track import Runs

NEG = -1e18


@dataclass(frozen=True)
class DecodeParams:
    switch_penalty: float = 3.0  #: nats per segment boundary
    irregular_penalty: float = 100.0  #: nats per irregular (non-canonical) step
    emission_weight: float = 1.0  #: multiplies the summed log-probabilities
    max_entry_runs: int = 4  #: runs a new unit's first piece may span
    min_frames_scale: float = 1.0  #: multiplies every action's min_frames
    initial_penalty: float = 0.0  #: nats per non-default initial state
    beam: float | None = None  #: prune states this many nats behind the best (None = exact)


@dataclass
class Decoded:
    steps: list[Step]
    initial: dict[str, list[str]]
    score: float
    labels: np.ndarray  #: (K,) decoded class per run


def decode(
    runs: Runs, cd: CompiledDomain, params: DecodeParams = DecodeParams(), priors=None
) -> Decoded:
    """(Added for the priors' exactness test: ``priors`` (E, dmin, entry, final) replaces the
    run scores, the minimum first-piece lengths, adds ``entry[c]`` to every entry into class c
    and ``final[s]`` to every end state; None = the original decoder.)"""
    K = len(runs.n)
    S = len(cd.states)
    C = cd.n_label_classes
    A = C  # a = 0: no unit yet; a = c >= 1: last unit's class
    lam, rho, M = params.switch_penalty, params.irregular_penalty, params.max_entry_runs
    E = params.emission_weight * runs.logp
    dmin = np.maximum(1, np.round(cd.min_frames() * params.min_frames_scale)).astype(np.int64)
    entry_scores, final = None, None
    if priors is not None:
        E, dmin, entry_scores, final = priors
    cumE = np.vstack([np.zeros((1, C)), np.cumsum(E, axis=0)])
    cumN = np.concatenate(([0], np.cumsum(runs.n)))

    V = np.full((S, A, 2), NEG)
    for s0, irr in cd.initial:
        V[s0, 0, 1] = max(V[s0, 0, 1], -params.initial_penalty * irr)
    Wv = np.full((K + 1, S, C), NEG)
    Wa = np.zeros((K + 1, S, C), dtype=np.int32)
    Wv[0], Wa[0] = _w(V)
    bp_act = np.zeros((K + 1, S, C - 1), dtype=np.int8)  # 0 stay, 1 continuation, 2 entry
    bp_L = np.zeros((K + 1, S, C - 1), dtype=np.int16)
    bp_src = np.zeros((K + 1, S, C - 1), dtype=np.int32)
    bp_k = np.zeros((K + 1, S, C - 1), dtype=np.int16)
    bp_bg = np.zeros((K + 1, S, A), dtype=np.int8)  # 0 stay, 1 from the unit
    cls_idx = np.arange(1, C)
    gidx, costT, pred1, reach = _tables(cd, lam, rho, entry_scores)
    active = [np.unique([s0 for s0, _ in cd.initial])]
    all_states = np.arange(S)
    padded = np.full(S * C + C, NEG)  # best entry source scores (S, C) flattened + a padding row
    padded_view = padded[: S * C].reshape(S, C)
    beam = params.beam
    for j in range(K):
        e = E[j]
        # rows that can be live after this run: live ones, and successors of recent live ones
        live_mask = np.zeros(S, dtype=bool)
        for idx in active[max(0, j + 1 - M) : j + 1]:
            live_mask[idx] = True
        recent = np.flatnonzero(live_mask)
        if len(recent) * 8 > S:  # most states live: work on all rows (views, no copies)
            R, sel = all_states, slice(None)
        else:
            R = np.union1d(np.flatnonzero(reach[recent].any(axis=0)), active[j])
            sel = R
        Vr = V[sel]
        stay = Vr[:, 1:, 0] + e[1:]
        cont = Vr[:, 1:, 1] + e[1:] - lam
        act = np.maximum(stay, cont)
        kind = (cont > stay).astype(np.int8)
        srcL = np.zeros(act.shape, dtype=np.int16)
        srcS = np.zeros(act.shape, dtype=np.int32)
        srcK = np.zeros(act.shape, dtype=np.int16)
        # entries: a new unit whose first piece is runs [j+1-L, j+1), L = 1..M
        rsel = slice(None) if sel is not R or len(recent) == S else recent
        if rsel is recent:
            sub = np.full((len(recent), C), NEG)
        else:
            sub = padded_view
            sub.fill(NEG)
        subL = np.zeros(sub.shape, dtype=np.int16)
        for L in range(1, min(M, j + 1) + 1):
            i = j + 1 - L
            ok = (cumN[j + 1] - cumN[i]) >= dmin
            seg = np.where(ok, cumE[j + 1] - cumE[i], NEG)
            cand = Wv[i][rsel] + seg
            better = cand > sub
            np.maximum(sub, cand, out=sub)
            subL[better] = L
        if rsel is recent:
            bestL = np.zeros((S, C), dtype=np.int16)
            padded_view.fill(NEG)
            padded_view[recent], bestL[recent] = sub, subL
        else:
            bestL = subL
        vals = padded[gidx[:, :, sel]] + costT[:, :, sel]  # (B, C, |R|)
        entry = vals[0]
        k = np.zeros(entry.shape, dtype=np.int64)
        for b in range(1, vals.shape[0]):
            up = vals[b] > entry
            entry = np.where(up, vals[b], entry)
            k[up] = b
        entry_cs = entry[1:].T  # (|R|, C-1)
        better = entry_cs > act
        if better.any():
            act = np.where(better, entry_cs, act)
            kind = np.where(better, 2, kind).astype(np.int8)
            kk = k[1:].T
            src = pred1[R[:, None], cls_idx[None, :] - 1, kk]
            srcS = np.where(better, src, 0)
            Lsrc = bestL[np.minimum(src, S - 1), cls_idx[None, :]]
            srcL = np.where(better, Lsrc, 0).astype(np.int16)
            srcK = np.where(better, kk, 0).astype(np.int16)
        stay_bg = Vr[:, :, 1] + e[0]
        from_act = Vr[:, :, 0] + e[0] - lam
        bg = np.maximum(stay_bg, from_act)
        Vn = np.empty((len(R), A, 2))
        Vn[:, 0, 0] = NEG
        Vn[:, 1:, 0] = act
        Vn[:, :, 1] = bg
        best = Vn.reshape(len(R), -1).max(axis=1)
        floor = NEG / 2 if beam is None else max(NEG / 2, best.max() - beam)
        live = best > floor
        Vn[~live] = NEG
        V = np.full((S, A, 2), NEG)
        V[sel] = Vn
        active.append(R[live])
        bp_bg[j + 1][sel] = from_act > stay_bg
        bp_act[j + 1][sel], bp_L[j + 1][sel], bp_src[j + 1][sel], bp_k[j + 1][sel] = (
            kind,
            srcL,
            srcS,
            srcK,
        )
        Wv[j + 1][sel], Wa[j + 1][sel] = _w(Vn)
    if final is not None:
        V = V + final[:, None, None]
    return _backtrack(runs, cd, V, Wa, bp_act, bp_L, bp_src, bp_k, bp_bg)


def _tables(cd: CompiledDomain, lam: float, rho: float, entry=None):
    """Gather indices (B, C, S) into a flat (S+1, C) array, entry costs (B, C, S), sources
    (S, C-1, B) and the reachability matrix reach[s, s'] (s' follows s by some class)."""
    key = (lam, rho, entry)
    cache = cd.__dict__.setdefault("_reference_tables", {})
    if key not in cache:
        pred = cd.pred
        S, C = pred.shape[1], pred.shape[0]
        gidx = np.ascontiguousarray(np.transpose(pred * C + np.arange(C)[:, None, None], (2, 0, 1)))
        cost = -lam - rho * cd.cost
        if entry is not None:
            cost = cost + np.asarray(entry)[:, None, None]
        costT = np.ascontiguousarray(np.transpose(cost, (2, 0, 1)))
        pred1 = np.transpose(pred[1:], (1, 0, 2))
        reach = np.eye(S, dtype=bool)
        c_idx, dst, b = np.nonzero(pred < S)
        reach[pred[c_idx, dst, b], dst] = True
        cache[key] = (gidx, costT, pred1, reach)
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


def _backtrack(runs, cd, V, Wa, bp_act, bp_L, bp_src, bp_k, bp_bg) -> Decoded:
    K = len(runs.n)
    S, A, _ = V.shape
    s, a, ph = np.unravel_index(int(np.argmax(V)), V.shape)
    score = float(V[s, a, ph])
    labels = np.zeros(K, dtype=np.int64)
    pieces = []  # (first run, last run, class, kind, pre)
    j = K
    while j > 0:
        if ph == 1:
            labels[j - 1] = 0
            if bp_bg[j, s, a]:
                ph = 0
            j -= 1
            continue
        kind = bp_act[j, s, a - 1]
        if kind == 0:
            labels[j - 1] = a
            pieces.append((j - 1, j - 1, a, "stay", -1))
            j -= 1
        elif kind == 1:
            labels[j - 1] = a
            pieces.append((j - 1, j - 1, a, "cont", -1))
            ph = 1
            j -= 1
        else:
            L = int(bp_L[j, s, a - 1])
            src = int(bp_src[j, s, a - 1])
            k = int(bp_k[j, s, a - 1])
            pre = int(cd.pre[a, s, k])
            labels[j - L : j] = a
            pieces.append((j - L, j - 1, a, "entry", pre))
            i = j - L
            flat = int(Wa[i, src, a])
            s, a, ph = src, flat // 2, flat % 2
            j = i
    s0 = s
    pieces.reverse()
    steps: list[Step] = []
    mass: list[float] = []
    for first, last, c, kind, pre in pieces:
        n = runs.n[first : last + 1]
        p = float(np.sum(runs.meanp[first : last + 1, c] * n))
        if kind == "entry":
            steps.append(
                Step(cls=int(c), start=int(runs.starts[first]), end=int(runs.ends[last]), pre=pre)
            )
            mass.append(float(np.sum(n)))
            steps[-1].confidence = p
        else:
            steps[-1].end = int(runs.ends[last])
            steps[-1].confidence += p
            mass[-1] += float(np.sum(n))
    for step, m in zip(steps, mass, strict=False):
        step.confidence = step.confidence / m if m else None
    initial = {}
    for pos, cls in enumerate(cd.classes):
        names = [st.label for st in cd.domain.objects[cls].states]
        initial[cls] = [names[v] for v in cd.states[s0][pos]]
    return Decoded(steps, initial, score, labels)
