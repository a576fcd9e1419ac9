"""Detections files: frame and segment forms, checks, and bad input."""

from __future__ import annotations

import json

import pytest

from foonkit.check.load import document_from_data, load_tracks
from foonkit.errors import ValidationFailed


def validate_detections_data(data, where=""):
    return document_from_data(data, where).diagnostics


def read_detections(path):
    return load_tracks(path)


CLASSES = ["NA", "pick up leg", "spin leg"]


def frames_doc(rows):
    return {
        "schema_version": "1.0",
        "kind": "detections",
        "video": "demo",
        "fps": 25,
        "classes": {"actions": CLASSES, "objects": ["leg"]},
        "frames": [
            {"index": i, "t": i / 25, "actions": [{"label": lab, "score": s} for lab, s in acts]}
            for i, acts in rows
        ],
    }


def test_frame_form_reads_into_a_track(tmp_path):
    doc = frames_doc(
        [(0, [("NA", 0.9), ("pick up leg", 0.1)]), (1, [("pick up leg", 0.8), ("NA", 0.2)])]
    )
    path = tmp_path / "d.json"
    path.write_text(json.dumps(doc))
    (track,) = read_detections(path).values()
    assert track.video == "demo" and track.frame_probs.shape == (2, 3)
    assert validate_detections_data(doc, "d.json") == []


def test_segment_form(tmp_path):
    doc = {
        "schema_version": "1.0",
        "kind": "detections",
        "video": "s",
        "classes": {"actions": CLASSES},
        "segments": [
            {"start": 0, "end": 9, "probs": [0.8, 0.1, 0.1]},
            {"start": 10, "end": 19, "probs": [0.1, 0.8, 0.1]},
        ],
    }
    path = tmp_path / "s.json"
    path.write_text(json.dumps(doc))
    (track,) = read_detections(path).values()
    assert track.probs.shape == (2, 3) and track.label_idx.tolist() == [0, 1]


@pytest.mark.parametrize(
    "mutate,code",
    [
        (lambda d: d["frames"].reverse(), "FK411"),
        (lambda d: d["frames"][0]["actions"][0].update(score=float("nan")), "FK412"),
        (lambda d: d.update(frames=[]), "FK416"),
        (lambda d: d["frames"][0]["actions"][0].update(label="dance"), "FK415"),
    ],
)
def test_bad_detections(tmp_path, mutate, code):
    doc = frames_doc([(0, [("NA", 0.9)]), (1, [("NA", 0.9)])])
    mutate(doc)
    assert code in {d.code for d in validate_detections_data(doc, "x.json")}
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(doc))  # json.dumps writes NaN, which Python reads back
    with pytest.raises(ValidationFailed, match=code):
        read_detections(path)


def test_segments_out_of_order_and_probs_length():
    doc = {
        "schema_version": "1.0",
        "kind": "detections",
        "classes": {"actions": CLASSES},
        "segments": [
            {"start": 5, "end": 9, "probs": [1, 0, 0]},
            {"start": 0, "end": 3, "probs": [1, 0]},
        ],
    }
    codes = {d.code for d in validate_detections_data(doc)}
    assert codes == {"FK414", "FK413"}
