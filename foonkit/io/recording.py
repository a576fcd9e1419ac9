"""Recordings on disk (DESIGN.md, "Recording format"): reading lazily, writing atomically.

```
demo/
  camera.json        intrinsics K, width, height, depth_scale, fps, optional T_world_camera
  rgb/000000.png …   8-bit RGB          (or rgb.mp4: RGB as a video)
  depth/000000.png … uint16 depth, depth_scale metres per unit (0 = no reading)
  masks/000000.png … optional: uint8 part-class ids (ground truth)
  instances/000000.png …  optional: uint8 part-instance ids (ground truth), 0 = no part
  instances.json     with instances/: what each instance id is, {"instances": {"1": "table_top",
                     "2": "leg#1", ...}} (the part ids of the furniture's parts.json)
  annotations.json   optional: ground truth as a detections file
```

Instance masks tell apart parts of one class (the four legs); recordings made before
``foonkit synth`` wrote them have none and still read (``has_instances`` is False).

:class:`Recording` opens such a folder and gives frames as numpy arrays on demand (nothing is
decoded before it is asked for). :class:`RecordingWriter` writes one, and
:func:`staged_directory` makes a whole output folder appear at once or not at all.
"""

from __future__ import annotations

import contextlib
import json
import os
import shutil
import tempfile
from collections.abc import Iterator
from pathlib import Path

import numpy as np

from ..camera import PinholeCamera
from ..errors import InputError
from ..geometry import matrix_to_pose, pose_to_matrix
from ..schema.common import Pose
from .atomic import write_text_atomic

FRAME_NAME = "{:06d}.png"
DEFAULT_DEPTH_SCALE = 0.001  # millimetres


def camera_to_json(
    camera: PinholeCamera, fps: float, depth_scale: float = DEFAULT_DEPTH_SCALE, **extra
) -> dict:
    """What ``camera.json`` holds for a camera and its frame rate and depth scale."""
    data = {
        "width": int(camera.width),
        "height": int(camera.height),
        "K": [[round(float(v), 6) for v in row] for row in camera.K],
        "fps": float(fps),
        "depth_scale": float(depth_scale),
        "near": camera.near,
        "far": camera.far,
    }
    if camera.T_world_camera is not None:
        data["T_world_camera"] = matrix_to_pose(camera.T_world_camera, "world", 6).model_dump(
            mode="json"
        )
    data.update(extra)
    return data


CAMERA_KEYS = {"width", "height", "K", "fps", "depth_scale", "T_world_camera", "near", "far"}


def camera_from_json(data: dict, where: str = "camera.json") -> tuple[PinholeCamera, dict]:
    """The camera of a ``camera.json`` and the rest of it (``fps``, ``depth_scale`` and any
    extra keys such as ``name``)."""
    try:
        K = np.asarray(data["K"], dtype=float)
        if K.shape != (3, 3):
            raise ValueError(f"K must be 3x3, found shape {K.shape}")
        pose = data.get("T_world_camera")
        T_world_camera = pose_to_matrix(Pose.model_validate(pose)) if pose is not None else None
        camera = PinholeCamera.from_K(
            K,
            int(data["width"]),
            int(data["height"]),
            T_world_camera=T_world_camera,
            near=float(data.get("near", 0.1)),
            far=float(data.get("far", 4.0)),
        )
        rest = {k: v for k, v in data.items() if k not in CAMERA_KEYS}
        rest["fps"] = float(data["fps"])
        rest["depth_scale"] = float(data.get("depth_scale", DEFAULT_DEPTH_SCALE))
        return camera, rest
    except KeyError as exc:
        raise InputError(f"expected key {exc.args[0]!r} in camera.json", where=where) from None
    except (TypeError, ValueError) as exc:
        raise InputError(f"malformed camera.json: {exc}", where=where) from None


def _read_png(path: Path) -> np.ndarray:
    from PIL import Image

    try:
        with Image.open(path) as image:
            return np.asarray(image)
    except FileNotFoundError:
        raise InputError("frame file missing", where=str(path)) from None
    except OSError as exc:
        raise InputError(f"cannot read the image: {exc}", where=str(path)) from None


def _write_png(path: Path, array: np.ndarray) -> None:
    """PNG with fixed settings so the same array always gives the same bytes."""
    from PIL import Image

    image = Image.fromarray(array)  # uint16 (H, W) -> mode I;16, uint8 -> L or RGB
    image.save(path, format="PNG", compress_level=6)


class _Mp4Frames:
    """Random access to the frames of an MP4 (imageio + ffmpeg, the ``video`` extra)."""

    def __init__(self, path: Path) -> None:
        try:
            import imageio.v2 as imageio
        except ImportError:
            raise InputError(
                "reading MP4 needs imageio and imageio-ffmpeg: pip install 'foonkit[video]'",
                where=str(path),
            ) from None
        self.path = path
        try:
            self.reader = imageio.get_reader(str(path), format="FFMPEG")
            self.count = self.reader.count_frames()
        except Exception as exc:  # imageio raises several types for a bad file
            raise InputError(f"cannot read the video: {exc}", where=str(path)) from None

    def __len__(self) -> int:
        return self.count

    def __getitem__(self, index: int) -> np.ndarray:
        return np.asarray(self.reader.get_data(index))[:, :, :3]


