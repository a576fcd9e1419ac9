"""The pose recognizer on a synthetic recording: instance masks in the recording format, the
truth and detections mask paths, and bad input."""

from __future__ import annotations

import json
import shutil

import numpy as np
import pytest

from foonkit.errors import InputError
from foonkit.io.recording import Recording


def test_synth_writes_instance_masks_beside_class_masks(pose_recording):
    rec = Recording(pose_recording)
    assert rec.has_instances
    parts = rec.instance_parts()
    assert parts[1] == "table_top"
    assert sorted(parts.values()) == [f"leg#{k}" for k in range(1, 5)] + ["table_top"]
    cls, ins = rec.mask(0), rec.instance_mask(0)
    assert ins.shape == cls.shape and ins.dtype == np.uint8
    # every instance lies inside its class
    for k, part in parts.items():
        assert np.all(cls[ins == k] == (1 if part == "table_top" else 2))


def test_old_recordings_without_instances_still_read(pose_recording, tmp_path):
    old = tmp_path / "old"
    shutil.copytree(pose_recording, old)
    shutil.rmtree(old / "instances")
    (old / "instances.json").unlink()
    rec = Recording(old)
    assert not rec.has_instances and rec.mask(0).shape == (120, 160)
    with pytest.raises(InputError, match="no instances/"):
        rec.instance_mask(0)


def _run(recording, model, **kw):
    from foonkit.plugins import recognizer

    chain = recognizer("annotations").recognize(recording)
    return recognizer("pose", weights=str(model), **kw).recognize(recording, detections=chain)


def test_poses_from_truth_masks_replace_the_oracle_poses(pose_recording, untrained_model):
    out = _run(pose_recording, untrained_model, masks="truth", every=3)
    truth = json.loads((pose_recording / "annotations.json").read_text())
    assert len(out.frames) == len(truth["frames"])  # every frame kept, every 3rd estimated
    assert "every 3rd frame" in out.source
    assert all(not f.objects for f in out.frames if f.index % 3)
    assert "ground-truth class masks" in out.source and "pose: small model" in out.source
    assert out.frames[0].actions  # the actions of the recognizer before are kept
    posed = [o for f in out.frames for o in f.objects if o.pose is not None]
    assert posed and all(o.pose.frame == "demo_camera" for o in posed)
    true_pos = {
        (f["index"], o["id"]): o["pose"]["position"] for f in truth["frames"] for o in f["objects"]
    }
    # an untrained model does not reproduce the oracle's poses: they are not passed through
    same = [
        o
        for f in out.frames
        for o in f.objects
        if o.pose is not None and tuple(true_pos.get((f.index, o.id), ())) == o.pose.position
    ]
    assert not same
    legs = {o.id for f in out.frames for o in f.objects if o.label == "leg" and o.pose}
    assert legs <= {f"leg#{k}" for k in range(1, 9)}


def test_masks_from_detections_rle(pose_recording, untrained_model):
    from foonkit.masks import encode
    from foonkit.plugins import recognizer
    from foonkit.schema.detections import ObjectDetection

    rec = Recording(pose_recording)
    chain = recognizer("annotations").recognize(pose_recording)
    frames = []
    for f in chain.frames[:6]:
        ids = rec.mask(f.index)
        objs = [
            ObjectDetection(label=lab, mask=encode(ids == k))
            for k, lab in ((1, "table_top"), (2, "leg"))
            if (ids == k).any()
        ]
        frames.append(f.model_copy(update={"objects": objs}))
    chain = chain.model_copy(update={"frames": frames, "source": "segmenter"})
    out = recognizer("pose", weights=str(untrained_model)).recognize(
        pose_recording, detections=chain
    )
    assert len(out.frames) == 6 and "the masks of segmenter" in out.source
    assert any(o.pose is not None for f in out.frames for o in f.objects)
    # without masks in the detections: a clear error
    bare = chain.model_copy(
        update={"frames": [f.model_copy(update={"objects": []}) for f in frames]}
    )
    with pytest.raises(InputError, match="carry no part masks"):
        recognizer("pose", weights=str(untrained_model)).recognize(pose_recording, detections=bare)


def test_an_empty_mask_is_an_honest_not_detected_entry(pose_recording, untrained_model):
    from foonkit.masks import encode
    from foonkit.plugins import recognizer
    from foonkit.schema.detections import ObjectDetection

    chain = recognizer("annotations").recognize(pose_recording)
    empty = encode(np.zeros((120, 160), dtype=bool))
    f0 = chain.frames[0].model_copy(
        update={
            "objects": [
                ObjectDetection(label="leg", mask=empty),
                ObjectDetection(label="side_panel", mask=empty),
            ]
        }
    )
    chain = chain.model_copy(update={"frames": [f0]})
    out = recognizer("pose", weights=str(untrained_model)).recognize(
        pose_recording, detections=chain
    )
    objs = out.frames[0].objects
    assert {o.label for o in objs} == {"leg", "side_panel"}
    assert all(o.pose is None and o.score == 0.0 for o in objs)
    assert "no part model for side_panel" in out.source


