"""Duration models (fit, files, folds) and the stress-test degradations."""

from __future__ import annotations

import json

import numpy as np
import pytest

from foonkit.decode.compiled import compile_domain
from foonkit.decode.degrade import (
    KINDS,
    background_distribution,
    degrade,
)
from foonkit.decode.durations import (
    Duration,
    DurationModel,
    fit_durations,
    folds_by_video,
    read_durations,
)
from foonkit.decode.priors import duration_terms
from foonkit.domains import load_domain
from foonkit.errors import InputError, UnknownName
from foonkit.io.ikea_asm import ACTION_CLASSES
from foonkit.schema.track import Track

SIDE = "ikea_lack_side_table"


def labels_track(video, segments):
    """A labels-only track from (label, n_frames) segments."""
    vocab = sorted({label for label, _ in segments})
    n = np.array([k for _, k in segments])
    starts = np.concatenate(([0], np.cumsum(n)[:-1]))
    return Track(
        video=video,
        labels=vocab,
        starts=starts,
        ends=starts + n - 1,
        label_idx=np.array([vocab.index(label) for label, _ in segments]),
    )


def test_fit_takes_a_low_quantile_and_the_mean_and_skips_background_and_rare_labels():
    spins = [("spin leg", k) for k in (100, 200, 300, 400, 500)]
    tracks = [
        labels_track("a", [("NA", 5), *spins[:3], ("pick up leg", 20)]),
        labels_track("b", [*spins[3:], ("NA", 7)]),
    ]
    model = fit_durations(tracks, quantile=0.0)
    assert model.get("spin leg") == Duration(100, 300.0)
    assert model.get("NA") is None and model.get("pick up leg") is None  # 1 < min_count
    assert model.videos == 2
    assert fit_durations(tracks, quantile=0.5).get("spin leg").min_frames == 300
    with pytest.raises(InputError, match="quantile"):
        fit_durations(tracks, quantile=1.0)


def test_durations_file_round_trip_and_bad_files(tmp_path):
    model = DurationModel((("spin leg", Duration(95, 390.5)),), 0.02, 117)
    path = tmp_path / "d.json"
    path.write_text(json.dumps(model.to_json()))
    assert read_durations(path) == model
    with pytest.raises(InputError, match="no such durations file"):
        read_durations(tmp_path / "none.json")
    path.write_text("{")
    with pytest.raises(InputError, match="cannot read"):
        read_durations(path)
    path.write_text(json.dumps({"kind": "plan"}))
    with pytest.raises(InputError, match="expected a durations file"):
        read_durations(path)
    bad = model.to_json()
    bad["labels"]["spin leg"] = {"min_frames": 50, "mean_frames": 10}
    path.write_text(json.dumps(bad))
    with pytest.raises(InputError, match="1 <= min_frames <= mean_frames"):
        read_durations(path)


def test_folds_cover_every_video_once_and_depend_on_the_seed():
    videos = [f"v{i}" for i in range(23)]
    folds = folds_by_video(videos, 5)
    assert sorted(v for f in folds for v in f) == sorted(videos)
    assert [len(f) for f in folds] == [5, 5, 5, 4, 4]
    assert folds == folds_by_video(reversed(videos), 5)
    assert folds != folds_by_video(videos, 5, seed=1)


def test_duration_terms_are_a_shifted_geometric_model():
    cd = compile_domain(load_domain(SIDE))
    c = cd.label_index["spin leg"]
    model = DurationModel((("spin leg", Duration(100, 300.0)),), 0.05, 1)
    dmin, per_frame, entry = duration_terms(cd, model, 1.0, 1.0)
    q = 1.0 / 201.0
    assert dmin[c] == 100 and dmin[cd.label_index["pick up leg"]] == cd.labels[1].min_frames
    assert per_frame[c] == pytest.approx(np.log1p(-q))
    # a step of d frames scores entry + d * per_frame = log q + (d - min) log(1 - q)
    d = 250
    assert entry[c] + d * per_frame[c] == pytest.approx(np.log(q) + (d - 100) * np.log1p(-q))
    assert per_frame[0] == 0 and entry[0] == 0
    half = duration_terms(cd, model, 0.5, 1.0)
    assert half[2][c] == pytest.approx(0.5 * entry[c])


