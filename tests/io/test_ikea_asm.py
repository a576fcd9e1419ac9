"""IKEA ASM import: ground truth, released predictions, per-frame CSV, and bad input."""

from __future__ import annotations

import gzip
import json

import numpy as np
import pytest

from foonkit.errors import InputError
from foonkit.io.ikea_asm import (
    ACTION_CLASSES,
    read_activitynet,
    read_frames_csv,
    read_ikea,
    read_predictions_csv,
)
from tests.support import shared_path


def test_action_classes_match_the_shared_list():
    path = shared_path("ikea_asm", "action_classes.txt")
    rows = [line.split("\t") for line in path.read_text().splitlines() if not line.startswith("#")]
    assert [label for _, label in rows] == ACTION_CLASSES


def test_ground_truth_reads_117_videos():
    tracks = read_ikea(shared_path("ikea_asm", "gt_segments_test_derived.json"))
    assert len(tracks) == 117
    t = tracks["Lack_TV_Bench/0025_black_table_04_02_2019_08_20_13_48"]
    assert not t.has_scores
    assert (t.starts[1], t.ends[1], ACTION_CLASSES[t.label_idx[1]]) == (58, 170, "flip table top")


def test_predictions_csv_reads_runs_with_mean_probabilities():
    tracks = read_ikea(shared_path("ikea_asm", "predictions", "p3d_rgb_top__segments_pred.csv.gz"))
    assert len(tracks) == 117
    t = tracks["Lack_TV_Bench/0025_black_table_04_02_2019_08_20_13_48"]
    assert (t.starts[0], t.ends[0]) == (0, 63)
    assert t.probs.shape[1] == 33
    assert t.probs[1].argmax() == ACTION_CLASSES.index("flip table top")
    assert np.allclose(t.probs.sum(axis=1), 1.0, atol=1e-3)


def write(path, text, gz=False):
    if gz:
        path.write_bytes(gzip.compress(text.encode()))
    else:
        path.write_text(text)
    return path


def test_csv_with_missing_columns_names_them(tmp_path):
    bad = write(
        tmp_path / "p.csv.gz", "case_name,start_timestamp,pred_label_name\nx,0,NA\n", gz=True
    )
    with pytest.raises(InputError, match="end_timestamp, avg_probs_json"):
        read_predictions_csv(bad)


def test_csv_with_nan_scores_is_refused(tmp_path):
    probs = json.dumps({"NA": float("nan")})
    text = (
        "case_name,start_timestamp,end_timestamp,pred_label_name,avg_probs_json\n"
        + f'v,0,9,NA,"{probs.replace(chr(34), chr(34) * 2)}"\n'
    )
    with pytest.raises(InputError, match="finite"):
        read_predictions_csv(write(tmp_path / "p.csv", text))


def test_per_frame_csv_and_frames_out_of_order(tmp_path):
    ok = write(
        tmp_path / "f.csv",
        "case_name,frame,label\nv,0,NA\nv,1,pick up leg\nv,2,pick up leg\nv,3,NA\n",
    )
    t = read_frames_csv(ok)["v"]
    assert t.starts.tolist() == [0, 1, 3] and t.ends.tolist() == [0, 2, 3]
    bad = write(tmp_path / "g.csv", "case_name,frame,label\nv,0,NA\nv,2,NA\nv,1,NA\n")
    with pytest.raises(InputError, match="out of order"):
        read_frames_csv(bad)


def test_unknown_label_and_overlapping_segments(tmp_path):
    bad = write(
        tmp_path / "gt.json",
        json.dumps({"database": {"v": {"annotation": [{"label": "dance", "segment": [0, 5]}]}}}),
    )
    with pytest.raises(InputError, match="unknown IKEA ASM label 'dance'"):
        read_activitynet(bad)
    over = write(
        tmp_path / "o.json",
        json.dumps(
            {
                "database": {
                    "v": {
                        "annotation": [
                            {"label": "NA", "segment": [0, 5]},
                            {"label": "NA", "segment": [5, 9]},
                        ]
                    }
                }
            }
        ),
    )
    with pytest.raises(InputError, match="overlap"):
        read_activitynet(over)
