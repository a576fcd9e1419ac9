"""The fuzz suite: hostile versions of every file kind foonkit reads, run through the commands
that read them. Whatever the input, foonkit must answer with exit 0, 1 or 2, never a traceback
or an internal error, and on failure leave no output (nor a hidden temporary) behind.

Inputs are the bundled valid files of every kind in ``tests/hardening/corpus/`` (and the
reproducers of what the fuzzer found, ``corpus/found/``), mutated by Hypothesis: bytes flipped,
cut or repeated; JSON and YAML values replaced by hostile ones (wrong types, NaN, huge or deep
values, 2^64), keys removed, added or given twice; lines of text deleted, repeated or replaced;
or random bytes. Runs are derandomised with a fixed example budget and a deadline per example,
so CI takes about a minute and fails the same way every time.
"""

from __future__ import annotations

import contextlib
import io
import json
import shutil
import tempfile
from pathlib import Path

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from tests.hardening.hostile import DEMO, SIDE_TABLE

CORPUS = Path(__file__).parent / "corpus"
DETECTIONS = CORPUS / "detections" / "segments.json"

#: file kind -> (suffix written, commands run: "{in}" is the input, "{out}" an output path)
COMMANDS = {
    "plan": ([["validate", "{in}"], ["convert", "{in}", "-o", "{out}.txt"], ["info", "{in}"]]),
    "network": ([["validate", "--all-cycles", "{in}"], ["merge", "{in}", "-o", "{out}.json"]]),
    "foon_text": ([["validate", "{in}"], ["convert", "{in}", "-o", "{out}.json"]]),
    "foon_json": ([["validate", "{in}"], ["convert", "{in}", "-o", "{out}.json"]]),
    "domain": (
        [["validate", "{in}"], ["build", str(DETECTIONS), "--domain", "{in}", "-o", "{out}.json"]]
    ),
    "detections": ([["validate", "{in}"], ["build", "{in}", "-o", "{out}.json"]]),
    "ikea_json": ([["build", "{in}", "-o", "{out}"]]),
    "ikea_csv": ([["build", "{in}", "-o", "{out}.json"]]),
    "kitchen": (
        [
            [
                "retrieve",
                str(CORPUS / "plan" / "pour_water.json"),
                "--goal",
                "bowl",
                "--kitchen",
                "{in}",
                "-o",
                "{out}.json",
            ]
        ]
    ),  # fmt: skip
    "scene": ([["validate", "{in}"]]),
    "program": ([["validate", "{in}"], ["execute", "{in}", "--sim", "dryrun", "-o", "{out}.json"]]),
    "trace": ([["validate", "{in}"]]),
    "motion": ([["validate", "{in}"]]),
    "recording_camera": [],  # read by foonkit.io.recording (no command reads it yet)
    "recording_frame": [],
}


#: commands whose exit 1 is a finding with its report written (validate prints it; execute
#: writes the trace of the unit that failed): every other failure leaves no output
REPORTING = {"validate", "execute"}


def seeds(kind: str) -> list[Path]:
    files = sorted((CORPUS / kind).iterdir())
    assert files, f"no seed files for {kind}"
    return files


def found() -> list[Path]:
    folder = CORPUS / "found"
    return sorted(folder.iterdir()) if folder.is_dir() else []


# --------------------------------------------------------------------------- running


def run(args: list[str]) -> tuple[int, str, str]:
    """``foonkit ARGS`` in this process: exit code, stdout, stderr."""
    from foonkit.cli import main

    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main(args)
    return code, out.getvalue(), err.getvalue()


def check_recording(kind: str, data: bytes, name: str, tmp: Path, valid: bool = False) -> None:
    """A recording of three demo frames with a hostile camera.json or frame PNG: opening it and
    reading every frame gives arrays or an ``InputError``, nothing else."""
    from foonkit.errors import FoonkitError
    from foonkit.io.recording import Recording

    rec = tmp / "rec"
    for folder in ("rgb", "depth", "masks"):
        (rec / folder).mkdir(parents=True)
        for i in range(3):
            shutil.copy(DEMO / folder / f"{i:06d}.png", rec / folder / f"{i:06d}.png")
    shutil.copy(DEMO / "camera.json", rec / "camera.json")
    if kind == "recording_camera":
        (rec / "camera.json").write_bytes(data)
    else:
        (rec / name.removesuffix(".png") / "000001.png").write_bytes(data)
    try:
        recording = Recording(rec)
        for i in range(len(recording)):
            recording.rgb(i), recording.depth(i), recording.mask(i)
    except FoonkitError as exc:
        assert not valid, str(exc)
        assert str(exc) and "\n" not in str(exc), str(exc)