def _copy_with(pose_recording, tmp_path, edit):
    bad = tmp_path / "bad"
    shutil.copytree(pose_recording, bad)
    edit(bad)
    return bad


def test_depth_of_another_size_or_scale_is_an_error(pose_recording, untrained_model, tmp_path):
    from PIL import Image

    def shrink(folder):
        path = folder / "depth" / "000000.png"
        Image.open(path).resize((80, 60)).save(path)

    bad = _copy_with(pose_recording, tmp_path, shrink)
    with pytest.raises(InputError, match="depth image is 80x60, camera.json says 160x120"):
        _run(bad, untrained_model, masks="truth")

    def rescale(folder):
        cam = json.loads((folder / "camera.json").read_text())
        cam["depth_scale"] = 1.0  # metres per unit instead of millimetres
        (folder / "camera.json").write_text(json.dumps(cam))

    bad2 = tmp_path / "bad2"
    shutil.copytree(pose_recording, bad2)
    rescale(bad2)
    with pytest.raises(InputError, match="is depth_scale right"):
        _run(bad2, untrained_model, masks="truth")


def test_a_recording_of_unknown_furniture_is_an_error(pose_recording, untrained_model, tmp_path):
    from foonkit.plugins import recognizer

    def forget(folder):
        for name in ("annotations.json", "synth.json"):
            doc = json.loads((folder / name).read_text())
            doc["domain"] = "ikea_kallax_drawer"
            (folder / name).write_text(json.dumps(doc))

    bad = _copy_with(pose_recording, tmp_path, forget)
    with pytest.raises(InputError, match="no part models"):
        recognizer("pose", weights=str(untrained_model), masks="truth").recognize(bad)


def test_unknown_mask_source_names_the_choices():
    from foonkit.errors import UnknownName
    from foonkit.plugins import recognizer

    with pytest.raises(UnknownName, match="truth"):
        recognizer("pose", masks="thruth")


def test_eval_pose_cli(pose_recording, untrained_model, cli):
    r = cli(
        "eval",
        "pose",
        "--data",
        pose_recording,
        "--weights",
        untrained_model,
        "--every",
        "3",
        "--format",
        "json",
    )
    assert r.code == 0, r
    doc = json.loads(r.out)
    for key in ("adds_auc", "adds_lt_1cm", "add_auc", "classes"):
        assert key in doc
    assert {c["object"] for c in doc["classes"]} <= {"side_table/leg", "side_table/table_top"}
    assert 0.0 <= doc["adds_auc"] <= 100.0
    r = cli("eval", "pose", "--data", pose_recording / "nope", "--weights", untrained_model)
    assert r.code == 2 and "no such recording" in r.err


def test_recognize_cli_with_pose(pose_recording, untrained_model, cli, tmp_path):
    out = tmp_path / "det.json"
    r = cli(
        "recognize",
        pose_recording,
        "-r",
        "annotations",
        "--pose",
        "--pose-weights",
        untrained_model,
        "--masks",
        "truth",
        "-o",
        out,
    )
    assert r.code == 0, r
    doc = json.loads(out.read_text())
    assert "pose" in doc["source"]
    r = cli("build", out, "-o", tmp_path / "plan.json")
    assert r.code == 0, r


def test_training_is_deterministic_per_seed(pose_recording, tmp_path, cli):
    from foonkit.recognizers.pose.weights import read_metadata
    from safetensors.torch import load_file

    a, b = tmp_path / "a.safetensors", tmp_path / "b.safetensors"
    for out in (a, b):
        r = cli(
            "train",
            "pose",
            "--data",
            pose_recording,
            "--config",
            "small",
            "--epochs",
            "1",
            "-o",
            out,
        )
        assert r.code == 0, r
    ta, tb = load_file(str(a)), load_file(str(b))
    assert ta.keys() == tb.keys() and all((ta[k] == tb[k]).all() for k in ta)
    meta = read_metadata(a)
    assert json.loads(meta["objects"])[0] == "coffee_table/leg"
    assert json.loads(meta["config"])["name"] == "small"
    r = cli("train", "pose", "--data", pose_recording, "--config", "tiny", "-o", a)
    assert r.code == 2 and "unknown pose config" in r.err or "unknown" in r.err
