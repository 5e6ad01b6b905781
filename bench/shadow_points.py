"""How many points of each VSGL's cluster its indirect shadows must be seen from.

    python bench/shadow_points.py [--shots veach_ajar …] [--points 1 2 4 8] [--backend numpy]

Per standard shot (bench/real_shots.py, ../shared/scenes) at 48 × 27: VSGL's shadowed over
unshadowed mean (luminance) at the default settings with Shadow Points (FrameSettings.
visibility_points: each VSGL's cluster split that many times, a visibility map and one lookup
each, core/visibility.py) set to each of ``--points``, against the ray-cast brute force's
shadowed over unshadowed mean over the same RSMs (32² per face; washitsu's 62 light views 16²),
and the frame's visibility time. Prints a table.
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
    """(mean luminance of VSGL Indirect, visibility seconds) of one frame."""
    fr = call_with_gpu_context(lambda: run_frame(snap, rasterize, FrameSettings(**kw)))
    secs = fr.timings.get("visibility maps", 0.0) + fr.timings.get("visibility", 0.0)
    return float((fr.passes["VSGL Indirect"][:, :3] @ LUMA).mean()), secs


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--shots", nargs="+", default=["veach_ajar", "veach_point", "sponza_sun", "washitsu",
                                                   "cornell_emissive", "cornell_spot"])
    ap.add_argument("--points", type=int, nargs="+", default=[1, 2, 4])
    ap.add_argument("--backend", default="numpy", choices=["numpy", "glsl"])
    args = ap.parse_args()
    if not real_shots.available():
        sys.exit("../shared/scenes is missing")
    print("shot | " + " | ".join(f"{p} point{'s' * (p > 1)}" for p in args.points)
          + " | ray-cast brute force | visibility s at each")
    for shot in args.shots:
        snap = real_shots.snapshot(real_shots.build(shot), W, H)
        rsm = BRUTE_RSM.get(shot, 32)
        oracle = (frame(snap, indirect="reference", rsm_resolution=rsm)[0]
                  / max(frame(snap, indirect="reference", visibility="off", rsm_resolution=rsm)[0], 1e-30))
        un = max(frame(snap, backend=args.backend, visibility="off")[0], 1e-30)
        cells, secs = [], []
        for p in args.points:
            t = frame(snap, backend=args.backend, visibility_points=p)
            ratio = t[0] / un
            cells.append(f"{ratio:.3f} ({ratio / oracle - 1:+.1%})")
            secs.append(f"{t[1]:.2f}")
        print(f"{shot} | " + " | ".join(cells) + f" | {oracle:.3f} | " + ", ".join(secs), flush=True)


if __name__ == "__main__":
    main()
