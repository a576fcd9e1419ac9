"""Make synthetic recordings: sample a scene variant, script the assembly, render, write.

One recording = one seed. Everything random (placements, leg order, timing, camera pose,
part colours, lighting) is drawn from ``numpy.random.default_rng(SeedSequence(seed, ...))``
in a fixed order, so the same scene, options and seed give the same bytes.

Files written (DESIGN.md recording format): ``camera.json``, ``rgb/``, ``depth/``,
``masks/`` (IKEA ASM part-class ids), ``instances/`` with ``instances.json`` (part-instance
ids and the part each id is), ``annotations.json`` (detections document),
``plan.json`` (the true plan) and ``synth.json`` (what the others cannot hold: the seed,
part poses in the world and the hand pose per frame, which parts the hand moves, the
segments, the mask class names).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..camera import PinholeCamera, scene_camera
from ..check.load import raise_first, read_document
from ..errors import InputError
from ..geometry import (
    look_at,
    make_transform,
    matrix_to_pose,
    pose_to_matrix,
    quat_to_matrix,
    rotation_transform,
)
from ..io.atomic import staged_directory
from ..io.furniture import Furniture, load_furniture
from ..io.ikea_asm import ACTION_CLASSES as IKEA_ASM_ACTIONS
from ..io.limits import (
    MAX_MIN_ACTION_FRAMES,
    MAX_SYNTH_COUNT,
    MAX_SYNTH_PIXELS,
    MAX_SYNTH_SIDE,
)
from ..io.paths import inside
from ..io.plan_json import write_plan_json
from ..io.recording import RecordingWriter, write_json
from ..resources import bundled_furniture, default_scene
from ..schema.scene import Scene
from .render import Light, Renderer
from .script import Demonstration, run_script
from .truth import PART_CLASS_NAMES, annotations_document, frame_objects, true_plan

#: Fewest frames of a labelled action: the longest ``min_frames`` of the IKEA domains (the
#: decoder's duration limits), so that low-fps recordings stay decodable.
MIN_ACTION_FRAMES = 10

#: Wood and lacquer colours of IKEA LACK furniture (RGB in [0, 1]).
PALETTE = [
    (0.93, 0.92, 0.88),  # white
    (0.82, 0.70, 0.52),  # birch effect
    (0.30, 0.22, 0.17),  # black-brown
    (0.62, 0.47, 0.32),  # oak effect
    (0.74, 0.18, 0.15),  # red
]


def check_synth_options(
    size: tuple[int, int], fps: float, duration_scale: float, min_action_frames: int
) -> None:
    """The bounds of ``foonkit.io.limits`` on what synth makes (image size, frame rate,
    durations); frames per recording are bounded while the assembly is scripted. Messages
    name the command's options."""
    width, height = size
    if not (8 <= width <= MAX_SYNTH_SIDE and 8 <= height <= MAX_SYNTH_SIDE):
        raise InputError(
            f"expected --size with sides in [8, {MAX_SYNTH_SIDE}], found {width}x{height}"
        )
    if width * height > MAX_SYNTH_PIXELS:
        raise InputError(
            f"expected --size of at most {MAX_SYNTH_PIXELS:,} pixels (2560x1600), found "
            f"{width}x{height}"
        )
    if not (math.isfinite(fps) and 0 < fps <= 120):
        raise InputError(f"expected --fps in (0, 120], found {fps}")
    if not (math.isfinite(duration_scale) and 0 < duration_scale <= 100):
        raise InputError(f"expected --duration-scale in (0, 100], found {duration_scale}")
    if not 2 <= min_action_frames <= MAX_MIN_ACTION_FRAMES:
        raise InputError(
            f"expected --min-action-frames in [2, {MAX_MIN_ACTION_FRAMES}], found "
            f"{min_action_frames}"
        )


def default_scene_path(furniture: str) -> Path:
    """The bundled scene of ``furniture`` (``side_table``, ``coffee_table``)."""
    if not bundled_furniture():
        raise InputError("no bundled furniture is installed; pass --scene SCENE.json")
    return default_scene(furniture)