class Recording:
    """A recording folder opened for lazy reading.

    >>> rec = Recording("examples/ikea/demo")            # doctest: +SKIP
    >>> rgb, depth = rec.rgb(0), rec.depth(0)            # (H, W, 3) uint8, (H, W) metres
    """

    def __init__(self, folder: str | os.PathLike) -> None:
        self.folder = Path(folder)
        if not self.folder.is_dir():
            raise InputError(
                "expected a recording folder (camera.json, rgb/, depth/)", where=str(folder)
            )
        cam_path = self.folder / "camera.json"
        try:
            data = json.loads(cam_path.read_text(encoding="utf-8"))
        except FileNotFoundError:
            raise InputError("no camera.json in the recording", where=str(self.folder)) from None
        except (OSError, ValueError) as exc:
            raise InputError(f"cannot read camera.json: {exc}", where=str(cam_path)) from None
        if not isinstance(data, dict):
            raise InputError("camera.json must hold an object", where=str(cam_path))
        #: the camera (intrinsics, pose when known, clips)
        self.camera, info = camera_from_json(data, str(cam_path))
        self.fps: float = info.pop("fps")
        self.depth_scale: float = info.pop("depth_scale")  #: metres per depth unit
        self.camera_extra: dict = info  #: other camera.json keys (``name``)
        self._rgb_files = sorted((self.folder / "rgb").glob("*.png"))
        self._mp4: _Mp4Frames | None = None
        if not self._rgb_files:
            videos = sorted(self.folder.glob("*.mp4"))
            if not videos:
                raise InputError(
                    "no RGB frames: expected rgb/*.png or rgb.mp4", where=str(self.folder)
                )
            self._mp4 = _Mp4Frames(videos[0])
        self._depth_files = sorted((self.folder / "depth").glob("*.png"))
        self._mask_files = sorted((self.folder / "masks").glob("*.png"))
        self._instance_files = sorted((self.folder / "instances").glob("*.png"))

    def __len__(self) -> int:
        return len(self._mp4) if self._mp4 is not None else len(self._rgb_files)

    def _check(self, index: int) -> int:
        if not -len(self) <= index < len(self):
            raise IndexError(f"frame {index} out of range: the recording has {len(self)} frames")
        return index % len(self)

    @property
    def has_depth(self) -> bool:
        return bool(self._depth_files)

    @property
    def has_masks(self) -> bool:
        return bool(self._mask_files)

    @property
    def has_instances(self) -> bool:
        return bool(self._instance_files)

    def rgb(self, index: int) -> np.ndarray:
        """(H, W, 3) uint8."""
        index = self._check(index)
        if self._mp4 is not None:
            return self._mp4[index]
        return _read_png(self._rgb_files[index])[:, :, :3]

    def depth_raw(self, index: int) -> np.ndarray:
        """(H, W) uint16 as stored."""
        index = self._check(index)
        if not self._depth_files:
            raise InputError("the recording has no depth/ frames", where=str(self.folder))
        return _read_png(self._depth_files[index]).astype(np.uint16)

    def depth(self, index: int) -> np.ndarray:
        """(H, W) float32 metres (``depth_scale`` applied); 0 where there is no reading."""
        return self.depth_raw(index).astype(np.float32) * np.float32(self.depth_scale)

    def mask(self, index: int) -> np.ndarray:
        """(H, W) uint8 part-class ids."""
        index = self._check(index)
        if not self._mask_files:
            raise InputError("the recording has no masks/ frames", where=str(self.folder))
        return _read_png(self._mask_files[index])

    def instance_mask(self, index: int) -> np.ndarray:
        """(H, W) uint8 part-instance ids (0 = no part); :meth:`instance_parts` names them."""
        index = self._check(index)
        if not self._instance_files:
            raise InputError(
                "the recording has no instances/ frames (made before instance masks were written)",
                where=str(self.folder),
            )
        return _read_png(self._instance_files[index])

    def instance_parts(self) -> dict[int, str]:
        """Instance id -> part id (``leg#2``) from ``instances.json``."""
        path = self.folder / "instances.json"
        try:
            data = json.loads(path.read_text(encoding="utf-8"))
            return {int(k): str(v) for k, v in data["instances"].items()}
        except FileNotFoundError:
            raise InputError("no instances.json in the recording", where=str(self.folder)) from None
        except (OSError, ValueError, KeyError, TypeError, AttributeError) as exc:
            raise InputError(f"malformed instances.json: {exc!r}", where=str(path)) from None

    def frames(self) -> Iterator[tuple[int, np.ndarray, np.ndarray | None]]:
        """``(index, rgb, depth or None)`` for every frame, decoded one at a time."""
        for i in range(len(self)):
            yield i, self.rgb(i), self.depth(i) if self.has_depth else None

    def annotations(self) -> dict | None:
        """annotations.json as parsed JSON, or None when the recording has none."""
        path = self.folder / "annotations.json"
        if not path.is_file():
            return None
        try:
            return json.loads(path.read_text(encoding="utf-8"))
        except (OSError, ValueError) as exc:
            raise InputError(f"cannot read annotations.json: {exc}", where=str(path)) from None


