"""Scene checks: the rules a schema cannot express (files that must exist inside the scene's
and the furniture's folders, part ids the furniture declares, finite numbers, non-empty
ranges, unique names)."""

from __future__ import annotations

import math
from pathlib import Path

from ..diagnostics import Diagnostic, diag
from ..diagnostics import json_pointer as pointer
from ..errors import InputError
from ..io.jsonfile import read_json
from ..io.paths import inside
from ..io.quote import found_text
from ..io.urdf import urdf_meshes
from ..schema.scene import Scene


def _furniture_parts(folder: Path, name: str) -> tuple[set[str] | None, list[tuple[str, str]]]:
    """The part ids the furniture file ``name`` (in ``folder``) declares, and (code, message)
    for what is wrong with it or the files it names. Messages name files, never their text."""
    path, outside = inside(folder, name)
    if outside is not None:
        return None, [("FK511", f"furniture file {outside}")]
    if not path.is_file():
        return None, [
            ("FK501", f"furniture file {found_text(name)} not found (looked in {folder})")
        ]
    data, problems = read_json(path)
    errors = [p for p in problems if p.is_error]
    if errors:
        return None, [("FK501", f"furniture file {found_text(name)}: {errors[0].message}")]
    try:
        declared = {p["id"] for p in data["parts"]}
        models = {str(k): v for k, v in data["models"].items()}
        files = [(m, key, model[key]) for m, model in models.items() for key in ("mesh", "urdf")]
    except (KeyError, TypeError, AttributeError):
        message = (
            f"furniture file {found_text(name)} is not a furniture file "
            "(expected 'parts' with ids and 'models' with mesh and urdf)"
        )
        return None, [("FK501", message)]
    out = []
    for model, key, file_name in files:
        file_path, outside = inside(path.parent, file_name)
        if outside is not None:
            out.append(("FK511", f"part model {found_text(model)}: {key} {outside}"))
        elif not file_path.is_file():
            message = (
                f"part model {found_text(model)}: {key} file {found_text(file_name)} not "
                f"found next to {path}"
            )
            out.append(("FK501", message))
        elif key == "urdf":
            try:
                meshes = urdf_meshes(file_path)
            except InputError as exc:
                message = (
                    f"part model {found_text(model)}: urdf {found_text(file_name)}: {exc.message}"
                )
                out.append(("FK501", message))
                continue
            for mesh in meshes:
                _, outside = inside(file_path.parent, mesh)
                if outside is not None:
                    out.append(("FK511", f"part model {found_text(model)}: URDF mesh {outside}"))
    return declared, out


def _non_finite(scene: Scene, where) -> list[Diagnostic]:
    """FK510 for every number of the scene that is not finite (NaN jitter, infinite sizes)."""
    out = []
    stack = [(scene.model_dump(mode="python"), [])]
    while stack:
        node, at = stack.pop()
        if isinstance(node, dict):
            stack.extend((v, [*at, k]) for k, v in node.items())
        elif isinstance(node, (list, tuple)):
            stack.extend((v, [*at, i]) for i, v in enumerate(node))
        elif isinstance(node, float) and not math.isfinite(node):
            message = f"expected a finite number, found {node!r}"
            out.append(diag("FK510", message, pointer=pointer(at), **where))
    return sorted(out, key=lambda d: d.pointer)


def check_scene(scene: Scene, *, path: str = "", folder: Path | None = None) -> list[Diagnostic]:
    """Scene rules (the scene checker of the kinds table); file names resolve in ``folder``
    (the scene file's folder)."""
    folder = folder if folder is not None else (Path(path).parent if path else Path("."))
    out: list[Diagnostic] = []
    where = {"path": path}

    # the furniture file and the part ids it declares (only files inside their folders)
    declared, problems = _furniture_parts(folder, scene.furniture.parts_file)
    hint = "; 'foonkit synth --allow-outside-files' reads such files"
    for code, message in problems:
        message += hint if code == "FK511" else ""
        out.append(diag(code, message, pointer="/furniture/parts_file", **where))
    out += _non_finite(scene, where)

    seen: set[str] = set()
    for i, part in enumerate(scene.parts):
        at = ["parts", i]
        if part.id in seen:
            out.append(
                diag(
                    "FK505", f"part {part.id!r} listed twice", pointer=pointer(at + ["id"]), **where
                )
            )
        seen.add(part.id)
        if declared is not None and part.id not in declared:
            out.append(
                diag(
                    "FK502",
                    f"part {part.id!r} is not in the furniture; it declares "
                    + ", ".join(sorted(declared)),
                    pointer=pointer(at + ["id"]),
                    **where,
                )
            )
        if part.placement is None and part.placement_range is None:
            out.append(
                diag(
                    "FK503",
                    f"part {part.id!r}: expected 'placement' or 'placement_range'",
                    pointer=pointer(at),
                    **where,
                )
            )
        if part.placement is not None and part.placement.frame != "world":
            out.append(
                diag(
                    "FK508",
                    f"expected frame 'world', found {part.placement.frame!r}",
                    pointer=pointer(at + ["placement", "frame"]),
                    **where,
                )
            )
        r = part.placement_range
        if r is not None:
            for axis, (lo, hi) in enumerate(zip(r.position_min, r.position_max, strict=True)):
                if lo > hi:
                    out.append(
                        diag(
                            "FK504",
                            f"position_min[{axis}] = {lo} is above position_max[{axis}] = {hi}",
                            pointer=pointer(at + ["placement_range", "position_min", axis]),
                            **where,
                        )
                    )
            if r.yaw_min > r.yaw_max:
                out.append(
                    diag(
                        "FK504",
                        f"yaw_min = {r.yaw_min} is above yaw_max = {r.yaw_max}",
                        pointer=pointer(at + ["placement_range", "yaw_min"]),
                        **where,
                    )
                )
    if declared is not None:
        for missing in sorted(declared - seen):
            out.append(
                diag(
                    "FK509",
                    f"furniture part {missing!r} has no placement in the scene",
                    pointer="/parts",
                    **where,
                )
            )

    names: set[str] = set()
    for i, cam in enumerate(scene.cameras):
        at = ["cameras", i]
        if cam.name in names:
            out.append(
                diag(
                    "FK505",
                    f"camera {cam.name!r} listed twice",
                    pointer=pointer(at + ["name"]),
                    **where,
                )
            )
        names.add(cam.name)
        if cam.near >= cam.far:
            out.append(
                diag(
                    "FK506",
                    f"near = {cam.near} is not below far = {cam.far}",
                    pointer=pointer(at + ["near"]),
                    **where,
                )
            )
        k = cam.intrinsics
        if not (0 <= k.cx <= k.width and 0 <= k.cy <= k.height):
            out.append(
                diag(
                    "FK507",
                    f"principal point ({k.cx}, {k.cy}) outside the {k.width}x{k.height} image",
                    pointer=pointer(at + ["intrinsics"]),
                    **where,
                )
            )
        if cam.T_world_camera.frame != "world":
            out.append(
                diag(
                    "FK508",
                    f"expected frame 'world', found {cam.T_world_camera.frame!r}",
                    pointer=pointer(at + ["T_world_camera", "frame"]),
                    **where,
                )
            )
    if scene.robot is not None and scene.robot.base_pose.frame != "world":
        out.append(
            diag(
                "FK508",
                f"expected frame 'world', found {scene.robot.base_pose.frame!r}",
                pointer="/robot/base_pose/frame",
                **where,
            )
        )
    return out