@dataclass
class Variant:
    """The random choices of one recording."""

    T_world_init: dict[str, np.ndarray]
    camera: PinholeCamera
    light: Light
    colors: dict[str, tuple[float, float, float, float]]
    T_world_hand_rest: np.ndarray


def sample_variant(
    scene: Scene, furniture: Furniture, size: tuple[int, int], rng: np.random.Generator
) -> Variant:
    # placements
    T_world_init = {}
    for sp in scene.parts:
        if sp.placement is not None:
            T_world_init[sp.id] = pose_to_matrix(sp.placement)
        else:
            r = sp.placement_range
            pos = rng.uniform(r.position_min, r.position_max)
            yaw = rng.uniform(r.yaw_min, r.yaw_max)
            T = rotation_transform((0, 0, 1), yaw, pos)
            T[:3, :3] = T[:3, :3] @ quat_to_matrix(r.base_quaternion)
            T_world_init[sp.id] = T
    # camera: the scene's, scaled to the image size, moved within its jitter
    cam = scene.cameras[0]
    T_wc = pose_to_matrix(cam.T_world_camera)
    eye = T_wc[:3, 3] + rng.uniform(-cam.position_jitter, cam.position_jitter, 3)
    if cam.target is not None:
        target = np.asarray(cam.target) + rng.uniform(-cam.target_jitter, cam.target_jitter, 3)
        T_wc = look_at(eye, target)
    else:
        T_wc = T_wc.copy()
        T_wc[:3, 3] = eye
    camera = scene_camera(cam).scaled(*size).with_pose(T_wc)
    # lighting
    lt = scene.lighting
    direction = np.asarray(lt.direction) + rng.uniform(-lt.direction_jitter, lt.direction_jitter, 3)
    direction[2] = abs(direction[2]) + 0.2  # keep the light above the bench
    gain = rng.uniform(1 - lt.intensity_jitter, 1 + lt.intensity_jitter)
    light = Light(
        tuple(float(v) for v in direction),
        tuple(lt.color),
        lt.ambient * gain,
        lt.diffuse * gain,
        lt.specular,
        lt.shadows,
    )
    # colours: one finish for the whole piece, a little jitter per part
    base = np.asarray(PALETTE[rng.integers(len(PALETTE))])
    jitter = scene.randomisation.color_jitter
    colors = {}
    for sp in scene.parts:
        rgb = np.asarray(sp.color[:3]) if sp.color is not None else base
        rgb = np.clip(rgb + rng.uniform(-jitter, jitter, 3), 0.0, 1.0)
        colors[sp.id] = (*(float(v) for v in rgb), 1.0)
    bx, by, _ = scene.workbench.size
    hand_rest = make_transform((0.25 * bx, -0.42 * by, 0.30))
    return Variant(T_world_init, camera, light, colors, hand_rest)


def load_scene(scene_path: Path, allow_outside: bool = False) -> tuple[Scene, Furniture]:
    """The scene and its furniture, checked; with ``allow_outside`` they may name files
    outside their folders (FK511 is then not an error)."""
    doc = read_document(Path(scene_path))
    if allow_outside:
        doc.diagnostics = [d for d in doc.diagnostics if d.code != "FK511"]
    raise_first(doc.diagnostics, "; 'foonkit validate' lists them")
    if doc.kind != "scene" or doc.model is None:
        raise InputError(f"expected a scene document, found a {doc.kind}", where=str(scene_path))
    scene = doc.model
    furniture_file, outside = inside(scene_path.parent, scene.furniture.parts_file, allow_outside)
    if outside is not None:
        raise InputError(f"furniture file {outside}", where=str(scene_path))
    furniture = load_furniture(furniture_file, allow_outside)
    in_scene = {p.id for p in scene.parts}
    furniture.parts = [p for p in furniture.parts if p.id in in_scene]
    if "table_top" not in in_scene:
        raise InputError(
            "the scene has no 'table_top' part; the assembly is anchored on it",
            where=str(scene_path),
        )
    return scene, furniture


