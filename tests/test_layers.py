"""The layers of foonkit, enforced: a module imports only from its own layer or the layers below.

The contract reads every import statically (also imports inside functions and under
``TYPE_CHECKING``), in ``foonkit/`` and in the backend folders installed as
``foonkit.recognizers`` and ``foonkit.executors``. Layers, top to bottom; a ``|`` group holds
independent siblings (they must not import each other), a ``:`` group siblings that may.
"""

from __future__ import annotations

import ast
import sys
from dataclasses import dataclass
from pathlib import Path

from tests.support import REPO

LAYERS = [
    "__main__",
    "cli",
    "commands",
    "pipeline",
    "recognizers | executors",
    "synth | compile",
    "viz",
    "metrics",
    "decode",
    "domains",
    "check",
    "io",
    "graph",
    "schema : diagnostics : errors : geometry : camera : ids : masks : resources : plugins",
]

#: where each top-level part of the foonkit namespace lives in the checkout
FOLDERS = {"foonkit": REPO / "foonkit", "foonkit.recognizers": REPO / "recognizers",
           "foonkit.executors": REPO / "executors"}  # fmt: skip


def layer_table(layers: list[str]) -> dict[str, tuple[int, bool]]:
    """Part name -> (layer index from the top, whether its siblings are independent)."""
    table = {}
    for i, layer in enumerate(layers):
        independent = "|" in layer
        for name in layer.replace("|", ":").split(":"):
            table[name.strip()] = (i, independent)
    return table


def modules(folders: dict[str, Path]) -> dict[str, Path]:
    """Module name -> file for every Python file of the namespace."""
    out = {}
    for package, folder in folders.items():
        for path in sorted(folder.rglob("*.py")):
            parts = list(path.relative_to(folder).with_suffix("").parts)
            if "__pycache__" in parts:
                continue
            if parts[-1] == "__init__":
                parts = parts[:-1]
            out[".".join([package, *parts])] = path
    return out


def imports_of(name: str, path: Path, is_package: bool) -> list[tuple[str, int]]:
    """(imported foonkit module, line) for every import in the file, relative ones resolved."""
    tree = ast.parse(path.read_text(encoding="utf-8"), str(path))
    package = name if is_package else name.rpartition(".")[0]
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found += [(alias.name, node.lineno) for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[: len(base) - node.level + 1]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            found.append((target, node.lineno))
            found += [(f"{target}.{alias.name}", node.lineno) for alias in node.names]
    return [(t, line) for t, line in found if t == "foonkit" or t.startswith("foonkit.")]


def part_of(module: str) -> str | None:
    """The layer part of a module (``foonkit.check.load`` -> ``check``); None for the root."""
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else None


@dataclass
class Violation:
    module: str
    imported: str
    where: str

    def __str__(self) -> str:
        return f"{self.where}: {self.module} imports {self.imported}"


def violations(folders: dict[str, Path], layers: list[str]) -> list[Violation]:
    table = layer_table(layers)
    found = modules(folders)
    out = []
    for name, path in found.items():
        mine = part_of(name)
        if mine is None:
            continue
        if mine not in table:
            out.append(Violation(name, "(no layer)", f"{path}: add '{mine}' to LAYERS"))
            continue
        my_layer, independent = table[mine]
        for target, line in imports_of(name, path, path.name == "__init__.py"):
            theirs = part_of(target)
            if theirs is None or theirs == mine or theirs not in table:
                continue
            their_layer, _ = table[theirs]
            if their_layer < my_layer or (their_layer == my_layer and independent):
                where = path.relative_to(REPO) if path.is_relative_to(REPO) else path
                out.append(Violation(name, target, f"{where}:{line}"))
    return out


def test_every_part_of_foonkit_has_a_layer():
    table = layer_table(LAYERS)
    parts = {part_of(m) for m in modules(FOLDERS)} - {None}
    assert parts <= set(table), sorted(parts - set(table))


def test_no_module_imports_a_layer_above_it():
    found = violations(FOLDERS, LAYERS)
    assert not found, "\n".join(map(str, found))


def test_the_check_finds_a_reversed_import(tmp_path):
    """The contract can fail: a core module importing a stage, even inside a function, and a
    recognizer importing an executor (independent siblings) are both reported."""
    pkg = tmp_path / "foonkit"
    (pkg / "schema").mkdir(parents=True)
    (pkg / "io").mkdir()
    (pkg / "__init__.py").write_text("")
    (pkg / "io" / "__init__.py").write_text("")
    (pkg / "schema" / "__init__.py").write_text(
        "def f():\n    from ..io import reader  # dodging a cycle\n"
    )
    backends = tmp_path / "recognizers"
    backends.mkdir()
    (backends / "__init__.py").write_text("from foonkit.executors import dryrun\n")
    found = violations({"foonkit": pkg, "foonkit.recognizers": backends}, LAYERS)
    assert {(v.module, v.imported) for v in found} >= {
        ("foonkit.schema", "foonkit.io"),
        ("foonkit.recognizers", "foonkit.executors.dryrun"),
    }


def test_build_calls_go_down_the_layers(cli, tmp_path):
    """Follow every call ``foonkit build annotations.json`` makes between foonkit's parts: each
    goes to the same layer or a lower one, never back up."""
    table = layer_table(LAYERS)
    files = {str(path): name for name, path in modules(FOLDERS).items()}
    calls: set[tuple[str, str]] = set()

    def part(frame):
        name = files.get(frame.f_code.co_filename)
        return part_of(name) if name else None

    def profile(frame, event, arg):
        if event == "call" and frame.f_back is not None:
            callee, caller = part(frame), part(frame.f_back)
            if callee and caller and callee != caller:
                calls.add((caller, callee))

    annotations = REPO / "examples" / "ikea" / "demo" / "annotations.json"
    cli("build", annotations, "-o", tmp_path / "warm.json")  # imports and kernels load first
    sys.setprofile(profile)
    try:
        res = cli("build", annotations, "-o", tmp_path / "plan.json")
    finally:
        sys.setprofile(None)
    assert res.code == 0, res
    upward = sorted((a, b) for a, b in calls if table[b][0] < table[a][0])
    assert not upward, upward
    assert ("commands", "check") in calls and ("commands", "decode") in calls
    print("build call edges between layers:", len(calls), sorted(calls))
