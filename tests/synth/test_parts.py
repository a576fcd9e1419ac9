"""The bundled part models are what the generators make, and have the documented geometry."""

from pathlib import Path

import numpy as np

from foonkit.io.furniture import load_furniture
from foonkit.synth.parts import LACK_SCALE, write_coffee_table, write_side_table
from foonkit.synth.scenes import DEFAULT_SCENES, scene_json
from tests.support import shared_path

EXAMPLES = Path(__file__).resolve().parents[2] / "examples" / "ikea"


def same_files(a: Path, b: Path):
    names = sorted(p.name for p in b.iterdir())
    assert names
    for name in names:
        assert (a / name).read_bytes() == (b / name).read_bytes(), name


def test_side_table_is_regenerated_identically(tmp_path):
    write_side_table(tmp_path)
    same_files(EXAMPLES / "side_table", tmp_path)
    for name, make in DEFAULT_SCENES.items():
        assert (EXAMPLES / name / "scene.json").read_text() == scene_json(make())


def test_coffee_table_from_the_lack_meshes(tmp_path):
    lack = shared_path("ikea_manual", "parts", "Table", "lack")
    write_coffee_table(tmp_path, lack)
    same_files(EXAMPLES / "coffee_table", tmp_path)
    f = load_furniture(tmp_path)
    top = f.models["table_top"].size
    assert np.allclose(top[:2], (0.90, 0.55), atol=0.01)  # LACK coffee table: 90 x 55 cm
    height = f.parts[0].model.size[2] / 2 - min(
        (p.T_top_part[2, 3] - p.model.size[2]) for p in f.legs
    )
    assert abs(height - 0.45) < 0.01  # and 45 cm high
    assert abs(LACK_SCALE - 0.5736) < 1e-3
    assert {p.id for p in f.parts} == {"table_top", "shelf", "leg#1", "leg#2", "leg#3", "leg#4"}
    shelf = f.part("shelf")
    assert -0.30 < shelf.T_top_part[2, 3] < -0.15  # the shelf hangs between the legs
