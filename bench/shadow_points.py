"""How many points of each VSGL's cluster its indirect shadows must be seen from.

    python bench/shadow_points.py [--shots veach_ajar …] [--points 1 2 4 8] [--backend numpy]

Per standard shot (bench/real_shots.py, ../shared/scenes) at 48 × 27: VSGL's shadowed over
unshadowed mean (luminance) at the default settings with Shadow Points (FrameSettings.
visibility_points: each VSGL's cluster split that many times, a visibility map and one lookup
each, core/visibility.py) set to each of ``--points``, against the ray-cast brute force's
shadowed over unshadowed mean over the same RSMs (32² per face; washitsu's 62 light views 16²),
and the frame's visibility time. Prints a table.

The means' ratio also moves with how VSGL's unshadowed light is spread over the image (Veach
Ajar's is more on the floor, which the ray cast shadows most), so each cell also gives the
per-pixel visibility error: with r and r_o VSGL's and the ray cast's shadowed/unshadowed per
pixel and u VSGL's unshadowed image, the bias ``Σu(r − r_o) / Σu·r_o`` and the error
``Σu|r − r_o| / Σu·r_o`` (what VSGL's shadows add to or take from its own unshadowed light,
against the ray cast's at each pixel; the error includes the brute force's 32² noise).
"""
import argparse
import os
import sys
import time

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)
sys.path.insert(0, os.path.join(ROOT, "bench"))

import bpy  # noqa: E402,F401

import real_shots  # noqa: E402
from vsgl_addon.frame import FrameSettings, run_frame  # noqa: E402
from vsgl_addon.gpu.context import call_with_gpu_context  # noqa: E402
from vsgl_addon.gpu.raster import rasterize  # noqa: E402

LUMA = np.array([0.2126, 0.7152, 0.0722])
W, H = 48, 27
#: the brute force's RSM side per face (washitsu: 62 light views, bench/real_scenes.BRUTE_RSM)
BRUTE_RSM = {"washitsu": 16}


def frame(snap, **kw):
    """(luminance of VSGL Indirect per pixel, visibility seconds) of one frame."""
    fr = call_with_gpu_context(lambda: run_frame(snap, rasterize, FrameSettings(**kw)))
    secs = fr.timings.get("visibility maps", 0.0) + fr.timings.get("visibility", 0.0)
    return np.asarray(fr.passes["VSGL Indirect"][:, :3] @ LUMA, np.float64), secs


def per_pixel(shadowed, unshadowed, oracle_ratio):
    """(bias, error) of a shadowed/unshadowed pair per pixel against the oracle's ratio (module
    docstring)."""
    r = np.where(unshadowed > 0, shadowed / np.maximum(unshadowed, 1e-30), 1.0)
    ref = max(float((unshadowed * oracle_ratio).sum()), 1e-30)
    return (float((unshadowed * (r - oracle_ratio)).sum() / ref),
            float((unshadowed * np.abs(r - oracle_ratio)).sum() / ref))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--shots", nargs="+", default=["veach_ajar", "veach_point", "sponza_sun", "washitsu",
                                                   "cornell_emissive", "cornell_spot"])
    ap.add_argument("--points", type=int, nargs="+", default=[1, 2, 4])
    ap.add_argument("--backend", default="numpy", choices=["numpy", "glsl"])
    args = ap.parse_args()
    if not real_shots.available():
        sys.exit("../shared/scenes is missing")
    print("shot | " + " | ".join(f"{p} point{'s' * (p > 1)}: mean (bias / error)" for p in args.points)
          + " | ray-cast brute force | visibility s at each")
    for shot in args.shots:
        snap = real_shots.snapshot(real_shots.build(shot), W, H)
        rsm = BRUTE_RSM.get(shot, 32)
        shad = frame(snap, indirect="reference", rsm_resolution=rsm)[0]
        free = frame(snap, indirect="reference", visibility="off", rsm_resolution=rsm)[0]
        oracle = shad.mean() / max(free.mean(), 1e-30)
        oracle_ratio = np.where(free > 0, shad / np.maximum(free, 1e-30), 1.0)
        un = frame(snap, backend=args.backend, visibility="off")[0]
        cells, secs = [], []
        for p in args.points:
            t = frame(snap, backend=args.backend, visibility_points=p)
            ratio = t[0].mean() / max(un.mean(), 1e-30)
            bias, err = per_pixel(t[0], un, oracle_ratio)
            cells.append(f"{ratio:.3f} ({ratio / oracle - 1:+.1%}; {bias:+.3f} / {err:.3f})")
            secs.append(f"{t[1]:.2f}")
        print(f"{shot} | " + " | ".join(cells) + f" | {oracle:.3f} | " + ", ".join(secs), flush=True)


if __name__ == "__main__":
    main()
