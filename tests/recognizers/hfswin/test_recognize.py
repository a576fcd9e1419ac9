"""Recognition: recognize -> build, the metrics, MP4 input, and bad input."""

from __future__ import annotations

import json
import shutil

import pytest
from foonkit.recognizers.hfswin.infer import decide_domain, frame_indices
from PIL import Image

from foonkit.io.ikea_asm import ACTION_CLASSES
from foonkit.masks import decode, encode
from foonkit.schema.detections import RLEMask


def test_domain_from_the_parts_seen():
    domains = {
        "ikea_lack_coffee_table": ["leg", "shelf", "table_top"],
        "ikea_lack_side_table": ["leg", "table_top"],
    }
    assert decide_domain({"table_top": 90, "leg": 80, "shelf": 40}, 100, domains) == (
        "ikea_lack_coffee_table"
    )
    assert decide_domain({"table_top": 90, "leg": 80, "shelf": 3}, 100, domains) == (
        "ikea_lack_side_table"
    )
    assert decide_domain({"table_top": 90}, 100, domains) == "ikea_lack_side_table"
    assert decide_domain({"leg": 10}, 100, {}) is None


def test_frame_indices_skip_frames():
    assert list(frame_indices(10, 8.0, None)) == list(range(10))
    assert list(frame_indices(10, 8.0, 4.0)) == [0, 2, 4, 6, 8]
    assert list(frame_indices(5, 8.0, 30.0)) == list(range(5))


def test_recognize_then_build_on_a_tiny_recording(tiny_dataset, tiny_weights, tmp_path, cli):
    rec = tiny_dataset / "rec_0001"
    det = tmp_path / "d.json"
    r = cli("recognize", rec, "-r", "hfswin", "--weights", tiny_weights, "-o", det)
    assert r.code == 0, r
    assert "frames/s" in r.out
    data = json.loads(det.read_text())
    assert data["classes"]["actions"] == ACTION_CLASSES
    assert data["n_frames"] == len(data["frames"]) == len(list((rec / "rgb").iterdir()))
    assert data["domain"] in ("ikea_lack_side_table", "ikea_lack_coffee_table")
    frame = data["frames"][0]
    assert len(frame["actions"]) == 33
    assert sum(a["score"] for a in frame["actions"]) == pytest.approx(1.0, abs=1e-3)
    for obj in (o for f in data["frames"] for o in f["objects"]):
        assert obj["label"] in ("table_top", "leg", "shelf")
        assert decode(RLEMask.model_validate(obj["mask"])).shape == (48, 64)
    plan = tmp_path / "p.json"
    r = cli("build", det, "-o", plan)
    assert r.code == 0, r
    assert json.loads(plan.read_text())["kind"] == "plan"
    # at a lower rate, frames are skipped
    r = cli("recognize", rec, "--weights", tiny_weights, "--fps", "2", "-o", det, "--overwrite")
    assert r.code == 0, r
    assert len(json.loads(det.read_text())["frames"]) == (data["n_frames"] + 1) // 2


def test_options_are_checked():
    from foonkit.errors import FoonkitError
    from foonkit.plugins import recognizer

    for bad in ({"threads": 0}, {"head": "spatial"}, {"fps": -1.0}, {"stride": 2}):
        with pytest.raises(FoonkitError):
            recognizer("hfswin", **bad)


def test_recognizers_lists_hfswin(cli):
    r = cli("recognizers")
    assert r.code == 0
    assert "hfswin" in r.out and "ready" in r.out.split("hfswin")[1].splitlines()[0]


def test_mp4_recording(tiny_dataset, tiny_weights, tmp_path, cli):
    pytest.importorskip("imageio_ffmpeg")
    from foonkit.io.recording import Recording, write_mp4

    src = tiny_dataset / "rec_0001"
    rec = tmp_path / "video_rec"
    rec.mkdir()
    shutil.copy(src / "camera.json", rec / "camera.json")
    frames = [r for _, r, _ in Recording(src).frames()]
    write_mp4(frames, rec / "rgb.mp4", fps=4)
    out = tmp_path / "d.json"
    r = cli("recognize", rec, "--weights", tiny_weights, "-o", out)
    assert r.code == 0, r
    assert len(json.loads(out.read_text())["frames"]) == len(frames)
    r = cli("recognize", rec / "rgb.mp4", "--weights", tiny_weights, "-o", out, "--overwrite")
    assert r.code == 0, r
    assert json.loads(out.read_text())["video"] == "rgb"


def _truth_detections(rec):
    """Detections made from a recording's own ground truth, masks included."""
    from foonkit.io.recording import Recording
    from foonkit.schema.detections import (
        ActionScore,
        Classes,
        Detections,
        Frame,
        ObjectDetection,
    )

    r = Recording(rec)
    ann = r.annotations()
    frames = []
    for f in ann["frames"]:
        label = f["actions"][0]["label"]
        mask = r.mask(f["index"])
        objects = [
            ObjectDetection(label=part, mask=encode(mask == k))
            for k, part in ((1, "table_top"), (2, "leg"))
            if (mask == k).any()
        ]
        frames.append(
            Frame(
                index=f["index"],
                actions=[ActionScore(label=c, score=float(c == label)) for c in ACTION_CLASSES],
                objects=objects,
            )
        )
    return Detections(
        video=rec.name,
        domain=ann["domain"],
        fps=r.fps,
        n_frames=len(r),
        classes=Classes(actions=ACTION_CLASSES, objects=["table_top", "leg", "shelf"]),
        frames=frames,
    )