def run_track(probs_rows, lengths):
    n = np.asarray(lengths)
    starts = np.concatenate(([0], np.cumsum(n)[:-1]))
    probs = np.asarray(probs_rows, dtype=np.float64)
    return Track(
        video="Lack_Side_Table/x",
        labels=ACTION_CLASSES,
        starts=starts,
        ends=starts + n - 1,
        label_idx=np.argmax(probs, axis=1),
        probs=probs,
    )


def dist(**named):
    row = np.full(len(ACTION_CLASSES), 0.01)
    for label, p in named.items():
        row[ACTION_CLASSES.index(label.replace("_", " "))] = p
    return row / row.sum()


@pytest.fixture
def track():
    rows = [
        dist(NA=0.9),
        dist(pick_up_leg=0.8),
        dist(NA=0.5, other=0.3),
        dist(spin_leg=0.7),
        dist(tighten_leg=0.6),
        dist(spin_leg=0.6),
    ]
    return run_track(rows, [10, 20, 30, 40, 50, 60])


def test_background_replacement_erases_the_chosen_action_runs(track):
    domain = load_domain(SIDE)
    nothing = background_distribution(track, domain)
    np.testing.assert_allclose(nothing, (10 * track.probs[0] + 30 * track.probs[2]) / 40)
    out = degrade(track, domain, "background", 0.5, np.random.default_rng(0))
    changed = np.flatnonzero(np.any(out.probs != track.probs, axis=1))
    assert len(changed) == 2 and set(changed) <= {1, 3, 4, 5}
    assert all(ACTION_CLASSES[out.label_idx[r]] == "NA" for r in changed)
    np.testing.assert_array_equal(out.probs[changed], [nothing, nothing])
    same = degrade(track, domain, "background", 0.5, np.random.default_rng(0))
    np.testing.assert_array_equal(same.probs, out.probs)  # seeded: repeatable
    assert degrade(track, domain, "background", 0.0, np.random.default_rng(0)).probs.tolist() == (
        track.probs.tolist()
    )


def test_confusion_swaps_within_the_part_and_split_cuts_a_gap(track):
    domain = load_domain(SIDE)
    out = degrade(track, domain, "confusion", 1.0, np.random.default_rng(3))
    leg_labels = {label for label, m in domain.labels.items() if m.roles["part"] == "leg"}
    for r in (1, 3, 4, 5):
        before, after = ACTION_CLASSES[track.label_idx[r]], ACTION_CLASSES[out.label_idx[r]]
        assert before != after and after in leg_labels
        assert out.probs[r].max() == track.probs[r].max()  # the same numbers, swapped
    cut = degrade(track, domain, "split", 1.0, np.random.default_rng(3))
    assert len(cut.starts) == 6 + 2 * 4
    assert cut.starts[0] == 0 and cut.ends[-1] == track.ends[-1]
    assert np.all(cut.starts[1:] == cut.ends[:-1] + 1)
    # run 1 (frames 10-29) became 10-15, a background gap 16-22, 23-29
    assert (cut.starts[1:4].tolist(), cut.ends[1:4].tolist()) == ([10, 16, 23], [15, 22, 29])
    assert ACTION_CLASSES[cut.label_idx[2]] == "NA"


def test_degrade_errors(track):
    domain = load_domain(SIDE)
    with pytest.raises(UnknownName, match="degradation"):
        degrade(track, domain, "blur", 0.1, np.random.default_rng(0))
    with pytest.raises(InputError, match=r"\[0, 1\]"):
        degrade(track, domain, "background", 1.5, np.random.default_rng(0))
    bare = Track(video="v", labels=["NA"], starts=np.array([0]), ends=np.array([4]))
    with pytest.raises(InputError, match="class probabilities"):
        degrade(bare, domain, "split", 0.1, np.random.default_rng(0))
    assert KINDS == ("background", "confusion", "split")
