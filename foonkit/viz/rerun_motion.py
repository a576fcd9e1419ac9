"""A motion record (``foonkit execute --record DIR``) in rerun, on the ``time`` timeline.

Under ``execution/`` (every time is ``offset`` + the record's simulated seconds):

* ``robot``: the robot from its URDF (visual meshes), placed at its base pose; each movable
  joint's transform at every sample (``robot/joints/<joint>``, named frames as rerun's URDF
  support expects);
* ``parts/<part>``: each part's mesh from the furniture, moving with its world poses;
* ``bench``: the workbench;
* ``units``: a coloured text line when each unit starts and ends, with its status;
* ``gripper``: a text line when the gripper takes or lets go of a part;
* ``setup_camera``: the setup camera, and its snapshot at the end of each unit;
* with a plan: the plan graph's node of the unit being executed highlighted
  (``foonkit.viz.rerun_plan.log_plan_progress``).

Before ``offset`` the cell stands as at the record's first sample, so that a recording that
starts with the demonstration shows the cell waiting.

The files a record names (its robot URDF, the meshes that URDF names, the snapshots, the
furniture file) are read only inside the record's folder (the URDF's meshes inside its folder
or an installed package; the furniture may be the bundled one of its name) unless
``allow_outside`` (``foonkit view --allow-outside-files``): a record from elsewhere cannot
make foonkit read, and copy into a recording, whatever file it names.
"""

from __future__ import annotations

import importlib.util
import tempfile
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from ..errors import InputError
from ..geometry import pose_to_matrix
from ..io.paths import inside
from ..io.urdf import read_urdf
from ..schema.motion import Motion
from ..schema.plan import Plan
from .rerun_common import CLASS_IDS, PART_COLOURS, STATUS_COLOURS, import_rerun
from .rerun_plan import log_plan_progress

#: The one timeline of the main job's recording: seconds (rerun durations).
TIMELINE = "time"
MOTION_FILE = "motion.json"
BENCH_COLOUR = (140, 140, 148)
#: What a refused file name's message adds.
ALLOW_HINT = "; 'foonkit view --allow-outside-files' reads such files"


def motion_file(path: Path) -> Path:
    """``path`` itself, or the ``motion.json`` in the folder ``path``."""
    path = Path(path)
    if path.is_dir():
        inside = path / MOTION_FILE
        if not inside.is_file():
            raise InputError(
                f"expected a folder holding {MOTION_FILE}, found none", where=str(path)
            )
        return inside
    return path


def load_motion(path: Path) -> Motion:
    """The motion record in ``path`` (a motion.json, or a folder holding one), checked."""
    from ..check.load import load_document

    return load_document(motion_file(path), "motion")


def entity_part(name: str) -> str:
    """``name`` as one entity path part (``leg#1`` -> ``leg\\#1``)."""
    return import_rerun().escape_entity_path_part(name)


