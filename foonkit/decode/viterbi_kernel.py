"""The decoder's passes as compiled loops (numba), when numba is installed.

* ``backward``: the bound G[j, phase, x, a] over the abstract domain (see ``viterbi``);
* ``forward``: the pruned Viterbi recursion over live rows, then ``_walk`` (back-tracking);
  it returns (labels per run, pieces, start state, score, best cut optimistic score).

Same recursion, same arithmetic (every score is formed by the same float operations in the
same order as ``viterbi._forward_numpy`` and the dense reference) and the same tie-breaking
(stay before continuation before entry, the shortest first piece, the first predecessor slot,
the first (a, phase)), so both give identical paths; tests/decode/test_build_viterbi_exact.py
checks it. The loops touch only live rows: a boundary costs O(live rows * C + pushed
entries) with no per-call overhead, which the numpy version (~40 array calls per boundary)
cannot avoid. Compiled functions are cached in ``__pycache__`` (first run ~10 s).
"""

from __future__ import annotations

import numpy as np

try:
    import numba
except ImportError:  # optional: viterbi falls back to the numpy recursion
    numba = None

NEG = -1e18
MODE_DELTA, MODE_FLOOR, MODE_BEAM = 0, 1, 2


def _forward(
    E,
    cumE,
    cumN,
    dmin,
    G,
    alpha,
    lam,
    M,
    pred1,
    costT,
    push_ptr,
    push_dst,
    push_b,
    push_cost,
    V0rows,
    V0vals,
    mode,
    param,
    final,
):
    K, C = E.shape
    S = pred1.shape[0]
    A = C
    V = np.full((S, A, 2), NEG)
    for r in range(V0rows.shape[0]):
        V[V0rows[r], 0, 1] = V0vals[r]
    sub = np.full((S + 1, C), NEG)
    subL = np.zeros((S, C), dtype=np.int16)
    ent = np.full((S, C), NEG)  # best entry per (destination, class), pushed from sources
    entk = np.full((S, C), -1, dtype=np.int64)  # its predecessor slot b (-1: none)
    mark = np.zeros(S, dtype=np.bool_)
    smark = np.zeros(S, dtype=np.bool_)
    rows_l = [V0rows.copy()]
    W0, Wa0 = _w(V, V0rows)
    W_l = [W0]
    Wa_l = [Wa0]
    act_l = []
    L_l = []
    src_l = []
    k_l = []
    bg_l = []
    pruned_max = NEG
    push_cut = param if mode == MODE_FLOOR else NEG  # delta mode: the previous boundary's cut
    dbuf = np.empty(S, dtype=np.int64)
    ubuf = np.empty(S, dtype=np.int64)
    for j in range(K):
        # entry sources over the last M boundaries: best first-piece length per (s, c)
        nu = 0
        for L in range(1, min(M, j + 1) + 1):
            i = j + 1 - L
            Ri = rows_l[i]
            Wi = W_l[i]
            n_i = cumN[j + 1] - cumN[i]
            for p in range(Ri.shape[0]):
                s = Ri[p]
                for c in range(C):
                    if n_i >= dmin[c]:
                        seg = cumE[j + 1, c] - cumE[i, c]
                    else:
                        seg = NEG
                    cand = Wi[p, c] + seg
                    if cand > sub[s, c]:
                        sub[s, c] = cand
                        subL[s, c] = L
                if not smark[s]:
                    smark[s] = True
                    ubuf[nu] = s
                    nu += 1
        # push every live source's entry to its successors; first slot b wins ties (as a
        # pull over the predecessor list in slot order would)
        nd = 0
        for u in range(nu):
            s = ubuf[u]
            smark[s] = False
            for c in range(1, C):
                sv = sub[s, c]
                if sv <= NEG / 2:
                    continue
                base = s * (C - 1) + c - 1
                for q in range(push_ptr[base], push_ptr[base + 1]):
                    t = push_dst[q]
                    b = push_b[q]
                    v = sv + push_cost[q]
                    if mode != MODE_BEAM:
                        # an entry that the cut would remove anyway is not pushed (an entry
                        # replaces stay/continuation only when strictly better, so dropping
                        # a losing one changes nothing)
                        fe = v + G[j + 1, 0, alpha[t], c]
                        if fe < push_cut:
                            if fe > pruned_max:
                                pruned_max = fe
                            continue
                    if v > ent[t, c] or (v == ent[t, c] and b < entk[t, c]) or entk[t, c] < 0:
                        ent[t, c] = v
                        entk[t, c] = b
                    if not mark[t]:
                        mark[t] = True
                        dbuf[nd] = t
                        nd += 1
        Rj = rows_l[j]
        for p in range(Rj.shape[0]):
            t = Rj[p]
            if not mark[t]:
                mark[t] = True
                dbuf[nd] = t
                nd += 1
        D = np.sort(dbuf[:nd])
        for p in range(nd):
            mark[D[p]] = False
        Vn = np.empty((nd, A, 2))
        kind = np.zeros((nd, C - 1), dtype=np.int8)
        bL = np.zeros((nd, C - 1), dtype=np.int16)
        bS = np.zeros((nd, C - 1), dtype=np.int32)
        bK = np.zeros((nd, C - 1), dtype=np.int16)
        bbg = np.zeros((nd, A), dtype=np.bool_)
        for p in range(nd):
            s = D[p]
            Vn[p, 0, 0] = NEG
            for c in range(1, C):
                stay = V[s, c, 0] + E[j, c]
                cont = V[s, c, 1] + E[j, c] - lam
                best = stay
                kd = 0
                if cont > stay:
                    best = cont
                    kd = 1
                kb = entk[s, c]
                if kb >= 0:
                    entry = ent[s, c]
                    ent[s, c] = NEG
                    entk[s, c] = -1
                    if entry > best:
                        best = entry
                        kd = 2
                        src = pred1[s, c - 1, kb]
                        bS[p, c - 1] = src
                        bL[p, c - 1] = subL[src, c]
                        bK[p, c - 1] = kb
                kind[p, c - 1] = kd
                Vn[p, c, 0] = best
            for a in range(A):
                stay_bg = V[s, a, 1] + E[j, 0]
                from_act = V[s, a, 0] + E[j, 0] - lam
                if from_act > stay_bg:
                    Vn[p, a, 1] = from_act
                    bbg[p, a] = True
                else:
                    Vn[p, a, 1] = stay_bg
        # reset the entry sources
        for L in range(1, min(M, j + 1) + 1):
            Ri = rows_l[j + 1 - L]
            for p in range(Ri.shape[0]):
                for c in range(C):
                    sub[Ri[p], c] = NEG
        # pruning: optimistic score f = V + bound[j+1, label] (label a in a unit, 0 after it)
        live = np.zeros(nd, dtype=np.bool_)
        if mode == MODE_BEAM:
            rbest = np.empty(nd)
            top = NEG
            for p in range(nd):
                m = Vn[p, 0, 0]
                for a in range(A):
                    for ph in range(2):
                        if Vn[p, a, ph] > m:
                            m = Vn[p, a, ph]
                rbest[p] = m
                if m > top:
                    top = m
            cut = max(NEG / 2, top - param)
            for p in range(nd):
                if rbest[p] > cut:
                    live[p] = True
                else:
                    for a in range(A):
                        Vn[p, a, 0] = NEG
                        Vn[p, a, 1] = NEG
        else:
            if mode == MODE_FLOOR:
                cut = param
            else:
                fmax = NEG
                for p in range(nd):
                    for a in range(A):
                        for ph in range(2):
                            v = Vn[p, a, ph]
                            if v > NEG / 2:
                                f = v + G[j + 1, ph, alpha[D[p]], a]
                                if f > fmax:
                                    fmax = f
                cut = fmax - param
                push_cut = cut
            for p in range(nd):
                for a in range(A):
                    for ph in range(2):
                        v = Vn[p, a, ph]
                        if v > NEG / 2:
                            f = v + G[j + 1, ph, alpha[D[p]], a]
                            if f >= cut:
                                live[p] = True
                                continue
                            if f > pruned_max:
                                pruned_max = f
                        Vn[p, a, ph] = NEG
        nl = 0
        for p in range(nd):
            if live[p]:
                nl += 1
        keep = np.flatnonzero(live)
        R = D[keep]
        for p in range(Rj.shape[0]):
            t = Rj[p]
            for a in range(A):
                V[t, a, 0] = NEG
                V[t, a, 1] = NEG
        for q in range(nl):
            V[R[q]] = Vn[keep[q]]
        rows_l.append(R)
        act_l.append(kind[keep])
        L_l.append(bL[keep])
        src_l.append(bS[keep])
        k_l.append(bK[keep])
        bg_l.append(bbg[keep])
        Wn, Wan = _w(V, R)
        W_l.append(Wn)
        Wa_l.append(Wan)
    RK = rows_l[K]
    Vfin = np.empty((RK.shape[0], A, 2))
    for q in range(RK.shape[0]):
        Vfin[q] = V[RK[q]] + final[RK[q]]  # the goal prior's end score (0.0 when off)
    labels, pieces, s0, score = _walk(rows_l, Wa_l, act_l, L_l, src_l, k_l, bg_l, Vfin)
    return labels, pieces, s0, score, pruned_max