def check_commands(kind: str, data: bytes, name: str, valid: bool = False) -> None:
    """Write ``data`` as a file of ``kind`` and run its commands; assert foonkit's promises
    (and, with ``valid``, that every command succeeds)."""
    with tempfile.TemporaryDirectory(prefix="foonkit-fuzz-") as tmp:
        tmp = Path(tmp)
        if kind.startswith("recording_"):
            return check_recording(kind, data, name, tmp, valid)
        where = tmp
        if kind == "scene":  # a scene names files in its folder: give it the furniture's
            where = tmp / "scene"
            shutil.copytree(SIDE_TABLE, where)
        path = where / name
        path.write_bytes(data)
        outputs = tmp / "outputs"
        outputs.mkdir()
        for template in COMMANDS[kind]:
            out = outputs / "result"
            args = [a.replace("{in}", str(path)).replace("{out}", str(out))
                    .replace("{rec}", str(where)) for a in template]  # fmt: skip
            code, stdout, stderr = run(args)
            context = (
                f"foonkit {' '.join(args)} -> {code}\nout: {stdout[-800:]}\nerr: {stderr[-800:]}"
            )
            assert code in ((0,) if valid else (0, 1, 2)), context
            assert "internal error" not in stderr and "Traceback" not in stderr, context
            if code == 2 or (code == 1 and args[0] not in REPORTING):
                left = sorted(p.name for p in outputs.iterdir())
                assert left == [], f"output left after a failure: {left}\n{context}"
            errors = [line for line in stderr.splitlines() if line.startswith("error:")]
            assert len(errors) <= 1, context
            for item in outputs.iterdir():  # start the next command from nothing
                shutil.rmtree(item) if item.is_dir() else item.unlink()


# --------------------------------------------------------------------------- mutations

HOSTILE_VALUES = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(-(2**70), 2**70),
    st.sampled_from([0, -1, 2**31, 2**53 + 1, 2**63, 10**400]),
    st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=12),
    st.sampled_from(["", "\x00", "../../etc/passwd", "/dev/zero", "a" * 5000, "\u202e", "NaN"]),
    st.integers(1, 300).map(lambda depth: json.loads("[" * depth + "]" * depth)),
    st.lists(st.integers(), max_size=4),
    st.dictionaries(st.text(max_size=4), st.integers(), max_size=3),
)


def tweaked(value):
    """A strategy for a hostile value of the same JSON type as ``value``."""
    if isinstance(value, bool):
        return st.just(not value)
    if isinstance(value, int):
        return st.one_of(st.integers(-3, 3), st.integers(-(2**53), 2**53), st.just(value + 1))
    if isinstance(value, float):
        return st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.just(-value))
    if isinstance(value, str):
        return st.one_of(st.text(max_size=8), st.sampled_from(["", " ", "o1", "a1", "u1", "NA",
                         "pick up leg", "#", "leg#0", "[", "x" * 300, value + value]))  # fmt: skip
    if isinstance(value, list):
        return st.one_of(st.just([]), st.just(value[::-1]), st.just(value + value[:1]),
                         st.just(value[1:]))  # fmt: skip
    if isinstance(value, dict):
        return st.one_of(st.just({}), st.just(dict(list(value.items())[1:])))
    return HOSTILE_VALUES


def paths_in(data, prefix=()):
    """Every (container path, key) in a JSON value, in a fixed order."""
    out = []
    if isinstance(data, dict):
        for key, value in data.items():
            out.append((prefix, key))
            out += paths_in(value, (*prefix, key))
    elif isinstance(data, list):
        for i, value in enumerate(data):
            out.append((prefix, i))
            out += paths_in(value, (*prefix, i))
    return out


def at(data, path):
    for key in path:
        data = data[key]
    return data


@st.composite
def mutated_tree(draw, data):
    """A JSON-like value with a few of its values replaced, removed or added."""
    data = json.loads(json.dumps(data))
    for _ in range(draw(st.integers(1, 3))):
        places = paths_in(data)
        if not places:
            return draw(HOSTILE_VALUES)
        prefix, key = places[draw(st.integers(0, len(places) - 1))]
        container = at(data, prefix)
        action = draw(st.sampled_from(["tweak", "tweak", "tweak", "replace", "remove", "add"]))
        if action == "tweak":  # a value of the same type: gets past the schema, into the checks
            container[key] = draw(tweaked(container[key]))
        elif action == "replace":
            container[key] = draw(HOSTILE_VALUES)
        elif action == "remove":
            del container[key]
        elif isinstance(container, dict):
            container[draw(st.sampled_from(["extra", "kind", "id", "units", "label"]))] = draw(
                HOSTILE_VALUES
            )
        else:
            container.insert(key, draw(HOSTILE_VALUES))
    return data


#: bytes a mutation inserts
INSERTED = [b"\x00", b"\xff\xfe", b'"', b"{", b"[", b"\t" * 300, b"\r", b"\n//\n", b"NaN", b"1e999",
            b"-", b"*"]  # fmt: skip


