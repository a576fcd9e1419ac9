"""Scene checks: the rules a schema cannot express (files that must exist, part ids the
furniture declares, non-empty ranges, unique names)."""

from __future__ import annotations

import json
from pathlib import Path

from ..diagnostics import Diagnostic, diag
from ..diagnostics import json_pointer as pointer
from ..schema.scene import Scene


def check_scene(scene: Scene, *, path: str = "", folder: Path | None = None) -> list[Diagnostic]:
    """Scene rules (the scene checker of the kinds table); file names resolve in ``folder``
    (the scene file's folder)."""
    folder = folder if folder is not None else (Path(path).parent if path else Path("."))
    out: list[Diagnostic] = []
    where = {"path": path}

    # the furniture file and the part ids it declares
    furniture_path = folder / scene.furniture.parts_file
    declared: set[str] | None = None
    try:
        furniture = json.loads(furniture_path.read_text(encoding="utf-8"))
        declared = {p["id"] for p in furniture["parts"]}
        for name, model in furniture["models"].items():
            for key in ("mesh", "urdf"):
                if not (furniture_path.parent / model[key]).is_file():
                    out.append(
                        diag(
                            "FK501",
                            f"part model {name!r}: {key} file {model[key]!r} not found next to "
                            f"{furniture_path}",
                            pointer="/furniture/parts_file",
                            **where,
                        )
                    )
    except (OSError, ValueError, KeyError, TypeError) as exc:
        reason = "not found" if isinstance(exc, FileNotFoundError) else f"unreadable ({exc!r})"
        out.append(
            diag(
                "FK501",
                f"furniture file {scene.furniture.parts_file!r} {reason} (looked in {folder})",
                pointer="/furniture/parts_file",
                **where,
            )
        )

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