def render_recording(
    scene_path: Path,
    out: Path,
    seed: int | tuple[int, ...],
    size: tuple[int, int] = (320, 240),
    fps: float = 15.0,
    duration_scale: float = 1.0,
    on_frame: Callable[[int, int], None] | None = None,
    name: str | None = None,
    min_action_frames: int = MIN_ACTION_FRAMES,
    allow_outside: bool = False,
) -> dict:
    """Write one recording into the existing empty folder ``out``; returns a summary."""
    scene, furniture = load_scene(scene_path, allow_outside)
    seeds = (seed,) if isinstance(seed, int) else tuple(seed)
    rng = np.random.default_rng(np.random.SeedSequence(list(seeds)))
    variant = sample_variant(scene, furniture, size, rng)
    demo = run_script(
        furniture,
        variant.T_world_init,
        variant.T_world_hand_rest,
        fps,
        rng,
        duration_scale,
        scene.randomisation.duration_jitter,
        scene.randomisation.shuffle_leg_order,
        scene.randomisation.lay_down_probability,
        min_action_frames,
    )
    cam = variant.camera
    writer = RecordingWriter(out, cam, fps, instances=True, name=scene.cameras[0].name)
    numbers = {part.id: k for k, part in enumerate(furniture.parts, start=1)}
    objects_per_frame = []
    started = time.perf_counter()
    render_seconds = 0.0
    with Renderer(
        furniture, variant.colors, scene.workbench.size, scene.workbench.color
    ) as renderer:
        for i, frame in enumerate(demo.frames):
            renderer.set_poses(frame.T_world, frame.T_world_hand)
            t0 = time.perf_counter()
            rgb, depth, seg = renderer.render(cam, variant.light)
            render_seconds += time.perf_counter() - t0
            writer.write_frame(
                rgb, depth, renderer.class_mask(seg), renderer.instance_mask(seg, numbers)
            )
            objects_per_frame.append(
                frame_objects(demo, i, cam.T_world_camera, seg, renderer.bodies)
            )
            if on_frame:
                on_frame(i + 1, len(demo.frames))
    writer.write_camera()
    writer.write_instance_parts({k: part_id for part_id, k in numbers.items()})
    write_json(
        out / "annotations.json",
        annotations_document(demo, objects_per_frame, IKEA_ASM_ACTIONS, name or out.name),
    )
    extra = {"seed": list(seeds), "furniture": furniture.name, "leg_order": demo.order}
    write_plan_json(
        true_plan(demo, name=name or out.name, source=name or out.name, extra=extra),
        out / "plan.json",
    )
    write_json(
        out / "synth.json",
        synth_document(demo, scene, seeds, size, duration_scale, min_action_frames),
    )
    return {
        "frames": len(demo.frames),
        "seconds": time.perf_counter() - started,
        "render_seconds": render_seconds,
        "leg_order": demo.order,
    }


def _pose(T) -> dict:
    return matrix_to_pose(T, "world", 6).model_dump(mode="json")


def synth_document(
    demo: Demonstration, scene: Scene, seeds, size, duration_scale, min_action_frames
) -> dict:
    return {
        "kind": "synth_ground_truth",
        "seed": list(seeds),
        "furniture": demo.furniture.name,
        "domain": demo.furniture.domain,
        "scene": scene.name,
        "size": list(size),
        "fps": float(demo.fps),
        "duration_scale": float(duration_scale),
        "min_action_frames": int(min_action_frames),
        "mask_classes": {
            "0": "background",
            **{str(i + 1): n for i, n in enumerate(PART_CLASS_NAMES)},
        },
        "leg_order": demo.order,
        "segments": [
            {"label": s.label, "start": s.start, "end": s.end, "action": s.action, "part": s.part}
            for s in demo.segments
        ],
        "assembled": {
            p.id: matrix_to_pose(p.T_top_part, "object:table_top", 6).model_dump(mode="json")
            for p in demo.furniture.parts
        },
        "frames": [
            {
                "index": i,
                "label": f.label,
                "held": list(f.held),
                "hand": _pose(f.T_world_hand),
                "parts": {k: _pose(v) for k, v in sorted(f.T_world.items())},
            }
            for i, f in enumerate(demo.frames)
        ],
    }


