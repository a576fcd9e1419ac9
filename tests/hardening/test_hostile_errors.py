"""Inputs that used to end in an internal error (a traceback's last line) now give one located
line and a documented exit code, and no output."""

from __future__ import annotations

import json
import os
import shutil
import subprocess

import numpy as np
import pytest

from tests.hardening.hostile import (
    DEMO,
    PLAN,
    SIDE_TABLE,
    SIDE_TABLE_RUN,
    annotations,
    gt_segments,
    one_line_error,
    write_json,
)

PRED_HEADER = "case_name,start_timestamp,end_timestamp,pred_label_name,avg_probs_json\n"


def run_build(cli, tmp_path, path, code=2, text=None):
    res = cli("build", path, "-o", tmp_path / "out.json")
    assert res.code == code and one_line_error(res.err), res
    if text is not None:
        assert text in res.err, res
    assert not (tmp_path / "out.json").exists()
    return res


@pytest.mark.parametrize(
    "segment, text",
    [
        ([0, float("inf")], "expected a whole frame number"),
        ([0, 2**40], "expected a whole frame number"),
        (["0", 10], "expected a frame number, found '0'"),
        ([-5, 10], "expected a whole frame number"),
        ([3], "expected {'label', 'segment': [start, end]}"),
    ],
)
def test_bad_ground_truth_segments(cli, tmp_path, segment, text):
    gt = gt_segments({"Lack_Side_Table/0001": [("pick up leg", 0, 10)]})
    gt["database"]["Lack_Side_Table/0001"]["annotation"][0]["segment"] = segment
    run_build(cli, tmp_path, write_json(tmp_path / "gt.json", gt), text=text)


def test_labels_that_are_lists_and_scores_that_are_strings(cli, tmp_path):
    gt = gt_segments({"Lack_Side_Table/0001": [("pick up leg", 0, 10)]})
    gt["database"]["Lack_Side_Table/0001"]["annotation"][0]["label"] = ["pick up leg"]
    run_build(cli, tmp_path, write_json(tmp_path / "gt.json", gt), text="expected a label")
    doc = annotations()
    doc["frames"][3]["actions"][0]["score"] = "0.5"
    res = run_build(cli, tmp_path, write_json(tmp_path / "det.json", doc))
    assert "/frames/3/actions/0/score" in res.err
    doc = annotations()
    doc["frames"][3]["actions"][0]["label"] = ["NA"]
    run_build(cli, tmp_path, write_json(tmp_path / "det.json", doc), text="/frames/3/actions/0")


def test_frame_numbers_beyond_64_bits(cli, tmp_path):
    doc = annotations()
    doc["frames"][-1]["index"] = 2**64
    res = run_build(cli, tmp_path, write_json(tmp_path / "det.json", doc), text="beyond 2^53")
    assert "det.json:1" in res.err


@pytest.mark.parametrize(
    "row, text",
    [
        ('Lack_Side_Table/0001,0,10,pick up leg,"{""pick up leg"": ""abc""}"', "expected a number"),
        ('Lack_Side_Table/0001,0,10,pick up leg,"{""pick up leg"": true}"', "expected a number"),
        ("Lack_Side_Table/0001,0,10,pick up leg,not json", "expected a JSON object"),
        ('Lack_Side_Table/0001,-5,10,pick up leg,"{""pick up leg"": 1.0}"', "start_timestamp"),
        ('Lack_Side_Table/0001,0,1e3,pick up leg,"{""pick up leg"": 1.0}"', "end_timestamp"),
        ("Lack_Side_Table/0001,0,10", "3 fields, the header has 5"),
        ('Lack_Side_Table/\x00,0,10,pick up leg,"{""pick up leg"": 1.0}"', "control character"),
    ],
)
def test_bad_prediction_rows(cli, tmp_path, row, text):
    path = tmp_path / "pred.csv"
    path.write_text(PRED_HEADER + row + "\n")
    res = run_build(cli, tmp_path, path, text=text)
    assert "pred.csv:2" in res.err


def test_bad_per_frame_rows(cli, tmp_path):
    path = tmp_path / "frames.csv"
    path.write_text("case_name,frame,label,probs_json\nLack_Side_Table/1,0,NA,[[[\n")
    run_build(cli, tmp_path, path, text="frames.csv:2: probs_json")
    path.write_text("case_name,frame,label\nLack_Side_Table/1,-3,NA\n")
    run_build(cli, tmp_path, path, text="frame: expected a frame number")


