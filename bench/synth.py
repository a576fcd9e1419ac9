"""Rendering speed of ``foonkit synth`` at 320x240 (or --size), against a named baseline.

Baseline: a bare pybullet TinyRenderer ``getCameraImage`` call on the same scene and camera
(no ground truth, no PNG encoding, no files), measured in the same run. Reported:

- bare TinyRenderer frames/s (the baseline);
- foonkit's ``Renderer.render`` frames/s (RGB + metric depth + segmentation as numpy);
- a whole recording (script, render, masks, bboxes, poses, PNG writing, annotations, plan):
  frames/s and seconds per recording, and its ratio to the baseline.

Run: ``.venv/bin/python bench/synth.py [--size 320x240] [--fps 15] [--repeat 3]``.
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--size", default="320x240")
    parser.add_argument("--fps", type=float, default=15.0)
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--furniture", default="side_table")
    args = parser.parse_args()

    import pybullet as p

    from foonkit.commands.synth import parse_size
    from foonkit.synth.generate import (
        default_scene_path,
        load_scene,
        sample_variant,
        synthesize,
    )
    from foonkit.synth.render import Renderer, gl_projection, gl_view
    from foonkit.synth.script import run_script

    size = parse_size(args.size)
    scene_path = default_scene_path(args.furniture)
    scene, furniture = load_scene(scene_path)
    rng = np.random.default_rng(0)
    variant = sample_variant(scene, furniture, size, rng)
    demo = run_script(furniture, variant.T_world_init, variant.T_world_hand_rest, args.fps, rng)
    frames = demo.frames[:: max(1, len(demo.frames) // 120)]

    with Renderer(furniture, variant.colors, scene.workbench.size, scene.workbench.color) as r:
        cam, light = variant.camera, variant.light
        view, proj = gl_view(cam), gl_projection(cam)

        def bare():
            p.getCameraImage(
                cam.width,
                cam.height,
                view,
                proj,
                renderer=p.ER_TINY_RENDERER,
                lightDirection=list(light.direction),
                shadow=1,
                physicsClientId=r.client,
            )

        def ours():
            r.render(cam, light)

        rates = {}
        for name, fn in (("bare TinyRenderer (baseline)", bare), ("foonkit Renderer.render", ours)):
            best = 0.0
            for _ in range(args.repeat):
                t0 = time.perf_counter()
                for f in frames:
                    r.set_poses(f.T_world, f.T_world_hand)
                    fn()
                best = max(best, len(frames) / (time.perf_counter() - t0))
            rates[name] = best

    whole = []
    for k in range(args.repeat):
        with tempfile.TemporaryDirectory() as tmp:
            s = synthesize(Path(tmp) / "rec", args.furniture, seed=k, size=size, fps=args.fps)
            whole.append((s["frames"], s["seconds"]))
    n_frames = statistics.median(n for n, _ in whole)
    seconds = statistics.median(t for _, t in whole)
    whole_rate = statistics.median(n / t for n, t in whole)

    base = rates["bare TinyRenderer (baseline)"]
    print(
        f"foonkit synth --furniture {args.furniture} at {size[0]}x{size[1]}, {args.fps:g} fps, "
        f"best/median of {args.repeat}"
    )
    for name, rate in rates.items():
        print(f"  {name:34s} {rate:7.1f} frames/s   ratio to baseline {rate / base:5.2f}")
    print(
        f"  {'whole recording (all files)':34s} {whole_rate:7.1f} frames/s   "
        f"ratio to baseline {whole_rate / base:5.2f}"
        f"   ({n_frames:.0f} frames, {seconds:.1f} s per recording)"
    )


if __name__ == "__main__":
    main()
