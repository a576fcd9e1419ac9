"""Bounds (``foonkit.io.limits``): every one a quick one-line error, not minutes, gigabytes or
a crash."""

from __future__ import annotations

import gzip
import json
import threading
import time

import pytest
import yaml

from foonkit.io import limits
from tests.hardening.hostile import (
    DEMO,
    DOMAIN,
    SIDE_TABLE_RUN,
    annotations,
    foonkit,
    gt_segments,
    one_line_error,
    write_json,
)


def billion_laughs(levels: int = 10) -> str:
    lines = ['a0: &a0 ["lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol"]']
    for i in range(1, levels):
        lines.append(f"a{i}: &a{i} [" + ", ".join([f"*a{i - 1}"] * 9) + "]")
    return "\n".join(lines) + "\n"


def test_a_yaml_alias_bomb_stops_before_it_is_built(cli, tmp_path):
    bomb = tmp_path / "bomb.yaml"
    bomb.write_text(billion_laughs())  # 9^10 = 3.5e9 strings once expanded
    started = time.perf_counter()
    res = cli("validate", bomb)
    assert time.perf_counter() - started < 10
    assert res.code == 2 and "FK003" in res.out and "aliases are expanded" in res.out, res
    res = cli("build", DEMO / "annotations.json", "--domain", bomb, "-o", tmp_path / "p.json")
    assert res.code == 2 and one_line_error(res.err), res


def test_yaml_nesting_and_size_are_bounded(cli, tmp_path):
    deep = tmp_path / "deep.yaml"
    deep.write_text("[" * 5000 + "]" * 5000)
    res = cli("validate", deep)
    assert res.code == 2 and f"nesting deeper than {limits.MAX_DEPTH}" in res.out, res
    big = tmp_path / "big.yaml"
    big.write_text("x: " + "a" * (limits.MAX_YAML_BYTES + 1))
    res = cli("validate", big)
    assert res.code == 2 and "larger than foonkit reads" in res.out, res


def test_yaml_types_that_are_not_json_are_refused(cli, tmp_path):
    data = yaml.safe_load(DOMAIN.read_text())
    text = yaml.safe_dump(data) + "extra: !!binary aGVsbG8=\n"
    path = tmp_path / "d.yaml"
    path.write_text(text)
    res = cli("validate", path)
    assert res.code == 2 and "YAML type bytes" in res.out, res
    data["description"] = "2024-01-02"  # a date in YAML: stays the text it is
    path.write_text(yaml.safe_dump(data).replace("'2024-01-02'", "2024-01-02"))
    assert cli("validate", path).code == 0


@pytest.mark.parametrize(
    "text, message",
    [
        ("[" * 100_000 + "]" * 100_000, "nested at most 200 levels"),
        ('{"kind": "plan", "metadata": {"extra": ' + "[" * 300 + "]" * 300 + "}}", "nested"),
        ('{"kind": "plan", "units": [], "n": ' + "9" * 5000 + "}", "an integer of 5000 digits"),
        ('{"kind": "plan", "units": [], "n": 18446744073709551616}', "beyond 2^53"),
        ('{"kind": "plan", "units": [], "n": 9007199254740993}', "beyond 2^53"),  # 16 digits
        ('{"kind": "plan", "units": [], "n": -9999999999999999}', "beyond 2^53"),
    ],
)
def test_json_nesting_and_numbers_are_bounded(cli, tmp_path, text, message):
    path = tmp_path / "plan.json"
    path.write_text(text)
    for args in (("validate", path), ("convert", path, "-o", tmp_path / "out.txt")):
        res = cli(*args)
        assert res.code == 2 and message in res.out + res.err and "internal" not in res.err, res
    assert not (tmp_path / "out.txt").exists()


def test_deep_params_in_a_valid_plan_are_bounded(cli, tmp_path):
    """A plan whose params nest 900 deep: refused on reading (convert used to crash)."""
    plan = json.loads((DEMO / "plan.json").read_text())
    plan["actions"][0]["params"] = {"x": None}
    text = json.dumps(plan).replace('"x": null', '"x": ' + '{"a": ' * 900 + "1" + "}" * 900)
    path = tmp_path / "deep.json"
    path.write_text(text)
    res = cli("convert", path, "-o", tmp_path / "out.json")
    assert res.code == 2 and one_line_error(res.err) and "nested" in res.err, res


def test_files_and_csv_fields_are_bounded(cli, tmp_path):
    header = "case_name,start_timestamp,end_timestamp,pred_label_name,avg_probs_json\n"
    huge = tmp_path / "huge_field.csv"
    huge.write_text(
        header + 'Lack_Side_Table/1,0,9,NA,"' + "x" * (limits.MAX_CSV_FIELD + 10) + '"\n'
    )
    res = cli("build", huge, "-o", tmp_path / "out")
    assert res.code == 2 and one_line_error(res.err) and "huge_field.csv:2" in res.err, res
    res = cli("validate", "/dev/zero")
    assert res.code == 2 and "device" in res.out, res