def _walk(rows_l, Wa_l, act_l, L_l, src_l, k_l, bg_l, Vfin):
    """Back-track from the best final node: the class per run, the pieces (first run, last
    run, class, kind 0 stay / 1 continuation / 2 entry, predecessor slot, state after) in run
    order, the start state and the score. Runs as Python too (the numpy pass uses it so)."""
    K = len(rows_l) - 1
    A = Vfin.shape[1]
    flat_v = Vfin.reshape(-1)
    best = np.argmax(flat_v)  # the first best, in (row, a, phase) order
    score = flat_v[best]
    r = best // (A * 2)
    a = (best // 2) % A
    ph = best % 2
    s = rows_l[K][r]
    labels = np.zeros(K, dtype=np.int64)
    pieces = np.zeros((K, 6), dtype=np.int64)
    n = 0
    j = K
    while j > 0:
        p = np.searchsorted(rows_l[j], s)
        if ph == 1:
            labels[j - 1] = 0
            if bg_l[j - 1][p, a]:
                ph = 0
            j -= 1
            continue
        kind = act_l[j - 1][p, a - 1]
        if kind == 0 or kind == 1:
            labels[j - 1] = a
            pieces[n, 0] = j - 1
            pieces[n, 1] = j - 1
            pieces[n, 2] = a
            pieces[n, 3] = kind
            n += 1
            if kind == 1:
                ph = 1
            j -= 1
        else:
            L = L_l[j - 1][p, a - 1]
            src = src_l[j - 1][p, a - 1]
            for q in range(j - L, j):
                labels[q] = a
            pieces[n, 0] = j - L
            pieces[n, 1] = j - 1
            pieces[n, 2] = a
            pieces[n, 3] = 2
            pieces[n, 4] = k_l[j - 1][p, a - 1]
            pieces[n, 5] = s
            n += 1
            i = j - L
            flat = Wa_l[i][np.searchsorted(rows_l[i], src), a]
            s, a, ph = src, flat // 2, flat % 2
            j = i
    return labels, pieces[:n][::-1].copy(), s, score


walk_py = _walk


def _w(V, rows):
    """W[r, c] = max over (a != c, phase) of V[rows[r], a, phase]; argmax as a*2+phase (first
    a; phase 0 on ties) -- the loops of ``viterbi._w``."""
    n = rows.shape[0]
    A = V.shape[1]
    W = np.empty((n, A))
    Wa = np.empty((n, A), dtype=np.int32)
    Va = np.empty(A)
    ph = np.empty(A, dtype=np.int64)
    for r in range(n):
        s = rows[r]
        for a in range(A):
            v0 = V[s, a, 0]
            v1 = V[s, a, 1]
            ph[a] = 1 if v1 > v0 else 0
            Va[a] = v1 if v1 > v0 else v0
        b1 = 0
        for a in range(1, A):
            if Va[a] > Va[b1]:
                b1 = a
        v1b = Va[b1]
        # np.argmax of the masked copy (Va[b1] = NEG): first index of the maximum
        b2 = 0
        m2 = NEG if b1 == 0 else Va[0]
        for a in range(1, A):
            v = NEG if a == b1 else Va[a]
            if v > m2:
                m2 = v
                b2 = a
        for c in range(A):
            if c == b1:
                W[r, c] = m2
                Wa[r, c] = b2 * 2 + ph[b2]
            else:
                W[r, c] = v1b
                Wa[r, c] = b1 * 2 + ph[b1]
    return W, Wa


if numba is not None:
    _w = numba.njit(cache=True)(_w)
    _walk = numba.njit(cache=True)(_walk)
    forward = numba.njit(cache=True)(_forward)
else:
    forward = None


def _backward(E, lam, n_abs, ab_ptr, ab_cls, ab_dst, ab_cost, final_abs):
    """An upper bound on the best score of runs j.. from a hidden state (domain state
    abstracted to x, last unit a, phase): G[j, phase, x, a], by the exact recursion of the model
    without the minimum-duration limits over an abstract domain (see ``viterbi._abstraction``):
    every real move maps to an abstract move that scores at least as much. ``final_abs[x]`` is
    the best end score (goal prior) of the real states x stands for."""
    K, C = E.shape
    A = C
    G = np.empty((K + 1, 2, n_abs, A))
    for x in range(n_abs):
        for a in range(A):
            G[K, 0, x, a] = final_abs[x]
            G[K, 1, x, a] = final_abs[x]
    G[K, 0, :, 0] = NEG
    Y = np.empty(C)
    for j in range(K - 1, -1, -1):
        e = E[j]
        e0 = e[0]
        G0 = G[j + 1, 0]  # boundary j+1, phase 0 (in the unit) / 1 (after it)
        G1 = G[j + 1, 1]
        for x in range(n_abs):
            # best entry into each class c >= 1 from x at run j; ent[a] excludes c = a
            for c in range(C):
                Y[c] = NEG
            for q in range(ab_ptr[x], ab_ptr[x + 1]):
                c = ab_cls[q]
                Y[c] = max(Y[c], ab_cost[q] + G0[ab_dst[q], c])
            b1 = 1
            for c in range(1, C):
                Y[c] = e[c] + Y[c]
                if Y[c] > Y[b1]:
                    b1 = c
            y1 = Y[b1]
            y2 = NEG
            for c in range(1, C):
                if c != b1 and Y[c] > y2:
                    y2 = Y[c]
            g0 = G0[x]
            g1 = G1[x]
            n0 = G[j, 0, x]
            n1 = G[j, 1, x]
            for a in range(A):
                ent = y2 if a == b1 else y1
                n0[a] = max(max(e[a] + g0[a], e0 - lam + g1[a]), ent)
                n1[a] = max(max(e0 + g1[a], e[a] - lam + g0[a]), ent)
            n0[0] = NEG
            n1[0] = max(e0 + g1[0], y1)  # a = 0: no unit yet, any class may start
    return G


if numba is not None:
    backward = numba.njit(cache=True)(_backward)
else:
    backward = None
