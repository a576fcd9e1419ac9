"""Weights files: safetensors with the config and the class lists in the metadata.

A file holds the network's tensors (``HFSwin.state_dict()``) and these metadata strings:
``format`` (``foonkit.hfswin/1``), ``config`` (the :class:`HFSwinConfig` as JSON), ``actions``
and ``parts`` (the class lists, JSON), ``domains`` (domain -> part classes, JSON) and
``training`` (a summary of the data and the run, JSON). Loading checks every one of them and
the tensor names and shapes against the config, and says what differs. Nothing is ever
unpickled.
"""

from __future__ import annotations

import json
from pathlib import Path

from foonkit.errors import InputError
from foonkit.io.atomic import atomic_path
from foonkit.io.ikea_asm import ACTION_CLASSES
from foonkit.io.limits import MAX_WEIGHTS_BYTES, size_text
from foonkit.io.quote import found_text

from .config import HFSwinConfig

FORMAT = "foonkit.hfswin/1"


def save_weights(
    path: Path,
    state: dict,
    config: HFSwinConfig,
    *,
    domains: dict[str, list[str]] | None = None,
    training: dict | None = None,
    extra: dict[str, str] | None = None,
) -> None:
    """Write ``state`` (name -> tensor) and the metadata atomically."""
    from safetensors.torch import save_file

    tensors = {k: v.detach().cpu().contiguous().clone() for k, v in state.items()}
    metadata = {
        "format": FORMAT,
        "config": config.to_json(),
        "actions": json.dumps(ACTION_CLASSES),
        "parts": json.dumps(list(config.seg_classes)),
        "domains": json.dumps(domains or {}, sort_keys=True),
        "training": json.dumps(training or {}, sort_keys=True),
        **(extra or {}),
    }
    with atomic_path(path) as tmp:
        save_file(tensors, str(tmp), metadata=metadata)


def read_weights(
    path: Path, *, expect_config: str | None = None
) -> tuple[HFSwinConfig, dict, dict]:
    """(config, tensors, metadata) of a weights file, checked; ``InputError`` naming the first
    problem otherwise (missing, corrupt, truncated, another format, config or class list)."""
    from safetensors import safe_open

    path = Path(path)
    where = str(path)
    if not path.is_file():
        found = "no such weights file" if not path.exists() else "not a regular file"
        raise InputError(f"expected a weights file (.safetensors): {found}", where=where)
    if path.stat().st_size > MAX_WEIGHTS_BYTES:
        raise InputError(
            f"the weights file is larger than foonkit reads ({size_text(MAX_WEIGHTS_BYTES)})",
            where=where,
        )
    try:
        with safe_open(str(path), framework="pt") as f:
            metadata = f.metadata() or {}
            config = _checked_metadata(metadata, where, expect_config)
            # names and shapes come from the header: a file that does not fit is refused
            # before any tensor is read
            check_shapes({k: tuple(f.get_slice(k).get_shape()) for k in f.keys()}, config, where)
            tensors = {k: f.get_tensor(k) for k in f.keys()}
    except InputError:
        raise
    except Exception as exc:  # safetensors raises its own error types for a damaged file
        detail = str(exc).splitlines()[0][:200] if str(exc) else type(exc).__name__
        raise InputError(
            f"cannot read the weights (not a safetensors file, or corrupt or truncated): {detail}",
            where=where,
        ) from None
    return config, tensors, metadata


def training_summary(metadata: dict, where: Path) -> dict:
    """The training summary in the weights' metadata (an object), or an ``InputError``."""
    try:
        training = json.loads(metadata.get("training", "{}"))
    except (ValueError, RecursionError):
        training = None
    if not isinstance(training, dict):
        raise InputError(
            "malformed weights metadata: 'training' is not a JSON object", where=str(where)
        )
    return training


def _checked_metadata(metadata: dict, where: str, expect_config: str | None) -> HFSwinConfig:
    """The config of the weights' metadata, with the class lists checked."""
    if metadata.get("format") != FORMAT:
        found = metadata.get("format", "no format field")
        raise InputError(
            f"expected hfswin weights (metadata format {FORMAT!r}), found {found_text(found)}",
            where=where,
        )
    try:
        actions = json.loads(metadata["actions"])
        parts = json.loads(metadata["parts"])
        config_text = metadata["config"]
    except KeyError as exc:
        raise InputError(f"malformed weights metadata: no {exc.args[0]!r}", where=where) from None
    except (ValueError, RecursionError) as exc:
        message = " ".join(str(exc).split())[:120]
        raise InputError(f"malformed weights metadata: {message}", where=where) from None
    if actions != ACTION_CLASSES:
        raise InputError(
            f"the weights predict {len(actions)} action classes ({_first_difference(actions)}); "
            f"foonkit expects the {len(ACTION_CLASSES)} IKEA ASM classes",
            where=where,
        )
    config = HFSwinConfig.from_json(config_text, where)
    if parts != list(config.seg_classes):
        raise InputError(
            f"the weights' part classes {found_text(parts)} do not match their config's "
            f"{config.seg_classes}",
            where=where,
        )
    if expect_config is not None and config.name != expect_config:
        raise InputError(
            f"the weights are of config {config.name!r}, expected {expect_config!r}", where=where
        )
    return config


def check_shapes(shapes: dict[str, tuple], config: HFSwinConfig, where: str) -> None:
    """Tensor name -> shape must be exactly those of the network the config describes."""
    from .model import HFSwin

    expected = {k: tuple(v.shape) for k, v in HFSwin(config).state_dict().items()}
    missing = sorted(set(expected) - set(shapes))
    unexpected = sorted(set(shapes) - set(expected))
    if missing or unexpected:
        raise InputError(
            f"the weights do not fit config {config.name!r}: {len(missing)} tensor(s) missing"
            + (f" (e.g. {missing[0]})" if missing else "")
            + f", {len(unexpected)} unexpected"
            + (f" (e.g. {found_text(unexpected[0])})" if unexpected else ""),
            where=where,
        )
    for key, shape in expected.items():
        if tuple(shapes[key]) != shape:
            raise InputError(
                f"the weights do not fit config {config.name!r}: {key} has shape "
                f"{tuple(shapes[key])}, the config gives {shape}",
                where=where,
            )


def load_model(path: Path, *, device: str = "cpu", expect_config: str | None = None):
    """(model in eval mode, metadata) from a weights file."""
    from .model import HFSwin

    config, tensors, metadata = read_weights(path, expect_config=expect_config)
    model = HFSwin(config)
    model.load_state_dict(tensors, strict=True)
    return model.to(device).eval(), metadata


def _first_difference(actions: list) -> str:
    for i, (a, b) in enumerate(zip(actions, ACTION_CLASSES, strict=False)):
        if a != b:
            return f"class {i} is {found_text(a)}, not {b!r}"
    return "a different number of classes"