def log_motion(
    rec,
    motion_path: Path,
    *,
    offset: float = 0.0,
    entity: str = "execution",
    plan: Plan | None = None,
    plan_entity: str = "plan",
    snapshots: bool = True,
    allow_outside: bool = False,
) -> Motion:
    """Log the motion record at ``motion_path`` (a motion.json or its folder) to ``rec`` on
    the ``time`` timeline, ``offset`` seconds added to every time. With ``plan`` (logged by
    the caller with ``log_plan(rec, plan, plan_entity, timeline="time")``) the unit being
    executed is highlighted in its graph. ``snapshots``: log the setup camera's images.
    ``allow_outside``: read files the record names outside its folder. Returns the record."""
    path = motion_file(motion_path)
    motion = load_motion(path)
    folder = path.parent
    rr = import_rerun()
    rec.log(entity, rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
    if motion.workbench is not None:
        sx, sy, sz = motion.workbench
        rec.log(
            f"{entity}/bench",
            rr.Boxes3D(
                centers=[(0.0, 0.0, -sz / 2)],
                half_sizes=[(sx / 2, sy / 2, sz / 2)],
                colors=[BENCH_COLOUR],
                fill_mode="solid",
            ),
            static=True,
        )
    times = _times(motion, offset)
    _log_robot(rec, motion, folder, times, entity, allow_outside)
    _log_parts(rec, motion, folder, times, entity, allow_outside)
    _log_events(rec, motion, offset, entity, plan, plan_entity)
    if snapshots and motion.camera is not None:
        _log_snapshots(rec, motion, folder, offset, entity, allow_outside)
    return motion


def _times(motion: Motion, offset: float) -> np.ndarray:
    """Time of each sample on the timeline."""
    return offset + np.array([s.t for s in motion.samples], dtype=float)


def _with_start(times: np.ndarray, values: np.ndarray):
    """Prepend the first row at time 0 when the record starts later (the cell waits)."""
    if times[0] <= 0.0:
        return times, values
    return np.concatenate([[0.0], times]), np.concatenate([values[:1], values])


# --------------------------------------------------------------------------- robot


def resolved_urdf(urdf: Path, out: Path, allow_outside: bool = False) -> Path:
    """A copy of ``urdf`` in the folder ``out`` with every mesh named by its absolute path:
    ``package://<python package>/<path>`` is found where that package is installed, a relative
    name beside the URDF. A mesh that is not there, or (without ``allow_outside``) not inside
    its package or the URDF's folder, is an error naming it."""
    root = read_urdf(urdf)
    for mesh in root.iter("mesh"):
        name = mesh.get("filename", "")
        if name.startswith("package://"):
            package, _, rest = name[len("package://") :].partition("/")
            spec = importlib.util.find_spec(package) if package.isidentifier() else None
            if spec is None or not spec.submodule_search_locations:
                raise InputError(
                    f"robot mesh {name!r}: the Python package {package!r} is not installed "
                    "(the robot models come with foonkit's sim extra: pip install 'foonkit[sim]')",
                    where=str(urdf),
                )
            package_dir = Path(list(spec.submodule_search_locations)[0])
            path, outside = inside(package_dir, rest, allow_outside)
        else:
            path, outside = inside(urdf.parent, name.removeprefix("file://"), allow_outside)
        if outside is not None:
            raise InputError(f"robot mesh: {outside}{ALLOW_HINT}", where=str(urdf))
        if not path.is_file():
            raise InputError(f"robot mesh {name!r} not found (looked at {path})", where=str(urdf))
        mesh.set("filename", str(path.resolve()))
    target = out / urdf.name
    ET.ElementTree(root).write(target, encoding="unicode")
    return target


def _log_robot(
    rec, motion: Motion, folder: Path, times: np.ndarray, entity: str, allow_outside: bool
) -> None:
    """The robot's links (static) and its joints' transforms over time."""
    rr = import_rerun()
    prefix = f"{entity}/robot"
    given, outside = inside(folder, motion.robot.urdf, allow_outside)
    if outside is not None:
        raise InputError(f"the record's robot URDF: {outside}{ALLOW_HINT}", where=str(folder))
    with tempfile.TemporaryDirectory(prefix="foonkit-urdf-") as tmp:
        urdf = resolved_urdf(given, Path(tmp), allow_outside)
        tree = rr.urdf.UrdfTree.from_file_path(
            urdf, prefix, static_transform_entity_path=f"{prefix}/fixed_joints"
        )
        # links and fixed joints only: the movable joints get their transforms below
        rec.send_chunks(tree.stream(include_joint_transforms=False))
    root = tree.root_link().name
    T_world_base = pose_to_matrix(motion.robot.T_world_base)
    rec.log(
        f"{prefix}/base",
        rr.Transform3D(
            translation=T_world_base[:3, 3],
            mat3x3=T_world_base[:3, :3],
            parent_frame=f"tf#/{entity}",
            child_frame=root,
        ),
        static=True,
    )
    recorded = {name: k for k, name in enumerate(motion.robot.joints)}
    q = np.array([s.q for s in motion.samples], dtype=float)
    for joint in tree.joints():
        path = f"{prefix}/joints/{entity_part(joint.name)}"
        if joint.joint_type == "fixed" or joint.name not in recorded:
            rec.log(path, joint.compute_transform(0.0, clamp=False), static=True)
            continue
        at, values = _with_start(times, q[:, recorded[joint.name]])
        rec.send_columns(
            path,
            indexes=[rr.TimeColumn(TIMELINE, duration=at)],
            columns=joint.compute_transform_columns(values, clamp=False),
        )
    missing = sorted(set(recorded) - {j.name for j in tree.joints()})
    if missing:
        raise InputError(
            f"the record's joints {', '.join(missing)} are not in the robot's URDF",
            where=str(folder / motion.robot.urdf),
        )


# --------------------------------------------------------------------------- parts


def _furniture(motion: Motion, folder: Path, allow_outside: bool = False):
    """The furniture the record names: its file as written (inside the record's folder, the
    bundled furniture's own file, or anywhere with ``allow_outside``), else the bundled
    furniture of that name."""
    from ..io.furniture import load_furniture
    from ..resources import bundled_furniture, furniture_dir

    given = motion.furniture.parts_file
    bundled = motion.furniture.name in bundled_furniture()
    if given is not None:
        candidate, outside = inside(folder, given, allow_outside)
        if outside is not None and bundled:
            own = furniture_dir(motion.furniture.name) / "parts.json"
            if Path(given).is_absolute() and Path(given).resolve() == own.resolve():
                outside = None  # the bundled furniture's own file, written as a path
        if outside is not None:
            raise InputError(
                f"the record's furniture file: {outside}{ALLOW_HINT}",
                where=str(folder / MOTION_FILE),
            )
        if candidate.is_file():
            return load_furniture(candidate, allow_outside)
    if bundled:
        return load_furniture(furniture_dir(motion.furniture.name))
    raise InputError(
        f"the record's furniture file {given!r} is not there and {motion.furniture.name!r} is "
        "not a bundled furniture",
        where=str(folder / MOTION_FILE),
    )


def _log_parts(
    rec, motion: Motion, folder: Path, times: np.ndarray, entity: str, allow_outside: bool
) -> None:
    """Each part's mesh (static) and its world pose at every sample it moved in."""
    rr = import_rerun()
    furniture = _furniture(motion, folder, allow_outside)
    for part in motion.parts:
        path = f"{entity}/parts/{entity_part(part.id)}"
        mesh = furniture.part(part.id).model.mesh
        if part.color is not None:
            colour = tuple(int(round(255 * c)) for c in part.color)
        else:
            label = part.label or furniture.part(part.id).label
            colour = PART_COLOURS[CLASS_IDS.get(label, 0)][1]
        rec.log(
            path,
            rr.Mesh3D(
                vertex_positions=mesh.vertices,
                triangle_indices=mesh.triangles,
                vertex_normals=mesh.normals,
                albedo_factor=colour,
            ),
            static=True,
        )
        rows = [(k, s.parts[part.id]) for k, s in enumerate(motion.samples) if part.id in s.parts]
        at = times[[k for k, _ in rows]]
        poses = np.array([pose for _, pose in rows], dtype=float)
        at, poses = _with_start(at, poses)
        rec.send_columns(
            path,
            indexes=[rr.TimeColumn(TIMELINE, duration=at)],
            columns=rr.Transform3D.columns(translation=poses[:, :3], quaternion=poses[:, 3:]),
        )


# --------------------------------------------------------------------------- events


def _log_events(rec, motion: Motion, offset: float, entity: str, plan, plan_entity) -> None:
    """Unit starts and ends (and the plan's highlighted unit), and the gripper's grasps."""
    rr = import_rerun()
    events = []  # (time, order, unit, status): a unit's end before the next one's start
    for unit in motion.units:
        if unit.start is not None:
            events.append((unit.start, 1, unit, "running"))
        if unit.end is not None:
            events.append((unit.end, 0, unit, unit.status))
    status: dict[str, str] = {}
    for t, _, unit, state in sorted(events, key=lambda e: (e[0], e[1])):
        rec.set_time(TIMELINE, duration=offset + t)
        name = f"{unit.unit} {unit.action}" + (f" {unit.part}" if unit.part else "")
        if state == "running":
            text = f"{name}: started"
        else:
            text = f"{name}: {state}" + (f" ({unit.message})" if unit.message else "")
        level = "ERROR" if state in ("failure", "unsupported") else "INFO"
        rec.log(
            f"{entity}/units",
            rr.TextLog(text, level=level, color=STATUS_COLOURS.get(state, (0, 0, 0))),
        )
        status[unit.unit] = state
        if plan is not None:
            log_plan_progress(rec, plan, status, plan_entity)
    held = None
    for sample in motion.samples:
        if sample.grasped != held:
            rec.set_time(TIMELINE, duration=offset + sample.t)
            text = f"grasped {sample.grasped}" if sample.grasped else f"let go of {held}"
            rec.log(f"{entity}/gripper", rr.TextLog(text))
            held = sample.grasped


def _log_snapshots(
    rec, motion: Motion, folder: Path, offset: float, entity: str, allow_outside: bool
) -> None:
    """The setup camera (static) and its image at the start and at the end of every unit."""
    rr = import_rerun()
    camera = motion.camera
    T = pose_to_matrix(camera.T_world_camera)
    k = camera.intrinsics
    path = f"{entity}/setup_camera"
    rec.log(path, rr.Transform3D(translation=T[:3, 3], mat3x3=T[:3, :3]), static=True)
    rec.log(
        f"{path}/image",
        rr.Pinhole(
            focal_length=[k.fx, k.fy],
            principal_point=[k.cx, k.cy],
            width=k.width,
            height=k.height,
            camera_xyz=rr.ViewCoordinates.RDF,
        ),
        static=True,
    )
    shots = [(0.0, motion.start_snapshot)] + [(u.end, u.snapshot) for u in motion.units]
    for t, name in shots:
        if t is None or name is None:
            continue
        shot, outside = inside(folder, name, allow_outside)
        if outside is not None:
            raise InputError(f"the record's snapshot: {outside}{ALLOW_HINT}", where=str(folder))
        if not shot.is_file():
            continue
        rec.set_time(TIMELINE, duration=offset + t)
        rec.log(f"{path}/image/snapshot", rr.EncodedImage(path=shot))
