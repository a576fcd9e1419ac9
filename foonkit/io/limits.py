"""The bounds on what foonkit reads and makes, in one place.

Each bound keeps a hostile or broken input from costing minutes, gigabytes or a crash; going
over one is a one-line error that names the bound. README.md ("Limits") lists them; the tests
in ``tests/hardening`` go over each one.
"""

from __future__ import annotations

#: Bytes of any file foonkit parses (JSON, YAML, FOON text, CSV), after decompression.
MAX_FILE_BYTES = 1 << 30
#: Bytes of a YAML file (domains are YAML; the shipped ones are under 10 KB).
MAX_YAML_BYTES = 16 << 20
#: Nodes of a YAML document after its aliases are expanded (a "billion laughs" file has 10^9).
MAX_YAML_NODES = 1_000_000
#: Nesting of arrays and objects in JSON and YAML (pydantic's JSON reader stops at 200 too).
MAX_DEPTH = 200
#: Largest magnitude of an integer in JSON: 2^53, the integers a double holds exactly (I-JSON,
#: RFC 7493), so frame numbers and counts never overflow 64-bit arithmetic.
MAX_INT = 2**53
#: Largest frame number (about 2.7 years of video at 25 fps).
MAX_FRAME = 2**31 - 1
#: Bytes of one CSV field (IKEA ASM predictions carry a 33-class probability object per row).
MAX_CSV_FIELD = 1 << 20
#: Domain states the plan decoder may have to enumerate: per object class the multisets of
#: its instances' states, multiplied over classes (the shipped domains have 140 to 2,700).
MAX_DECODER_STATES = 20_000
#: Instances of one object class in a domain.
MAX_INSTANCES = 64
#: Pixels on a side of a recording frame, and pixels in it (PIL's own bomb check is 179 Mpx).
MAX_IMAGE_SIDE = 16384
MAX_IMAGE_PIXELS = 64_000_000
#: ``foonkit synth``: image side, pixels per image, frames per recording, recordings per
#: dataset, and the longest a labelled action may be made to last.
MAX_SYNTH_SIDE = 4096
MAX_SYNTH_PIXELS = 2560 * 1600
MAX_SYNTH_FRAMES = 20_000
MAX_SYNTH_COUNT = 10_000
MAX_MIN_ACTION_FRAMES = 1_000
#: Bytes of a recognizer weights file (the bundled hfswin model is 8.9 MB; the largest config
#: in float32 is under 200 MB).
MAX_WEIGHTS_BYTES = 2 << 30


def size_text(n: int) -> str:
    """``1073741824`` -> ``'1 GiB'``."""
    for unit, scale in (("GiB", 1 << 30), ("MiB", 1 << 20), ("KiB", 1 << 10)):
        if n >= scale:
            value = n / scale
            return f"{value:.0f} {unit}" if value == int(value) else f"{value:.1f} {unit}"
    return f"{n} bytes"
