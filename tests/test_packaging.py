"""The split layout installs as one package, in a built wheel as in the editable install."""

import subprocess
import sys
import zipfile
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def test_editable_install_maps_backend_folders():
    import foonkit.executors
    import foonkit.recognizers

    assert Path(foonkit.recognizers.__file__).parent == REPO / "recognizers"
    assert Path(foonkit.executors.__file__).parent == REPO / "executors"


def test_built_wheel_holds_and_imports_the_backends(tmp_path):
    subprocess.run(
        [
            sys.executable,
            "-m",
            "pip",
            "wheel",
            "--no-deps",
            "--no-build-isolation",
            "-q",
            "-w",
            str(tmp_path / "dist"),
            str(REPO),
        ],
        check=True,
        capture_output=True,
        text=True,
    )
    wheel = next((tmp_path / "dist").glob("foonkit-*.whl"))
    with zipfile.ZipFile(wheel) as zf:
        names = zf.namelist()
        zf.extractall(tmp_path / "site")
    assert "foonkit/recognizers/__init__.py" in names
    assert "foonkit/executors/__init__.py" in names
    assert not any(n.startswith(("recognizers/", "executors/")) for n in names)
    shipped = {n for n in names if n.startswith("foonkit/domains/") and n.endswith(".yaml")}
    assert len(shipped) == 4, shipped
    code = (
        "import sys; sys.path.insert(0, sys.argv[1]);"
        "import foonkit, foonkit.recognizers, foonkit.executors, foonkit.cli;"
        "from foonkit.domains import load_domain; load_domain('ikea_lack_side_table');"
        "assert foonkit.recognizers.__file__.startswith(sys.argv[1]), foonkit.recognizers.__file__;"
        "print('ok')"
    )
    out = subprocess.run(
        [sys.executable, "-c", code, str(tmp_path / "site")],
        capture_output=True,
        text=True,
        cwd=tmp_path,
    )
    assert out.returncode == 0 and out.stdout.strip() == "ok", out.stderr
