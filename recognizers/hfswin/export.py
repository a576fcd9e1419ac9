"""Write a float16 copy of a weights file (same metadata), e.g. for bundling.

``python -m foonkit.recognizers.hfswin.export IN.safetensors OUT.safetensors``

The network runs in float32 either way: loading converts the tensors (buffers such as the
relative position index keep their integer type).
"""

from __future__ import annotations

import sys
from pathlib import Path

from foonkit.errors import FoonkitError


def export_half(src: Path, dst: Path) -> int:
    """Copy ``src`` to ``dst`` with floating-point tensors in float16; returns the bytes."""
    import torch
    from safetensors.torch import save_file

    from foonkit.io.atomic import atomic_path

    from .weights import read_weights

    _, tensors, metadata = read_weights(src)
    half = {k: (v.half() if v.is_floating_point() else v).contiguous() for k, v in tensors.items()}
    assert all(v.dtype != torch.float32 for v in half.values() if v.is_floating_point())
    with atomic_path(dst) as tmp:
        save_file(half, str(tmp), metadata=metadata)
    return Path(dst).stat().st_size


def main(argv: list[str]) -> int:
    if len(argv) != 2:
        print("usage: python -m foonkit.recognizers.hfswin.export IN.safetensors OUT.safetensors")
        return 2
    try:
        size = export_half(Path(argv[0]), Path(argv[1]))
    except FoonkitError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(f"wrote {argv[1]}: {size / 1e6:.2f} MB (float16)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