def test_segments_mixing_probs_and_labels(cli, tmp_path):
    doc = {
        "kind": "detections",
        "schema_version": "1.0",
        "video": "Lack_Side_Table/0001",
        "classes": {"actions": ["NA", "pick up leg"]},
        "segments": [
            {"start": 0, "end": 10, "probs": [0.1, 0.9]},
            {"start": 11, "end": 20, "label": "NA"},
        ],
    }
    path = write_json(tmp_path / "det.json", doc)
    res = cli("validate", path)
    assert res.code == 1 and "FK413" in res.out and "either every segment" in res.out, res
    run_build(cli, tmp_path, path, code=1, text="FK413")


def test_a_nul_in_a_video_name(cli, tmp_path):
    body = {k: v for k, v in annotations().items() if k not in ("kind", "schema_version", "source")}
    recordings = [{**body, "video": "Lack_Side_Table/a\x00b"}, {**body, "video": "b"}]
    doc = {"kind": "detections", "schema_version": "1.0", "recordings": recordings}
    res = cli("build", write_json(tmp_path / "det.json", doc), "-o", tmp_path / "plans")
    assert res.code == 1 and one_line_error(res.err) and "control character" in res.err, res
    assert not (tmp_path / "plans").exists()
    gt = gt_segments({"Lack_Side_Table/a\x00b": list(SIDE_TABLE_RUN), "x": []})
    res = cli("build", write_json(tmp_path / "gt.json", gt), "-o", tmp_path / "plans")
    assert res.code == 2 and one_line_error(res.err) and "control character" in res.err, res


