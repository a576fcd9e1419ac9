"""All-or-nothing outputs: a failure (bad input, full disk, kill -9) leaves nothing, names that
collide are errors, a second writer of one output fails, a killed run's temporaries are cleaned
by the next run."""

from __future__ import annotations

import os
import signal
import subprocess
import time

import pytest

from foonkit.errors import InputError
from foonkit.io.atomic import atomic_path, clean_stale, staged_directory, write_text_atomic
from tests.hardening.hostile import (
    SIDE_TABLE_RUN,
    annotations,
    command,
    foonkit,
    gt_segments,
    hidden,
    one_line_error,
    write_json,
)


def many_videos(n: int, bad: int | None = None) -> dict:
    videos = {f"Lack_Side_Table/{i:04d}": list(SIDE_TABLE_RUN) for i in range(n)}
    if bad is not None:  # a video of no known furniture: its build fails (no domain)
        videos = {
            (f"Unknown/{i:04d}" if i == bad else k): v for i, (k, v) in enumerate(videos.items())
        }
    return gt_segments(videos)


def test_a_multi_video_build_that_fails_midway_leaves_nothing(cli, tmp_path):
    gt = write_json(tmp_path / "gt.json", many_videos(6, bad=4))
    res = cli("build", gt, "-o", tmp_path / "plans")
    assert res.code == 2 and one_line_error(res.err), res
    assert not (tmp_path / "plans").exists() and hidden(tmp_path) == []


def test_a_multi_video_build_on_a_full_disk_leaves_nothing(tmp_path):
    gt = write_json(tmp_path / "gt.json", many_videos(20))
    res = foonkit("build", gt, "-o", tmp_path / "plans", file_bytes=1000)
    assert res.returncode == 2 and one_line_error(res.stderr), res.stderr
    assert "cannot write the output" in res.stderr
    assert not (tmp_path / "plans").exists() and hidden(tmp_path) == []
    assert foonkit("build", gt, "-o", tmp_path / "plans").returncode == 0
    assert len(list((tmp_path / "plans").rglob("*.json"))) == 20


def test_a_full_disk_on_convert_and_synth_is_one_line(tmp_path):
    from tests.hardening.hostile import PLAN

    res = foonkit("convert", PLAN, "-o", tmp_path / "out.json", file_bytes=100)
    assert res.returncode == 2 and one_line_error(res.stderr), res.stderr
    assert not (tmp_path / "out.json").exists() and hidden(tmp_path) == []
    res = foonkit("synth", "-o", tmp_path / "rec", "--size", "32x24", "--fps", "2",
                  file_bytes=20_000)  # fmt: skip
    assert res.returncode == 2 and one_line_error(res.stderr), res.stderr
    assert not (tmp_path / "rec").exists() and hidden(tmp_path) == []


def test_videos_that_map_to_one_file_are_an_error(cli, tmp_path):
    gt = many_videos(1)
    gt["database"]["Lack_Side_Table\\0000"] = gt["database"]["Lack_Side_Table/0000"]
    res = cli("build", write_json(tmp_path / "gt.json", gt), "-o", tmp_path / "plans")
    assert res.code == 2 and "would both be written to" in res.err, res
    assert not (tmp_path / "plans").exists()


def test_a_repeated_video_name_is_an_error_or_a_warning(cli, tmp_path):
    body = {k: v for k, v in annotations().items() if k not in ("kind", "schema_version", "source")}
    doc = {"kind": "detections", "schema_version": "1.0", "recordings": [body, body]}
    res = cli("build", write_json(tmp_path / "det.json", doc), "-o", tmp_path / "plans")
    assert res.code == 1 and "FK418" in res.err and "recording 0" in res.err, res
    # a JSON object that names one video twice: the last counts, and the reader says so
    text = '{"database": {"V": {"annotation": []}, "Lack_Side_Table/0001": {"annotation": ['
    text += '{"label": "pick up leg", "segment": [0, 30]}]}, "V": {"annotation": []}}}'
    (tmp_path / "gt.json").write_text(text)
    res = cli(
        "build", tmp_path / "gt.json", "-o", tmp_path / "out", "--domain", "ikea_lack_side_table"
    )
    assert "FK020" in res.err and "key 'V' is given twice" in res.err, res