def test_a_gzip_bomb_is_decompressed_once_and_bounded(tmp_path):
    """A small gzip file that inflates past the bound: one error after one streamed pass."""
    from foonkit.errors import InputError
    from foonkit.io.jsonfile import read_bytes

    bomb = tmp_path / "bomb.csv.gz"
    with gzip.open(bomb, "wb") as handle:
        for _ in range(64):
            handle.write(b"\n" * (1 << 20))  # 64 MiB of newlines in ~64 KiB
    assert bomb.stat().st_size < 200_000
    with pytest.raises(InputError, match="inflates to more than foonkit reads"):
        read_bytes(bomb, limit=8 << 20)
    assert len(read_bytes(bomb, limit=128 << 20)) == 64 << 20


def test_ikea_files_are_read_once(tmp_path):
    """A gzip CSV fed through a FIFO can be read only once: build succeeds, so it reads (and
    decompresses) the file in one pass (it used to read it twice)."""
    import os

    rows = ["case_name,start_timestamp,end_timestamp,pred_label_name,avg_probs_json"]
    for label, start, end in SIDE_TABLE_RUN:
        probs = json.dumps({label: 0.9, "NA": 0.1}).replace('"', '""')
        rows.append(f'Lack_Side_Table/0001,{start},{end},{label},"{probs}"')
    data = gzip.compress(("\n".join(rows) + "\n").encode())
    fifo = tmp_path / "pred.csv.gz"
    os.mkfifo(fifo)

    def feed() -> None:
        with open(fifo, "wb") as handle:
            handle.write(data)

    writer = threading.Thread(target=feed, daemon=True)
    writer.start()
    res = foonkit("build", fifo, "-o", tmp_path / "plan.json", timeout=60)
    writer.join(5)
    assert res.returncode == 0, res.stderr
    assert json.loads((tmp_path / "plan.json").read_text())["units"]


def test_decoder_state_space_is_checked_when_the_domain_is_loaded(cli, tmp_path):
    domain = yaml.safe_load(DOMAIN.read_text())
    domain["objects"]["leg"]["count"] = 60  # 1.27 million domain states
    huge = tmp_path / "huge.yaml"
    huge.write_text(yaml.safe_dump(domain))
    started = time.perf_counter()
    res = cli("validate", huge)
    assert res.code == 1 and "FK419" in res.out and "1,270,752" in res.out, res
    res = cli("build", DEMO / "annotations.json", "--domain", huge, "-o", tmp_path / "p.json")
    assert res.code == 1 and one_line_error(res.err) and "FK419" in res.err, res
    assert time.perf_counter() - started < 10
    domain["objects"]["leg"]["count"] = 1000
    huge.write_text(yaml.safe_dump(domain))
    assert "instances of 'leg'" in cli("validate", huge).out


@pytest.mark.parametrize(
    "args, message",
    [
        (["--size", "100000x100000"], "--size WIDTHxHEIGHT with both in [8, 4096]"),
        (["--size", "8000x8000"], "--size WIDTHxHEIGHT with both in [8, 4096]"),
        (["--size", "4096x4096"], "pixels"),
        (["--min-action-frames", "1000000"], "--min-action-frames in [2, 1000]"),
        (["--fps", "120", "--duration-scale", "90"], "more than 20,000 frames"),
        (["--count", "1000000"], "--count in [1, 10000]"),
        (["--duration-scale", "nan"], "--duration-scale in (0, 100]"),
    ],
)
def test_synth_sizes_and_frame_counts_are_bounded(cli, tmp_path, args, message):
    started = time.perf_counter()
    res = cli("synth", "-o", tmp_path / "rec", *args)
    assert res.code == 2 and one_line_error(res.err) and message in res.err, res
    assert time.perf_counter() - started < 20 and not (tmp_path / "rec").exists()
    assert not list(tmp_path.iterdir())


def test_segment_frames_are_bounded(cli, tmp_path):
    seg = gt_segments({"Lack_Side_Table/0001": [("pick up leg", 0, limits.MAX_FRAME + 1)]})
    res = cli("build", write_json(tmp_path / "gt.json", seg), "-o", tmp_path / "p.json")
    assert res.code == 2 and one_line_error(res.err) and str(limits.MAX_FRAME) in res.err, res
    doc = annotations()
    doc["frames"][-1]["index"] = limits.MAX_FRAME + 1
    res = cli("validate", write_json(tmp_path / "det.json", doc))
    assert res.code == 1 and "FK411" in res.out and "beyond the largest frame" in res.out, res
