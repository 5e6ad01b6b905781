"""The visibility ratio's weights on sponza_sun (issue 27): VSGL with indirect shadows against
the engine's ray-cast brute force over the same light views.

    python bench/vis_ratio.py [--size 96 54] [--backend numpy glsl] [--cache DIR]

The ``sponza_sun`` shot (bench/near_field.py, ../shared/scenes/README.md) at ``--size``; the brute
force ``FrameSettings(indirect="reference", rsm_resolution=32)`` (shadows on: ray-cast per VPL),
VSGL at the defaults, shadows on and off. Prints per backend the image mean over the brute
force's (shadowed, and unshadowed against the unshadowed brute force at the same RSM), the same
over the brute force's brightest 10 % (luminance) and relMSE (core.metrics.relmse).
"""
import argparse
import os
import sys

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)
sys.path.insert(0, os.path.join(ROOT, "bench"))

from near_field import LUMA, snapshot_of, sponza_sun  # noqa: E402
from vsgl_addon.core.metrics import relmse  # noqa: E402
from vsgl_addon.frame import FrameSettings  # noqa: E402


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--size", type=int, nargs=2, default=[96, 54])
    ap.add_argument("--backend", nargs="+", default=["numpy", "glsl"], choices=("numpy", "glsl"))
    ap.add_argument("--cache", help="folder to keep the brute-force images in")
    args = ap.parse_args()
    from vsgl_addon.frame import run_frame
    from vsgl_addon.gpu.context import call_with_gpu_context
    from vsgl_addon.gpu.raster import rasterize
    snapshot = snapshot_of(sponza_sun(*args.size))

    def run(settings):
        return call_with_gpu_context(lambda: run_frame(snapshot, rasterize, settings)).passes["VSGL Indirect"]

    def brute(shadows):
        path = None if args.cache is None else os.path.join(
            args.cache, f"sponza_sun_{args.size[0]}x{args.size[1]}_brute{'' if shadows else '_off'}.npy")
        if path is not None and os.path.exists(path):
            return np.load(path)
        img = run(FrameSettings(indirect="reference", rsm_resolution=32,
                                visibility="maps" if shadows else "off"))
        if path is not None:
            os.makedirs(args.cache, exist_ok=True)
            np.save(path, img)
        return img

    ref = {True: brute(True), False: brute(False)}
    print("backend  shadows  mean/brute  top10%/brute  relMSE")
    lum_off = ref[False] @ LUMA
    for backend in args.backend:
        imgs = {}
        for shadows in (False, True):
            b = ref[shadows]
            top = b @ LUMA >= np.quantile(b @ LUMA, 0.9)
            img = imgs[shadows] = run(FrameSettings(backend=backend, visibility="maps" if shadows else "off"))
            print(f"{backend:7s}  {'on' if shadows else 'off':7s}  {img.mean() / max(b.mean(), 1e-30):10.3f}  "
                  f"{img[top].mean() / max(b[top].mean(), 1e-30):12.3f}  {relmse(img, b):6.3f}")
        # the shadow factor on/off per pixel (luminance) against the brute force's, weighted by
        # the brute force's unshadowed luminance: how well the visibility ratio does its own job
        lit = lum_off > 1e-6 * lum_off.max()
        f_b = np.where(lit, ref[True] @ LUMA / np.where(lit, lum_off, 1.0), 1.0)
        lv = imgs[False] @ LUMA
        f_v = np.where(lv > 1e-6 * lv.max(), imgs[True] @ LUMA / np.maximum(lv, 1e-30), 1.0)
        print(f"{backend:7s}  shadow factor: brute {ref[True].mean() / ref[False].mean():.3f}, VSGL "
              f"{imgs[True].mean() / imgs[False].mean():.3f}; per-pixel |f_VSGL - f_brute| weighted by "
              f"brute-off luminance {np.sum(np.abs(f_v - f_b) * lum_off) / lum_off.sum():.3f}")


if __name__ == "__main__":
    main()