def test_staging_never_replaces_what_appeared_meanwhile(tmp_path):
    target = tmp_path / "out"
    with pytest.raises(InputError, match="appeared while foonkit was writing"):
        with staged_directory(target) as stage:
            (stage / "new.txt").write_text("new")
            target.mkdir()
            (target / "theirs.txt").write_text("theirs")
    assert [p.name for p in target.iterdir()] == ["theirs.txt"] and hidden(tmp_path) == []
    with pytest.raises(InputError, match="appeared while foonkit was writing"):
        with atomic_path(tmp_path / "plan.json", replace=False) as tmp:
            tmp.write_text("new")
            (tmp_path / "plan.json").write_text("theirs")
    assert (tmp_path / "plan.json").read_text() == "theirs" and hidden(tmp_path) == []


def test_overwriting_a_folder_keeps_the_old_one_until_the_new_one_is_complete(tmp_path):
    target = tmp_path / "out"
    target.mkdir()
    (target / "old.txt").write_text("old")
    with pytest.raises(RuntimeError):
        with staged_directory(target, overwrite=True) as stage:
            (stage / "new.txt").write_text("new")
            raise RuntimeError("fails midway")
    assert [p.name for p in target.iterdir()] == ["old.txt"]
    with staged_directory(target, overwrite=True) as stage:
        (stage / "new.txt").write_text("new")
    assert [p.name for p in target.iterdir()] == ["new.txt"] and hidden(tmp_path) == []


def _wait_for_stage(folder, timeout=60):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        staged = [p for p in folder.iterdir() if p.name.endswith(".partial")]
        if staged:
            return staged[0]
        time.sleep(0.05)
    raise AssertionError("the writer made no staging folder")


@pytest.mark.parametrize("overwrite", [False, True])
def test_a_second_writer_of_one_output_fails(tmp_path, overwrite):
    """Two synth runs to one -o: the second fails at once, the first writes its recording."""
    extra = ["--overwrite"] if overwrite else []
    # long enough (about 7 s here) that the first is still writing when the second has
    # started, on a loaded machine too (at 32 x 24 it wrote in 0.7 s, and once finished first)
    args = ["synth", "-o", tmp_path / "rec", "--size", "128x96", "--fps", "16", *extra]
    first = subprocess.Popen(command(*args), stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    try:
        _wait_for_stage(tmp_path)
        second = foonkit(*args)
        assert second.returncode == 2 and "another foonkit run is writing" in second.stderr
        assert first.wait(120) == 0, first.stderr.read()
    finally:
        first.kill()
    assert (tmp_path / "rec" / "plan.json").is_file() and hidden(tmp_path) == []


def test_a_killed_runs_temporaries_are_cleaned_by_the_next_run(tmp_path):
    args = ["synth", "-o", tmp_path / "rec", "--size", "32x24", "--fps", "4"]
    first = subprocess.Popen(command(*args), stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    stage = _wait_for_stage(tmp_path)
    os.kill(first.pid, signal.SIGKILL)
    first.wait(30)
    assert stage.exists()  # what kill -9 leaves
    assert foonkit(*args).returncode == 0
    assert not stage.exists() and hidden(tmp_path) == []


def test_stale_temporary_files_are_removed_and_live_ones_kept(tmp_path):
    target = tmp_path / "plan.json"
    stale = tmp_path / ".plan.json.abc123.tmp"
    stale.write_text("left by a killed run")
    with atomic_path(target) as tmp:  # holds its own temporary's lock meanwhile
        assert not stale.exists() and tmp.exists()
        assert clean_stale(target) == []  # the live one is kept
        tmp.write_text("{}")
    write_text_atomic(target, "{}\n")
    assert target.read_text() == "{}\n" and hidden(tmp_path) == []
