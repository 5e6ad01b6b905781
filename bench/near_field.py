"""Diffuse receivers near large flat clusters (issue 27, deliverable 3): the VSGL count dependence.

    python bench/near_field.py [--counts 16 64 256 1024] [--frames 2] [--backend glsl] [--bench]

``sponza_sun`` (../shared/scenes/README.md: Sponza, a sun of strength 5 along (0.35, 0.25, −1),
192 × 108, black world) with indirect shadows off, against the engine's brute force over the same
light views (``indirect = "reference"``, the oracle of the approximation): per VSGL count K the
image mean over the brute force's, the same ratio over the brute force's brightest 10 % of pixels
(luminance; pillar feet and walls beside the sunlit floor), relMSE against the brute force
(core.metrics.relmse) and the shading stage's time (median of ``--frames`` frames after a
warm-up; the scene from real_shots, ../shared/scenes). ``--bench`` adds bench/scenes.py's spot-lit scenes at 160 × 90 (relMSE against the
same brute force, shadows off), the no-regression check. Prints a table; run it on two
revisions (a ``git worktree`` of each; ``--cache`` shares their brute force) to compare them.
"""
import argparse
import os
import sys

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)
sys.path.insert(0, os.path.join(ROOT, "bench"))

import bpy  # noqa: E402

import real_shots  # noqa: E402

from run import frame_runner  # noqa: E402
from vsgl_addon.core.metrics import relmse  # noqa: E402
from vsgl_addon.frame import FrameSettings  # noqa: E402

LUMA = np.array([0.2126, 0.7152, 0.0722])


def sponza_sun(width=192, height=108):
    """The ``sponza_sun`` shot (real_shots) at ``width × height``; returns its scene."""
    scene = real_shots.build("sponza_sun")
    scene.render.resolution_x, scene.render.resolution_y = width, height
    return scene


def compare(name, snapshot, counts, frames, backend, cache=None):
    """Rows ``(K, mean ratio, top-10 % ratio, relMSE, shade ms)`` against the brute force."""
    from vsgl_addon.frame import run_frame
    from vsgl_addon.gpu.context import call_with_gpu_context
    from vsgl_addon.gpu.raster import rasterize
    run, _ = frame_runner(snapshot)
    path = None if cache is None else os.path.join(cache, f"{name}_brute.npy")
    if path is not None and os.path.exists(path):
        brute = np.load(path)
    else:
        brute = call_with_gpu_context(lambda: run_frame(
            snapshot, rasterize, FrameSettings(indirect="reference", visibility="off"))).passes["VSGL Indirect"]
        if path is not None:
            os.makedirs(cache, exist_ok=True)
            np.save(path, brute)
    lum = brute @ LUMA
    top = lum >= np.quantile(lum, 0.9)
    rows = []
    for k in counts:
        img, t = run(FrameSettings(vsgl_count=k, visibility="off", backend=backend), frames)
        rows.append((k, img.mean() / max(brute.mean(), 1e-30),
                     img[top].mean() / max(brute[top].mean(), 1e-30), relmse(img, brute), 1e3 * t["shade"]))
    return rows


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--counts", type=int, nargs="+", default=[16, 64, 256, 1024])
    ap.add_argument("--frames", type=int, default=2)
    ap.add_argument("--backend", default="glsl", choices=("glsl", "numpy"))
    ap.add_argument("--bench", action="store_true", help="also the spot-lit bench scenes")
    ap.add_argument("--cache", help="folder to keep the brute-force images in (they do not depend on the "
                    "VSGL code: two revisions can share them)")
    args = ap.parse_args([a for a in sys.argv[sys.argv.index("--") + 1:]] if "--" in sys.argv else sys.argv[1:])
    cases = []
    if real_shots.available():
        cases.append(("sponza_sun", sponza_sun, args.counts))
    else:
        print(f"skipping sponza_sun: {real_shots.SCENES} not found")
    if args.bench:
        import scenes

        def bench_scene(name):
            def build():
                bpy.ops.wm.read_homefile(use_empty=True)
                return scenes.build(name, 160, 90)
            return build
        cases += [(name, bench_scene(name), [64]) for name in ("open_room", "glossy_glossy", "grazing", "occluded")]
    print(f"backend {args.backend}, shadows off, against the brute force over the same RSMs (128²)")
    print(f"{'scene':>14} | {'K':>5} | {'mean/brute':>10} | {'top 10 %':>8} | {'relMSE':>7} | {'shade ms':>8}")
    for name, build, counts in cases:
        scene = build()
        for k, mean, top, err, ms in compare(name, real_shots.snapshot(scene), counts, args.frames, args.backend, args.cache):
            print(f"{name:>14} | {k:5d} | {mean:10.3f} | {top:8.3f} | {err:7.4f} | {ms:8.1f}", flush=True)


if __name__ == "__main__":
    main()
