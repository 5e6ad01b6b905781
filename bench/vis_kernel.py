"""Which part of the visibility maps leaks at real scale: the PCSS kernel or the map's viewpoint.

    python bench/vis_kernel.py [--shots veach_ajar …] [--cap 0.05] [--counts 64 256 1024]

Per standard shot (bench/real_shots.py, ../shared/scenes) at 48 × 27 on the numpy backend, VSGL's
shadowed over unshadowed mean (luminance) with the visibility maps' lookups as they are
(core/visibility.pairwise_visibility: a blocker search and PCF taps up to SEARCH_MAX = 0.45 rad
around the direction to the receiver, each compared with the receiver's tangent plane) and as
point lookups (SEARCH_SIGMAS = 0, SEARCH_MAX → 0: only the direction from the map's centre to the
receiver), with ``--cap`` the kernel's ceiling SEARCH_MAX lowered to that many radians, and with
``--counts`` at those VSGL counts with one map per VSGL (GLSL, the default kernel: visibility from
finer clusters), against the ray-cast brute force's ratio from the scoreboard
(docs/real_scenes.json, the same ¼ of 192 × 108). Prints a table.
"""
import argparse
import json
import os
import sys

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)
sys.path.insert(0, os.path.join(ROOT, "bench"))

import bpy  # noqa: E402

import real_shots  # noqa: E402
import vsgl_addon.core.visibility as cvis  # noqa: E402
from vsgl_addon.frame import FrameSettings, run_frame  # noqa: E402
from vsgl_addon.gpu.context import call_with_gpu_context  # noqa: E402
from vsgl_addon.gpu.raster import rasterize  # noqa: E402

LUMA = np.array([0.2126, 0.7152, 0.0722])
W, H = 48, 27


def mean(snap, **kw):
    kw.setdefault("backend", "numpy")
    fr = call_with_gpu_context(lambda: run_frame(snap, rasterize, FrameSettings(**kw)))
    return float((fr.passes["VSGL Indirect"][:, :3] @ LUMA).mean())


def oracle_ratios():
    path = os.path.join(ROOT, "docs", "real_scenes.json")
    if not os.path.exists(path):
        return {}
    out = {}
    for r in json.load(open(path))["results"]:
        s = r["sources"]
        if "brute" in s and "brute_noshadow" in s:
            out[r["shot"]] = s["brute"]["mean_ratio"] / max(s["brute_noshadow"]["mean_ratio"], 1e-30)
    return out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--shots", nargs="+", default=["veach_ajar", "veach_point", "sponza_sun", "washitsu",
                                                   "cornell_emissive", "cornell_spot"])
    ap.add_argument("--cap", type=float, help="also with the kernel capped at this many radians")
    ap.add_argument("--counts", type=int, nargs="*", default=[], help="also at these VSGL counts, a map each")
    args = ap.parse_args()
    if not real_shots.available():
        sys.exit("../shared/scenes is missing")
    oracle = oracle_ratios()
    kernel = (cvis.SEARCH_SIGMAS, cvis.SEARCH_MAX)
    capped = "" if args.cap is None else f" | capped at {args.cap} rad"
    capped += "".join(f" | {k} VSGLs (GLSL)" for k in args.counts)
    print(f"shot | shadowed/unshadowed: PCSS taps | point lookups{capped} | ray-cast brute force")
    for shot in args.shots:
        scene = real_shots.build(shot)
        snap = real_shots.snapshot(scene, W, H)
        un = max(mean(snap, visibility="off"), 1e-30)
        cvis.SEARCH_SIGMAS, cvis.SEARCH_MAX = kernel
        soft = mean(snap) / un
        cvis.SEARCH_SIGMAS, cvis.SEARCH_MAX = 0.0, 1e-6
        hard = mean(snap) / un
        cap = ""
        if args.cap is not None:
            cvis.SEARCH_SIGMAS, cvis.SEARCH_MAX = kernel[0], args.cap
            cap = f" | {mean(snap) / un:.3f}"
        cvis.SEARCH_SIGMAS, cvis.SEARCH_MAX = kernel
        for k in args.counts:
            glsl = {"backend": "glsl", "vsgl_count": k}
            cap += f" | {mean(snap, visibility_maps=k, **glsl) / max(mean(snap, visibility='off', **glsl), 1e-30):.3f}"
        ref = oracle.get(shot)
        print(f"{shot} | {soft:.3f} | {hard:.3f}{cap} | {'–' if ref is None else f'{ref:.3f}'}")


if __name__ == "__main__":
    main()
