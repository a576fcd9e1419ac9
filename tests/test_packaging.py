"""The split layout installs as one package, and foonkit works from a built wheel installed in a
fresh virtual environment, outside the checkout: bundled data through importlib.resources,
backends through entry points (foonkit's own and a third party's)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
import venv
import zipfile
from pathlib import Path

import pytest

from tests.support import REPO


def test_editable_install_maps_backend_folders():
    import foonkit.examples
    import foonkit.executors
    import foonkit.recognizers

    assert Path(foonkit.recognizers.__file__).parent == REPO / "recognizers"
    assert Path(foonkit.executors.__file__).parent == REPO / "executors"
    assert Path(foonkit.examples.__file__).parent == REPO / "examples"


@pytest.fixture(scope="module")
def wheel(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("dist")
    subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "-q",
         "-w", str(out), str(REPO)],
        check=True, capture_output=True, text=True,
    )  # fmt: skip
    return next(out.glob("foonkit-*.whl"))


def test_wheel_holds_the_backends_data_and_entry_points(wheel):
    with zipfile.ZipFile(wheel) as zf:
        names = set(zf.namelist())
        entry_points = next(zf.read(n).decode() for n in names if n.endswith("entry_points.txt"))
    assert {"foonkit/recognizers/__init__.py", "foonkit/executors/__init__.py"} <= names
    assert not any(n.startswith(("recognizers/", "executors/", "examples/")) for n in names)
    assert len({n for n in names if n.startswith("foonkit/domains/") and n.endswith(".yaml")}) == 4
    assert "foonkit/schema_files/plan.schema.json" in names
    assert "foonkit/examples/ikea/demo/annotations.json" in names
    assert "foonkit/examples/ikea/side_table/scene.json" in names
    assert len([n for n in names if n.startswith("foonkit/examples/foon/subgraphs/")]) == 111
    assert not any("__pycache__" in n for n in names)
    assert "annotations = foonkit.recognizers.annotations:AnnotationsRecognizer" in entry_points
    assert "dryrun = foonkit.executors.dryrun:DryRunExecutor" in entry_points


#: left out of the fresh environment: foonkit itself, and the optional ``fast`` extra (numba),
#: so the wheel also runs its numpy decoder, as an install without that extra does
NOT_LINKED = ("foonkit", "__editable__", "_foonkit", "numba", "llvmlite")


def dependencies_only(target: Path) -> Path:
    """A folder of links to this environment's installed packages, without foonkit itself, so
    that a fresh environment can use them without downloading anything."""
    site = Path(next(p for p in sys.path if p.endswith("site-packages")))
    target.mkdir()
    for entry in site.iterdir():
        name = entry.name.lower()
        if name.startswith(NOT_LINKED) or name.endswith(".pth"):
            continue
        (target / entry.name).symlink_to(entry)
    return target


@pytest.fixture(scope="module")
def installed(wheel, tmp_path_factory) -> Path:
    """A fresh venv with the wheel installed; its dependencies come from this environment."""
    root = tmp_path_factory.mktemp("venv")
    env = root / "env"
    venv.EnvBuilder(with_pip=False).create(env)
    python = env / "bin" / "python"
    subprocess.run(
        [sys.executable, "-m", "pip", "--python", str(python), "install", "--no-deps", "-q",
         "--disable-pip-version-check", str(wheel)],
        check=True, capture_output=True, text=True,
    )  # fmt: skip
    site = next((env / "lib").glob("python3*/site-packages"))
    deps = dependencies_only(root / "deps")
    (site / "dependencies.pth").write_text(f"{deps}\n")
    return env


def run(env: Path, *args: str, cwd: Path, extra_path: str | None = None, timeout: int = 300):
    environ = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    if extra_path:
        environ["PYTHONPATH"] = extra_path
    return subprocess.run(
        [str(env / "bin" / "foonkit"), *args], cwd=cwd, capture_output=True, text=True,
        env=environ, timeout=timeout,
    )  # fmt: skip


def test_installed_wheel_runs_the_demo_synth_and_validate_elsewhere(installed, tmp_path):
    where = run(installed, "--help", cwd=tmp_path)
    assert where.returncode == 0, where.stderr
    probe = subprocess.run(
        [str(installed / "bin" / "python"), "-c", "import foonkit; print(foonkit.__file__)"],
        cwd=tmp_path, capture_output=True, text=True,
    )  # fmt: skip
    assert str(installed) in probe.stdout and str(REPO) not in probe.stdout, probe
    demo = run(installed, "demo", "-o", "out", cwd=tmp_path, timeout=900)
    assert demo.returncode == 0, demo.stderr[-2000:]
    assert "result: the robot assembled the table" in demo.stdout, demo.stdout
    plan = tmp_path / "out" / "plan.json"
    assert plan.is_file() and (tmp_path / "out" / "foon" / "whipped_cream_tree.json").is_file()
    check = run(installed, "validate", "--domain", "ikea_lack_side_table", str(plan), cwd=tmp_path)
    assert check.returncode == 0, check.stdout + check.stderr
    synth = run(installed, "synth", "--count", "1", "-o", "ds", "--size", "64x48", "--fps", "3",
                "--duration-scale", "0.4", cwd=tmp_path)  # fmt: skip
    assert synth.returncode == 0, synth.stderr[-2000:]
    assert (tmp_path / "ds" / "splits.json").is_file()
    assert (tmp_path / "ds" / "rec_0000" / "annotations.json").is_file()


THIRD_PARTY = textwrap.dedent(
    '''
    """A recognizer from another distribution: it reports every frame as background."""
    from foonkit.plugins import Recognizer
    from foonkit.schema.detections import ActionScore, Detections, Frame


    class BlankRecognizer(Recognizer):
        name = "blank"
        summary = "sees nothing (a third-party test backend)"

        def recognize(self, recording, *, detections=None, progress=None):
            blank = [ActionScore(label="NA", score=1.0)]
            frames = [Frame(index=i, actions=blank) for i in range(3)]
            return Detections(video="blank", fps=1.0, frames=frames)


    class Unavailable(Recognizer):
        name = "needs-missing"
        summary = "needs a module that is not installed"
        requires = ("a_module_nobody_has",)
        extra = "vision"

        def recognize(self, recording, *, detections=None, progress=None):
            raise AssertionError("never called")
    '''
)


def throwaway_distribution(folder: Path) -> Path:
    """A distribution installed by dropping files on the path: a module and its metadata with
    ``foonkit.recognizers`` entry points."""
    folder.mkdir()
    (folder / "blank_backend.py").write_text(THIRD_PARTY)
    info = folder / "blank_backend-0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: blank-backend\nVersion: 0.1\n")
    (info / "entry_points.txt").write_text(
        "[foonkit.recognizers]\nblank = blank_backend:BlankRecognizer\n"
        "needs-missing = blank_backend:Unavailable\nbroken = blank_backend:NoSuchClass\n"
    )
    return folder


def test_third_party_backend_is_discovered_listed_and_runs(installed, tmp_path):
    extra = str(throwaway_distribution(tmp_path / "thirdparty"))
    listed = run(installed, "recognizers", "--format", "json", cwd=tmp_path, extra_path=extra)
    assert listed.returncode == 0, listed.stderr
    by_name = {b["name"]: b for b in json.loads(listed.stdout)}
    assert by_name["annotations"]["available"] and by_name["annotations"]["distribution"] == (
        "foonkit"
    )
    assert by_name["blank"]["available"] and by_name["blank"]["distribution"] == "blank-backend"
    assert not by_name["needs-missing"]["available"]
    assert "a_module_nobody_has" in by_name["needs-missing"]["reason"]
    assert not by_name["broken"]["available"] and "failed to load" in by_name["broken"]["reason"]
    text = run(installed, "executors", cwd=tmp_path)
    assert text.returncode == 0 and "dryrun" in text.stdout and "ready" in text.stdout
    out = tmp_path / "d.json"
    rec = run(installed, "recognize", str(tmp_path), "-r", "blank", "-o", str(out),
              cwd=tmp_path, extra_path=extra)  # fmt: skip
    assert rec.returncode == 0, rec.stderr
    assert len(json.loads(out.read_text())["frames"]) == 3
    refused = run(installed, "recognize", str(tmp_path), "-r", "needs-missing", "-o", "x.json",
                  cwd=tmp_path, extra_path=extra)  # fmt: skip
    assert refused.returncode == 2 and "pip install 'foonkit[vision]'" in refused.stderr
    assert not (tmp_path / "x.json").exists()
