"""Pose model files: safetensors with the config, the object list and a training summary in
the metadata (all JSON text). Loading checks the format and says what differs."""

from __future__ import annotations

import json
from pathlib import Path

from foonkit.errors import InputError

from .config import PoseConfig
from .network import PoseNet

FORMAT = "foonkit-pose/1"


def save_model(
    model: PoseNet, path: Path, objects: list[str], summary: dict, extra: dict | None = None
) -> None:
    """Write ``model`` to ``path`` atomically (a temporary file renamed into place)."""
    from safetensors.torch import save_file

    path = Path(path)
    tensors = {k: v.detach().cpu().contiguous() for k, v in model.state_dict().items()}
    metadata = {
        "format": FORMAT,
        "config": model.config.to_json(),
        "objects": json.dumps(objects),
        "summary": json.dumps(summary, sort_keys=True),
        **{k: json.dumps(v, sort_keys=True) for k, v in (extra or {}).items()},
    }
    tmp = path.with_name(f".{path.name}.partial")
    try:
        save_file(tensors, str(tmp), metadata=metadata)
        tmp.replace(path)
    finally:
        tmp.unlink(missing_ok=True)


def read_metadata(path: Path) -> dict[str, str]:
    from safetensors import safe_open

    path = Path(path)
    if not path.is_file():
        raise InputError("no such pose model file", where=str(path))
    try:
        with safe_open(str(path), "pt") as f:
            return dict(f.metadata() or {})
    except Exception as exc:  # safetensors raises its own error types for a bad header
        raise InputError(f"not a safetensors file: {exc}", where=str(path)) from None


def load_model(path: Path, device: str = "cpu") -> tuple[PoseNet, list[str], dict]:
    """The model in ``path`` (eval mode), its object list and its training summary."""
    from safetensors.torch import load_file

    meta = read_metadata(path)
    if meta.get("format") != FORMAT:
        raise InputError(
            f"expected a foonkit pose model (metadata format {FORMAT!r}), found format "
            f"{meta.get('format')!r}",
            where=str(path),
        )
    config = PoseConfig.from_json(meta["config"], str(path))
    objects = json.loads(meta["objects"])
    model = PoseNet(config, len(objects))
    state = load_file(str(path))
    want = model.state_dict()
    missing = sorted(set(want) - set(state))
    unexpected = sorted(set(state) - set(want))
    wrong = sorted(k for k in set(want) & set(state) if want[k].shape != state[k].shape)
    if missing or unexpected or wrong:
        first = (missing or unexpected or wrong)[0]
        raise InputError(
            f"the weights do not fit the {config.name!r} config in their metadata: "
            f"{len(missing)} missing, {len(unexpected)} unexpected, {len(wrong)} of another "
            f"shape (first: {first})",
            where=str(path),
        )
    model.load_state_dict(state)
    model.to(device).eval()
    return model, objects, json.loads(meta.get("summary", "{}"))