def test_outputs_that_cannot_be_written(cli, tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("")
    res = cli("convert", PLAN, "-o", blocker / "out.json")
    assert res.code == 2 and one_line_error(res.err) and "is a file, not a folder" in res.err
    (tmp_path / "existing").mkdir()
    res = cli("convert", PLAN, "-o", tmp_path / "existing")
    assert res.code == 2 and one_line_error(res.err), res
    (tmp_path / "existing.json").mkdir()
    res = cli("convert", PLAN, "-o", tmp_path / "existing.json", "--overwrite")
    assert res.code == 2 and "found a folder" in res.err, res


def _read_only(folder):
    """Make ``folder`` unwritable, for root too (root ignores the mode bits: the immutable
    attribute stops it); returns how to undo it, or skips where neither works."""
    if os.geteuid() != 0:
        folder.chmod(0o555)
        return lambda: folder.chmod(0o755)
    done = subprocess.run(["chattr", "+i", str(folder)], capture_output=True, check=False)
    if done.returncode != 0 or os.access(folder, os.W_OK) and _writable(folder):
        pytest.skip("root here writes into read-only folders and chattr +i is not available")
    return lambda: subprocess.run(["chattr", "-i", str(folder)], check=False)


def _writable(folder) -> bool:
    try:
        (folder / ".probe").touch()
    except OSError:
        return False
    (folder / ".probe").unlink()
    return True


def test_an_output_under_a_read_only_folder(cli, tmp_path):
    folder = tmp_path / "ro"
    folder.mkdir()
    undo = _read_only(folder)
    try:
        res = cli("convert", PLAN, "-o", folder / "out.json")
        assert res.code == 2 and one_line_error(res.err), res
        assert "cannot write" in res.err or "ermission" in res.err or "not permitted" in res.err
        res = cli("synth", "-o", folder / "rec", "--size", "32x24", "--fps", "2")
        assert res.code == 2 and one_line_error(res.err), res
    finally:
        undo()
    assert sorted(folder.iterdir()) == []


@pytest.fixture
def scene_folder(tmp_path):
    folder = tmp_path / "scene"
    shutil.copytree(SIDE_TABLE, folder)
    return folder


@pytest.mark.parametrize("mesh", ["", "garbage\n", "v 0 0 0\nv 1 0 0\nf 1 2 9\n", "v nan 0 0\n"])
def test_scene_meshes_that_are_empty_or_garbage(cli, tmp_path, scene_folder, mesh):
    (scene_folder / "leg.obj").write_text(mesh)
    res = cli(
        "synth", "--scene", scene_folder / "scene.json", "-o", tmp_path / "rec", "--size", "32x24"
    )
    assert res.code == 2 and one_line_error(res.err) and "leg.obj" in res.err, res
    assert not (tmp_path / "rec").exists()


@pytest.mark.parametrize("urdf", ["", "<robot><link", "<robot name='x'/>", "<notarobot/>"])
def test_broken_urdfs(cli, tmp_path, scene_folder, urdf):
    (scene_folder / "leg.urdf").write_text(urdf)
    res = cli("validate", scene_folder / "scene.json")
    assert res.code == 1 and "FK501" in res.out and "leg.urdf" in res.out, res
    res = cli(
        "synth", "--scene", scene_folder / "scene.json", "-o", tmp_path / "rec", "--size", "32x24"
    )
    assert res.code == 1 and one_line_error(res.err), res


def test_nan_jitter_in_a_scene(cli, tmp_path, scene_folder):
    scene = json.loads((scene_folder / "scene.json").read_text())
    scene["cameras"][0]["T_world_camera"]["position"][0] = float("nan")  # no bound to break
    scene["workbench"]["size"][0] = float("inf")
    path = write_json(scene_folder / "scene.json", scene)
    res = cli("validate", path)
    assert res.code == 1 and res.out.count("FK510") == 2, res
    res = cli("synth", "--scene", path, "-o", tmp_path / "rec", "--size", "32x24")
    assert res.code == 1 and one_line_error(res.err) and "FK510" in res.err, res


def test_kitchens_whose_states_are_numbers(cli, tmp_path):
    item = {"label": "bowl", "states": [1, 2], "ingredients": [], "container": None}
    kitchen = write_json(tmp_path / "k.json", [item])
    res = cli("retrieve", PLAN, "--goal", "bowl", "--kitchen", kitchen, "-o", tmp_path / "t.json")
    assert res.code == 2 and one_line_error(res.err) and "k.json:/0" in res.err, res


def test_structural_errors_are_one_line(cli, tmp_path):
    """pydantic's messages span lines; every diagnostic (and the error) is one line, with a
    short quote of what was found."""
    plan = json.loads(PLAN.read_text())
    plan["units"][0]["inputs"] = [{"object": ["x" * 10_000] * 1000}] * 50
    res = cli("convert", write_json(tmp_path / "p.json", plan), "-o", tmp_path / "o.json")
    assert res.code == 2 and one_line_error(res.err) and len(res.err) < 400, res
    res = cli("validate", tmp_path / "p.json")
    assert all(len(line) < 400 for line in res.out.splitlines()) and res.code == 1, res


def png_header(width: int, height: int) -> bytes:
    """A PNG that declares ``width`` x ``height`` (8-bit grey) and holds no pixels: what a
    decompression bomb looks like before it is decoded."""
    import struct
    import zlib

    def chunk(kind: bytes, data: bytes) -> bytes:
        body = kind + data
        return struct.pack(">I", len(data)) + body + struct.pack(">I", zlib.crc32(body))

    ihdr = struct.pack(">IIBBBBB", width, height, 8, 0, 0, 0, 0)
    return b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IEND", b"")


def test_recordings_that_do_not_line_up(tmp_path):
    """A missing frame, a depth image of another size, kind or dtype, and a huge PNG: one
    located error each (a missing frame used to shift RGB against depth silently)."""
    from PIL import Image

    from foonkit.errors import InputError
    from foonkit.io.recording import Recording

    rec = tmp_path / "rec"
    shutil.copytree(DEMO, rec)
    (rec / "rgb" / "000005.png").unlink()
    with pytest.raises(InputError, match="frame 5 is missing"):
        Recording(rec)
    shutil.copy(DEMO / "rgb" / "000005.png", rec / "rgb" / "000005.png")
    (rec / "masks" / "000007.png").unlink()
    with pytest.raises(InputError, match="masks"):
        Recording(rec)
    shutil.rmtree(rec / "masks")
    recording = Recording(rec)
    Image.fromarray(np.zeros((10, 10), np.uint16)).save(rec / "depth" / "000002.png")
    with pytest.raises(InputError, match="frame 2's depth image is 10x10, camera.json says"):
        recording.depth(2)
    Image.fromarray(np.zeros((240, 320, 3), np.uint8)).save(rec / "depth" / "000003.png")
    with pytest.raises(InputError, match="16-bit single-channel depth"):
        recording.depth(3)
    Image.fromarray(np.zeros((240, 320), np.float32)).save(rec / "depth" / "000004.tiff")
    os.replace(rec / "depth" / "000004.tiff", rec / "depth" / "000004.png")
    with pytest.raises(InputError, match="16-bit single-channel depth"):
        recording.depth(4)
    (rec / "rgb" / "000006.png").write_bytes(png_header(30000, 30000))
    with pytest.raises(InputError, match="larger than foonkit decodes|frame 6 is 30000x30000"):
        recording.rgb(6)
    assert recording.rgb(0).shape == (240, 320, 3) and recording.depth(0).dtype == np.float32