def test_metrics_of_perfect_detections():
    from foonkit.metrics.recognizer import score_recording, summarise
    from foonkit.resources import example

    rec = example("ikea/demo")  # actions long enough for the domain's duration limits
    row = score_recording(rec, _truth_detections(rec))
    result = summarise([row])
    assert result["top1"] == pytest.approx(100.0)
    assert result["mIoU"] == pytest.approx(1.0)
    assert result["unit_f1"] == pytest.approx(1.0)
    assert result["domain_accuracy"] == 1.0


def test_eval_recognizer_cli(tiny_dataset, tiny_weights, cli):
    r = cli(
        "eval",
        "recognizer",
        "--data",
        tiny_dataset,
        "--split",
        "all",
        "--weights",
        tiny_weights,
        "--format",
        "json",
    )
    assert r.code == 0, r
    result = json.loads(r.out)
    assert result["recordings"] == 3
    for key in (
        "top1",
        "top3",
        "macro_recall",
        "mAP",
        "mean_accuracy",
        "mIoU",
        "unit_f1",
        "edit_score",
        "frames_per_s",
    ):
        assert key in result
    assert 0 <= result["mIoU"] <= 1 and 0 <= result["top1"] <= 100
    r = cli(
        "eval", "recognizer", "--data", tiny_dataset, "--split", "tset", "--weights", tiny_weights
    )
    assert r.code == 2 and "closest: 'test'" in r.err
    r = cli("eval", "recognizer", "--data", tiny_dataset, "-r", "annotations", "--head", "frame")
    assert r.code == 2 and "takes no --head" in r.err


# ------------------------------------------------------------------------- bad input


def _edit_metadata(src, dst, **changes):
    from safetensors import safe_open
    from safetensors.torch import save_file

    with safe_open(str(src), framework="pt") as f:
        meta = dict(f.metadata())
        tensors = {k: f.get_tensor(k) for k in f.keys()}
    meta.update(changes)
    save_file(tensors, str(dst), metadata=meta)


def _fails_cleanly(r, out, *needles):
    assert r.code == 2, r
    assert "Traceback" not in r.err
    lines = [line for line in r.err.strip().splitlines() if line.strip()]
    assert len(lines) == 1, r.err
    for needle in needles:
        assert needle in r.err, (needle, r.err)
    assert not out.exists()


def test_bad_weights(tiny_dataset, tiny_weights, tmp_path, cli):
    from foonkit.recognizers.hfswin.config import get_config

    rec = tiny_dataset / "rec_0001"
    out = tmp_path / "d.json"
    other = tmp_path / "other_config.safetensors"
    _edit_metadata(tiny_weights, other, config=get_config("small").to_json())
    _fails_cleanly(cli("recognize", rec, "--weights", other, "-o", out), out, "config 'small'")
    classes = tmp_path / "other_classes.safetensors"
    _edit_metadata(tiny_weights, classes, actions=json.dumps(ACTION_CLASSES[:20]))
    _fails_cleanly(cli("recognize", rec, "--weights", classes, "-o", out), out, "20 action classes")
    corrupt = tmp_path / "corrupt.safetensors"
    corrupt.write_bytes(b"\x00garbage" * 100)
    _fails_cleanly(cli("recognize", rec, "--weights", corrupt, "-o", out), out, "corrupt")
    truncated = tmp_path / "truncated.safetensors"
    data = tiny_weights.read_bytes()
    truncated.write_bytes(data[: len(data) // 2])
    _fails_cleanly(cli("recognize", rec, "--weights", truncated, "-o", out), out, "truncated")
    _fails_cleanly(
        cli("recognize", rec, "--weights", tmp_path / "none.safetensors", "-o", out),
        out,
        "no such weights file",
    )


def test_bad_recordings(tiny_dataset, tiny_weights, tmp_path, cli):
    src = tiny_dataset / "rec_0001"
    out = tmp_path / "d.json"

    no_rgb = tmp_path / "no_rgb"
    shutil.copytree(src, no_rgb)
    shutil.rmtree(no_rgb / "rgb")
    _fails_cleanly(
        cli("recognize", no_rgb, "--weights", tiny_weights, "-o", out), out, "no RGB frames"
    )

    sizes = tmp_path / "sizes"
    shutil.copytree(src, sizes)
    Image.new("RGB", (40, 30)).save(sizes / "rgb" / "000003.png")
    _fails_cleanly(
        cli("recognize", sizes, "--weights", tiny_weights, "-o", out), out, "frame 3 is 40x30"
    )

    for name, damage in [
        ("garbage", lambda b: b"not a png at all"),
        ("truncated", lambda b: b[: len(b) // 2]),
        ("bad_crc", lambda b: b[:60] + bytes(x ^ 0xFF for x in b[60:80]) + b[80:]),
    ]:
        bad = tmp_path / f"png_{name}"
        shutil.copytree(src, bad)
        png = bad / "rgb" / "000002.png"
        png.write_bytes(damage(png.read_bytes()))
        _fails_cleanly(
            cli("recognize", bad, "--weights", tiny_weights, "-o", out), out, "000002.png"
        )
