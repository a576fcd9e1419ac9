"""A domain compiled for building: label classes, and the decoder's state space and transitions.

Label classes: index 0 is background (the domain's ``background`` labels, e.g. NA and other);
1..C-1 are the domain's mapped dataset labels in file order. A *domain state* is, per object
class, the multiset of its instances' states (instances of one class are interchangeable until
the tracker names them), stored as a sorted tuple of state indices. The reachable states and,
for every label class, the transitions ``state -> state'`` with their cost are enumerated once
and cached.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache
from itertools import product

import numpy as np

from ..errors import InputError
from ..schema.domain import Domain, effect_map, state_labels


@dataclass(frozen=True)
class LabelClass:
    label: str  #: dataset label ("pick up leg")
    action: str  #: domain action ("pick_up")
    roles: tuple[tuple[str, str], ...]  #: (role, object class)
    min_frames: int


@dataclass
class CompiledDomain:
    domain: Domain
    classes: list[str]  #: object classes, file order
    labels: list[LabelClass]  #: index 1.. (index 0 = background)
    label_index: dict[str, int]  #: dataset label -> class index (background -> 0)
    foreign: set[str]
    states: list[tuple] = field(default_factory=list)
    state_index: dict[tuple, int] = field(default_factory=dict)
    initial: list[tuple[int, float]] = field(
        default_factory=list
    )  #: (state index, irregular count)
    # per label class c >= 1: padded predecessor arrays over destination states
    pred: np.ndarray | None = None  #: (C, S, Kmax) source state index (S = padding)
    cost: np.ndarray | None = None  #: (C, S, Kmax) number of irregular steps
    pre: np.ndarray | None = None  #: (C, S, Kmax) pre-state index of the changed multi role

    @property
    def n_label_classes(self) -> int:
        return len(self.labels) + 1

    def class_of(self, label: str, where: str = "") -> int | None:
        """Label class index; None for foreign labels; InputError for unknown labels."""
        if label in self.label_index:
            return self.label_index[label]
        if label in self.foreign:
            return None
        known = sorted(self.label_index)
        raise InputError(
            f"label {label!r} is not known to domain {self.domain.name!r}; "
            f"its labels: {', '.join(repr(k) for k in known)}",
            where=where or None,
        )

    def min_frames(self) -> np.ndarray:
        return np.array([1] + [lc.min_frames for lc in self.labels], dtype=np.int64)


def compile_domain(domain: Domain) -> CompiledDomain:
    return _compile(domain.model_dump_json())


@lru_cache(maxsize=16)
def _compile(domain_json: str) -> CompiledDomain:
    domain = Domain.model_validate_json(domain_json)
    labels = []
    label_index = {b: 0 for b in domain.background}
    for label, mapping in domain.labels.items():
        schema = domain.actions[mapping.action]
        roles = tuple((role, mapping.roles[role]) for role in schema.roles)
        labels.append(
            LabelClass(label, mapping.action, roles, schema.min_frames or domain.min_frames)
        )
        label_index[label] = len(labels)
    cd = CompiledDomain(domain, list(domain.objects), labels, label_index, set(domain.foreign))
    _enumerate(cd)
    return cd


def _apply(cd: CompiledDomain, state: tuple, lc: LabelClass):
    """All (new state, irregular count, pre-state index of the multi-instance changed role)."""
    domain = cd.domain
    schema = domain.actions[lc.action]
    options = []  # per changed role: list of (class pos, old idx, new idx, irregular)
    for role, cls in lc.roles:
        pos = cd.classes.index(cls)
        names = state_labels(domain, cls)
        present = set(state[pos])
        emap = effect_map(schema, role, cls)
        if emap is None:
            allowed = schema.requires.get(role)
            if allowed is not None and not any(names[v] in allowed for v in present):
                return []
            continue
        usable = [pre for pre in emap if pre in names]
        handling = all(emap[pre] == pre for pre in usable)  # moves it, changes no state
        choices = []
        for pre in usable:
            v = names.index(pre)
            if v in present:
                post = names.index(emap[pre])
                irregular = int(pre != usable[0] and not handling)
                choices.append((pos, v, post, irregular))
        if not choices:
            return []
        options.append(choices)
    results = []
    for combo in product(*options):
        new = list(state)
        irregular = 0
        pre_idx = -1
        for pos, v, post, irr in combo:
            items = list(new[pos])
            items.remove(v)
            items.append(post)
            new[pos] = tuple(sorted(items))
            irregular += irr
            if cd.domain.objects[cd.classes[pos]].count > 1:
                pre_idx = v
        results.append((tuple(new), irregular, pre_idx))
    return results


def _enumerate(cd: CompiledDomain) -> None:
    domain = cd.domain
    per_class = []
    for cls in cd.classes:
        decl = domain.objects[cls]
        names = state_labels(domain, cls)
        inits = [names.index(s) for s in decl.initial]
        per_class.append([(tuple([v] * decl.count), int(i > 0)) for i, v in enumerate(inits)])
    frontier = []
    for combo in product(*per_class):
        st = tuple(c[0] for c in combo)
        cd.state_index.setdefault(st, len(cd.states))
        if cd.state_index[st] == len(cd.states):
            cd.states.append(st)
        cd.initial.append((cd.state_index[st], float(sum(c[1] for c in combo))))
        frontier.append(st)
    edges: dict[int, dict[int, dict[int, tuple[float, int]]]] = {
        c: {} for c in range(1, len(cd.labels) + 1)
    }
    while frontier:
        nxt = []
        for st in frontier:
            src = cd.state_index[st]
            for c, lc in enumerate(cd.labels, start=1):
                for new, irr, pre in _apply(cd, st, lc):
                    if new not in cd.state_index:
                        cd.state_index[new] = len(cd.states)
                        cd.states.append(new)
                        nxt.append(new)
                    dst = cd.state_index[new]
                    slot = edges[c].setdefault(dst, {})
                    if src not in slot or slot[src][0] > irr:
                        slot[src] = (float(irr), pre)
        frontier = nxt
    S = len(cd.states)
    C = len(cd.labels) + 1
    kmax = max([1] + [len(v) for c in edges for v in edges[c].values()])
    pred = np.full((C, S, kmax), S, dtype=np.int64)
    cost = np.zeros((C, S, kmax))
    pre = np.full((C, S, kmax), -1, dtype=np.int64)
    for c, by_dst in edges.items():
        for dst, srcs in by_dst.items():
            for k, (src, (irr, p)) in enumerate(sorted(srcs.items())):
                pred[c, dst, k] = src
                cost[c, dst, k] = irr
                pre[c, dst, k] = p
    cd.pred, cd.cost, cd.pre = pred, cost, pre
