"""Training frames of the robot's cell: the setup camera's renders with part-class labels."""

from __future__ import annotations

import json

import numpy as np
import pytest

from foonkit.io.recording import Recording

pytest.importorskip("pybullet")


def test_class_labels_map_part_bodies_to_their_classes():
    from foonkit.executors.pybullet.cell_frames import class_labels

    seg = np.array([[-1, 0, 3], [4, 4, 7]])
    labels = class_labels(seg, {3: 1, 4: 2})
    np.testing.assert_array_equal(labels, [[0, 0, 1], [2, 2, 0]])
    assert labels.dtype == np.uint8


@pytest.fixture(scope="module")
def program():
    from foonkit.check.load import load_document
    from foonkit.compile import compile_plan
    from foonkit.resources import default_scene, example

    plan = load_document(example("ikea/demo") / "plan.json", "plan")
    return compile_plan(plan, default_scene("side_table"))


def test_a_dataset_of_random_cell_states_with_labels_from_the_renderer(program, tmp_path):
    from foonkit.executors.pybullet.cell_frames import render_cell_dataset

    out = tmp_path / "cell"
    summary = render_cell_dataset(
        out, program, train_seeds=[5], val_seeds=[6], random_frames=4, execute=False
    )
    splits = json.loads((out / "splits.json").read_text())
    assert splits["train"] == ["cell_seed005"] and splits["val"] == ["cell_seed006"]
    assert summary["recordings"]["cell_seed005"]["frames"] == 4
    rec = Recording(out / "cell_seed005")
    assert len(rec) == 4 and rec.has_masks and rec.has_depth
    assert (rec.camera.width, rec.camera.height) == (640, 480)
    for i in range(len(rec)):
        mask, depth = rec.mask(i), rec.depth(i)
        assert set(np.unique(mask)) <= {0, 1, 2}
        # the top (~350 x 350 mm) and four legs lie on the bench in view: both classes show
        assert (mask == 1).sum() > 2000 and (mask == 2).sum() > 2000
        assert (depth[mask > 0] > 0).all()  # a labelled pixel shows a surface
    # fresh placements each frame: the legs' pixels move between frames
    assert (rec.mask(0) == 2).sum() != (rec.mask(1) == 2).sum() or not np.array_equal(
        rec.mask(0), rec.mask(1)
    )


def test_an_existing_dataset_is_not_replaced(program, tmp_path):
    from foonkit.executors.pybullet.cell_frames import render_cell_dataset

    from foonkit.errors import InputError

    out = tmp_path / "cell"
    out.mkdir()
    (out / "x").write_text("keep")
    with pytest.raises(InputError, match="not empty"):
        render_cell_dataset(out, program, train_seeds=[1], val_seeds=[], random_frames=1)
    assert (out / "x").read_text() == "keep"
