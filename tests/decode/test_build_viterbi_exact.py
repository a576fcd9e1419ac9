"""The optimised decoder (bound pruning, compiled or numpy forward pass) returns exactly what
the straightforward dense Viterbi returns: same labels, steps, pre-states, initial states and
score, on random score sequences with many ties, in every domain."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import numpy as np
import pytest

from foonkit.decode import viterbi
from foonkit.decode.compiled import compile_domain
from foonkit.decode.track import Runs
from foonkit.domains import load_domain

_spec = importlib.util.spec_from_file_location(
    "reference_viterbi", Path(__file__).with_name("reference_viterbi.py")
)
_ref = importlib.util.module_from_spec(_spec)
sys.modules["reference_viterbi"] = _ref
_spec.loader.exec_module(_ref)
reference_decode = _ref.decode

DOMAINS = ["ikea_lack_side_table", "ikea_lack_coffee_table", "ikea_kallax_drawer"]


def random_runs(cd, rng, K, quantised):
    """K runs over the domain's classes; quantised scores make exact ties common."""
    C = cd.n_label_classes
    n = rng.integers(1, 30, size=K)
    p = rng.dirichlet(np.full(C, 0.3), size=K)
    if quantised:
        p = np.round(p * 4) / 4 + 1e-3
        p /= p.sum(axis=1, keepdims=True)
    logp = n[:, None] * np.log(np.maximum(p, 1e-6))
    starts = np.concatenate(([0], np.cumsum(n)[:-1]))
    return Runs(starts, starts + n - 1, n.astype(np.int64), logp, p)


def same(a, b):
    assert a.labels.tolist() == b.labels.tolist()
    assert a.initial == b.initial
    assert [(s.cls, s.start, s.end, s.pre, s.confidence) for s in a.steps] == [
        (s.cls, s.start, s.end, s.pre, s.confidence) for s in b.steps
    ]
    assert a.score == b.score


@pytest.mark.parametrize("domain", DOMAINS)
@pytest.mark.parametrize("compiled", [True, False])
def test_matches_reference_on_random_cases(domain, compiled, monkeypatch):
    if compiled and viterbi.kernel.forward is None:
        pytest.skip("numba is not installed: only the numpy forward pass exists")
    monkeypatch.setattr(viterbi, "USE_KERNEL", compiled)
    cd = compile_domain(load_domain(domain))
    rng = np.random.default_rng(11)
    cases = 12 if domain != "ikea_kallax_drawer" else 5
    for case in range(cases):
        runs = random_runs(cd, rng, K=int(rng.integers(1, 40)), quantised=case % 2 == 0)
        params = viterbi.DecodeParams(switch_penalty=float(rng.choice([0.0, 1.0, 3.0])))
        same(viterbi.decode(runs, cd, params), reference_decode(runs, cd, params))


def test_exact_pass_runs_when_the_first_pass_cannot_be_certified(monkeypatch):
    """With a zero-width first pass the certificate fails and the floor pass must agree."""
    monkeypatch.setattr(viterbi, "DELTA", 0.0)
    cd = compile_domain(load_domain("ikea_lack_side_table"))
    rng = np.random.default_rng(5)
    calls = []
    real = viterbi._forward

    def spy(prob, **kw):
        calls.append(sorted(kw))
        return real(prob, **kw)

    monkeypatch.setattr(viterbi, "_forward", spy)
    for _ in range(6):
        runs = random_runs(cd, rng, K=30, quantised=False)
        same(viterbi.decode(runs, cd), reference_decode(runs, cd))
    assert any("floor" in c for c in calls)
