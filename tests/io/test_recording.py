import json

import numpy as np
import pytest

from foonkit.camera import PinholeCamera
from foonkit.errors import InputError
from foonkit.io.atomic import staged_directory
from foonkit.io.recording import (
    Recording,
    RecordingWriter,
    camera_to_json,
    encode_depth,
    write_mp4,
)


def camera():
    K = np.array([[50.0, 0, 15.5], [0, 50.0, 11.5], [0, 0, 1]])
    return PinholeCamera.from_K(K, 32, 24, T_world_camera=np.eye(4))


def frames(n=4):
    rng = np.random.default_rng(0)
    for _ in range(n):
        rgb = rng.integers(0, 256, (24, 32, 3), dtype=np.uint8)
        depth = rng.uniform(0.3, 3.0, (24, 32))
        depth[0, 0] = 0.0  # no reading
        mask = rng.integers(0, 4, (24, 32), dtype=np.uint8)
        yield rgb, depth, mask


@pytest.mark.parametrize("scale", [0.001, 0.0001])
def test_round_trip(tmp_path, scale):
    written = list(frames())
    with staged_directory(tmp_path / "rec") as stage:
        w = RecordingWriter(stage, camera(), fps=10.0, depth_scale=scale)
        for rgb, depth, mask in written:
            w.write_frame(rgb, depth, mask)
        w.write_camera()
    rec = Recording(tmp_path / "rec")
    assert len(rec) == 4 and rec.has_depth and rec.has_masks
    assert rec.depth_scale == scale and rec.fps == 10.0
    assert np.allclose(rec.camera.T_world_camera, np.eye(4)) and np.allclose(
        rec.camera.K, camera().K
    )
    for i, (rgb, depth, mask) in enumerate(written):
        assert np.array_equal(rec.rgb(i), rgb)
        assert np.array_equal(rec.mask(i), mask)
        got = rec.depth(i)
        assert got.dtype == np.float32 and got[0, 0] == 0
        assert np.abs(got - depth).max() <= scale / 2 + 1e-6
        assert rec.depth_raw(i).dtype == np.uint16
    assert rec.rgb(-1).shape == (24, 32, 3)
    with pytest.raises(IndexError, match="out of range"):
        rec.rgb(4)
    assert [i for i, _, _ in rec.frames()] == [0, 1, 2, 3]
    assert rec.annotations() is None


def test_depth_encoding_clips_out_of_range():
    d = np.array([[0.0, 0.0015, 70.0, np.nan, -1.0]])
    assert encode_depth(d).tolist() == [[0, 2, 0, 0, 0]]


def test_lazy_reading(tmp_path):
    with staged_directory(tmp_path / "rec") as stage:
        w = RecordingWriter(stage, camera(), fps=10.0, masks=False)
        for rgb, depth, _ in frames(3):
            w.write_frame(rgb, depth)
        w.write_camera()
    (tmp_path / "rec" / "rgb" / "000001.png").write_bytes(b"broken")
    rec = Recording(tmp_path / "rec")  # opening decodes nothing
    assert rec.rgb(0).shape == (24, 32, 3)
    with pytest.raises(InputError, match="cannot read the image"):
        rec.rgb(1)
    with pytest.raises(InputError, match="no masks"):
        rec.mask(0)


def test_bad_recordings(tmp_path):
    with pytest.raises(InputError, match="expected a recording folder"):
        Recording(tmp_path / "missing")
    (tmp_path / "r").mkdir()
    with pytest.raises(InputError, match="no camera.json"):
        Recording(tmp_path / "r")
    (tmp_path / "r" / "camera.json").write_text(json.dumps({"width": 3}))
    with pytest.raises(InputError, match="expected key 'K'"):
        Recording(tmp_path / "r")
    (tmp_path / "r" / "camera.json").write_text(json.dumps(camera_to_json(camera(), fps=10.0)))
    with pytest.raises(InputError, match="no RGB frames"):
        Recording(tmp_path / "r")


def test_staged_directory_leaves_nothing_on_failure(tmp_path):
    with pytest.raises(RuntimeError):
        with staged_directory(tmp_path / "out") as stage:
            (stage / "half.png").write_bytes(b"x")
            raise RuntimeError("boom")
    assert list(tmp_path.iterdir()) == []


def test_mp4_rgb(tmp_path):
    pytest.importorskip(
        "imageio_ffmpeg", reason="MP4 needs the 'video' extra (imageio, imageio-ffmpeg)"
    )
    folder = tmp_path / "rec"
    folder.mkdir()
    (folder / "camera.json").write_text(json.dumps(camera_to_json(camera(), fps=10.0)))
    solid = [np.full((24, 32, 3), (40 * i, 100, 200 - 40 * i), dtype=np.uint8) for i in range(5)]
    write_mp4(solid, folder / "rgb.mp4", fps=10)
    rec = Recording(folder)
    assert len(rec) == 5
    for i in (0, 4, 2):
        got = rec.rgb(i).astype(int)
        assert got.shape == (24, 32, 3)
        assert np.abs(got.mean(axis=(0, 1)) - solid[i][0, 0]).max() < 12  # lossy codec