def synthesize(
    out: Path,
    furniture: str = "side_table",
    scene_path: Path | None = None,
    seed: int = 0,
    size: tuple[int, int] = (320, 240),
    fps: float = 15.0,
    duration_scale: float = 1.0,
    overwrite: bool = False,
    on_frame: Callable[[int, int], None] | None = None,
    min_action_frames: int = MIN_ACTION_FRAMES,
    allow_outside: bool = False,
) -> dict:
    """One recording in ``out`` (created atomically)."""
    scene_path = Path(scene_path) if scene_path else default_scene_path(furniture)
    check_synth_options(size, fps, duration_scale, min_action_frames)
    load_scene(scene_path, allow_outside)  # a bad scene fails before ``out`` is made
    with staged_directory(out, overwrite) as stage:
        return render_recording(
            scene_path,
            stage,
            seed,
            size,
            fps,
            duration_scale,
            on_frame,
            name=Path(out).name,
            min_action_frames=min_action_frames,
            allow_outside=allow_outside,
        )


def split_names(names: list[str], seed: int, fractions=(0.8, 0.1, 0.1)) -> dict[str, list[str]]:
    """A deterministic train/val/test split; val and test get one each when there are >= 3."""
    rng = np.random.default_rng(np.random.SeedSequence([seed, 7919]))
    order = [names[i] for i in rng.permutation(len(names))]
    n = len(order)
    n_val = max(1, int(round(fractions[1] * n))) if n >= 3 else 0
    n_test = max(1, int(round(fractions[2] * n))) if n >= 3 else 0
    n_train = n - n_val - n_test
    return {
        "train": sorted(order[:n_train]),
        "val": sorted(order[n_train : n_train + n_val]),
        "test": sorted(order[n_train + n_val :]),
    }


def synthesize_dataset(
    out: Path,
    count: int,
    furniture: str = "side_table",
    scene_path: Path | None = None,
    seed: int = 0,
    size: tuple[int, int] = (320, 240),
    fps: float = 15.0,
    duration_scale: float = 1.0,
    overwrite: bool = False,
    on_recording: Callable[[int, int, dict], None] | None = None,
    min_action_frames: int = MIN_ACTION_FRAMES,
    allow_outside: bool = False,
) -> dict:
    """``count`` recordings ``rec_0000`` ... in ``out`` plus ``splits.json``; recording i uses
    the seed sequence ``(seed, i)``."""
    if not 1 <= count <= MAX_SYNTH_COUNT:
        raise InputError(f"expected a count in [1, {MAX_SYNTH_COUNT}], found {count}")
    scene_path = Path(scene_path) if scene_path else default_scene_path(furniture)
    check_synth_options(size, fps, duration_scale, min_action_frames)
    load_scene(scene_path, allow_outside)  # a bad scene fails before ``out`` is made
    names = [f"rec_{i:04d}" for i in range(count)]
    summaries = []
    with staged_directory(out, overwrite) as stage:
        for i, name in enumerate(names):
            (stage / name).mkdir()
            summary = render_recording(
                scene_path,
                stage / name,
                (seed, i),
                size,
                fps,
                duration_scale,
                name=name,
                min_action_frames=min_action_frames,
                allow_outside=allow_outside,
            )
            summaries.append(summary)
            if on_recording:
                on_recording(i + 1, count, summary)
        splits = split_names(names, seed)
        write_json(
            stage / "splits.json",
            {
                "kind": "dataset_splits",
                "seed": seed,
                "furniture": furniture,
                "count": count,
                **splits,
            },
        )
    return {
        "recordings": count,
        "frames": sum(s["frames"] for s in summaries),
        "splits": {k: len(v) for k, v in splits.items()},
    }