class RecordingWriter:
    """Writes frames into a recording folder (use inside :func:`staged_directory`)."""

    def __init__(
        self,
        folder: str | os.PathLike,
        camera: PinholeCamera,
        fps: float,
        depth_scale: float = DEFAULT_DEPTH_SCALE,
        masks: bool = True,
        instances: bool = False,
        **camera_extra,
    ) -> None:
        self.folder = Path(folder)
        self.camera, self.fps, self.depth_scale = camera, fps, depth_scale
        self.camera_extra = camera_extra
        folders = ("rgb", "depth") + (("masks",) if masks else ()) + (("instances",) * instances)
        for name in folders:
            (self.folder / name).mkdir(parents=True, exist_ok=True)
        self.count = 0

    def write_frame(
        self,
        rgb: np.ndarray,
        depth_m: np.ndarray,
        mask: np.ndarray | None = None,
        instances: np.ndarray | None = None,
    ) -> int:
        """Write the next frame; depth in metres is stored as uint16 at ``depth_scale``;
        ``mask`` holds part-class ids, ``instances`` part-instance ids (both uint8)."""
        name = FRAME_NAME.format(self.count)
        _write_png(self.folder / "rgb" / name, np.ascontiguousarray(rgb[:, :, :3], dtype=np.uint8))
        _write_png(self.folder / "depth" / name, encode_depth(depth_m, self.depth_scale))
        if mask is not None:
            _write_png(self.folder / "masks" / name, np.ascontiguousarray(mask, dtype=np.uint8))
        if instances is not None:
            _write_png(
                self.folder / "instances" / name, np.ascontiguousarray(instances, dtype=np.uint8)
            )
        self.count += 1
        return self.count - 1

    def write_camera(self) -> None:
        data = camera_to_json(self.camera, self.fps, self.depth_scale, **self.camera_extra)
        write_json(self.folder / "camera.json", data)

    def write_instance_parts(self, parts: dict[int, str]) -> None:
        """``instances.json``: what each id of ``instances/`` is (a part id of parts.json)."""
        doc = {"kind": "instance_map", "instances": {str(k): v for k, v in sorted(parts.items())}}
        write_json(self.folder / "instances.json", doc)


def encode_depth(depth_m: np.ndarray, depth_scale: float = DEFAULT_DEPTH_SCALE) -> np.ndarray:
    """Metres -> uint16 units of ``depth_scale``; 0 stays 0 (no reading), too far -> 0."""
    units = np.round(np.asarray(depth_m, dtype=np.float64) / depth_scale)
    units[(units < 0) | (units > 65535) | ~np.isfinite(units)] = 0
    return units.astype(np.uint16)


def write_json(path: Path, data: object) -> None:
    write_text_atomic(path, json.dumps(data, indent=2, sort_keys=True, ensure_ascii=False) + "\n")


def write_mp4(frames, path: str | os.PathLike, fps: float) -> None:
    """Encode RGB frames as an MP4 (H.264 via imageio-ffmpeg, the ``video`` extra)."""
    try:
        import imageio.v2 as imageio
    except ImportError:
        raise InputError(
            "writing MP4 needs imageio and imageio-ffmpeg: pip install 'foonkit[video]'"
        ) from None
    with imageio.get_writer(
        str(path), format="FFMPEG", fps=fps, codec="libx264", quality=8, macro_block_size=1
    ) as w:
        for frame in frames:
            w.append_data(np.asarray(frame, dtype=np.uint8))


@contextlib.contextmanager
def staged_directory(target: str | os.PathLike, overwrite: bool = False) -> Iterator[Path]:
    """Yield an empty folder beside ``target``; on success it becomes ``target``.

    A failure leaves no partial output: the staging folder is removed. ``target`` may exist
    only as an empty folder, or with ``overwrite``.
    """
    target = Path(target)
    parent = target.parent if str(target.parent) else Path(".")
    if target.exists() and not target.is_dir():
        raise InputError("output exists and is not a folder", where=str(target))
    if target.is_dir() and any(target.iterdir()) and not overwrite:
        raise InputError(
            "output folder exists and is not empty (use --overwrite)", where=str(target)
        )
    try:
        parent.mkdir(parents=True, exist_ok=True)
        stage = Path(tempfile.mkdtemp(prefix=f".{target.name}.", suffix=".partial", dir=parent))
    except OSError as exc:
        raise InputError(
            f"cannot write the output folder: {exc.strerror or exc}", where=str(target)
        ) from None
    try:
        yield stage
        if target.exists():
            shutil.rmtree(target)
        os.replace(stage, target)
        os.chmod(target, 0o755)
    finally:
        if stage.exists():
            shutil.rmtree(stage, ignore_errors=True)
