"""The bundled model: it loads, fits the size limit, and recognizes the bundled demo well
enough that ``build`` gives the true plan's units."""

from __future__ import annotations

import json

import pytest

from foonkit.errors import InputError
from foonkit.resources import example, model_file


def bundled():
    try:
        return model_file("hfswin.safetensors")
    except InputError:
        pytest.skip("no bundled hfswin model in this checkout")


def test_bundled_model_is_small_and_complete():
    from foonkit.recognizers.hfswin.weights import read_weights

    path = bundled()
    assert path.stat().st_size <= 10 * 1024 * 1024
    config, _, meta = read_weights(path)
    assert config.name == "small"
    domains = json.loads(meta["domains"])
    assert set(domains) == {"ikea_lack_side_table", "ikea_lack_coffee_table"}
    assert json.loads(meta["training"])["recordings"] > 0


def test_recognize_the_demo_with_the_bundled_model(tmp_path, cli):
    bundled()
    demo = example("ikea/demo")
    det, plan = tmp_path / "d.json", tmp_path / "p.json"
    r = cli("recognize", demo, "-o", det)
    assert r.code == 0, r
    data = json.loads(det.read_text())
    assert data["domain"] == "ikea_lack_side_table"  # decided from the parts it segmented
    assert cli("build", det, "-o", plan).code == 0
    r = cli("eval", "plans", "--ref", demo / "plan.json", "--pred", plan, "--format", "json")
    assert r.code == 0, r
    assert json.loads(r.out)["unit_f1"] >= 0.9