@st.composite
def mutated_bytes(draw, raw: bytes):
    """``raw`` with a few bytes flipped, cut, repeated or inserted."""
    data = bytearray(raw)
    for _ in range(draw(st.integers(1, 4))):
        if not data:
            break
        i = draw(st.integers(0, len(data) - 1))
        op = draw(st.sampled_from(["flip", "cut", "repeat", "insert", "truncate"]))
        if op == "flip":
            data[i] = draw(st.integers(0, 255))
        elif op == "cut":
            del data[i : i + draw(st.integers(1, 64))]
        elif op == "repeat":
            data[i:i] = data[i : i + draw(st.integers(1, 200))] * draw(st.integers(2, 50))
        elif op == "insert":
            data[i:i] = draw(st.sampled_from(INSERTED))
        else:
            del data[i:]
    return bytes(data)


@st.composite
def mutated_lines(draw, raw: bytes):
    """Text with lines deleted, repeated or replaced by hostile ones."""
    lines = raw.decode("utf-8").split("\n")
    for _ in range(draw(st.integers(1, 4))):
        i = draw(st.integers(0, max(len(lines) - 1, 0)))
        op = draw(st.sampled_from(["delete", "repeat", "replace"]))
        if op == "delete" and lines:
            del lines[i]
        elif op == "repeat" and lines:
            lines[i:i] = [lines[i]] * draw(st.integers(2, 30))
        else:
            hostile = draw(st.sampled_from(["O", "S", "M", "//", "O\t", "M\tx\t<", "O1\tx\t7",
                                            "S\t[", "M\tpour\t1:00\t2:00\trobot\tnan", "\t" * 50,
                                            "x" * 10_000, "a,b,c", ",,,,", '"', "O\t" + "x" * 300,
                                            "Lack_Side_Table/1,0,5,NA,{}"]))  # fmt: skip
            lines.insert(i, hostile)
    return "\n".join(lines).encode("utf-8")


@st.composite
def hostile_input(draw, kind: str):
    """(bytes, file name) of a hostile file of ``kind``."""
    seed = draw(st.sampled_from(seeds(kind)))
    raw = seed.read_bytes()
    how = draw(st.sampled_from(["structure", "structure", "bytes", "random"]))
    if how == "random":
        return draw(st.binary(max_size=400)), seed.name
    if how == "bytes":
        return draw(mutated_bytes(raw)), seed.name
    if seed.suffix == ".json":
        tree = draw(mutated_tree(json.loads(raw)))
        text = json.dumps(tree, allow_nan=True)
        if draw(st.booleans()) and text.startswith("{") and len(text) > 2:
            text = '{"kind": "plan", ' + text[1:]  # a key given twice, or a kind it is not
        return text.encode("utf-8"), seed.name
    if seed.suffix == ".png":
        return draw(mutated_bytes(raw)), seed.name
    if seed.suffix in (".yaml", ".yml"):
        tree = draw(mutated_tree(yaml.safe_load(raw)))
        return yaml.safe_dump(tree, allow_unicode=True).encode("utf-8"), seed.name
    return draw(mutated_lines(raw)), seed.name


#: examples per kind: about a minute in all on the CI machine
BUDGET = {
    "plan": 40,
    "network": 15,
    "foon_text": 40,
    "foon_json": 30,
    "domain": 25,
    "detections": 25,
    "ikea_json": 30,
    "ikea_csv": 30,
    "kitchen": 25,
    "scene": 20,
    "program": 20,
    "trace": 15,
    "motion": 15,
    "recording_camera": 25,
    "recording_frame": 25,
}


@pytest.mark.parametrize("kind", sorted(BUDGET))
def test_hostile_files(kind):
    @settings(
        max_examples=BUDGET[kind],
        derandomize=True,
        deadline=10_000,
        database=None,
        suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
        print_blob=True,
    )
    @given(hostile_input(kind))
    def fuzz(example):
        data, name = example
        check_commands(kind, data, name)

    fuzz()


@pytest.mark.parametrize(
    "kind, path",
    [(kind, path) for kind in sorted(COMMANDS) for path in seeds(kind)],
    ids=lambda v: v if isinstance(v, str) else v.name,
)
def test_the_corpus_is_valid_input(kind, path):
    """Every seed is valid input of its kind: each of its commands succeeds on it, so the
    mutations start from files foonkit accepts."""
    check_commands(kind, path.read_bytes(), path.name, valid=True)


@pytest.mark.parametrize("path", found(), ids=lambda p: p.name)
def test_what_the_fuzzer_found_stays_fixed(path):
    """Reproducers of the internal errors the fuzzer found (``corpus/found/KIND--NAME``)."""
    kind, _, name = path.name.partition("--")
    check_commands(kind, path.read_bytes(), name)
