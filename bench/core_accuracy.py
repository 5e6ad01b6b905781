"""Approximation error of each receiver model against the brute-force VPL sum (same RSM, no
visibility) on the synthetic spot-lit wall + glossy floor, for 2, 32, 512 and all-texel VSGLs.

    python bench/core_accuracy.py [--rsm 64] [--width 96 --height 64]

Prints a markdown table of relMSE (ε = 1e-2, top 0.01 % dropped) and shading time per model.
"""
import argparse
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from vsgl_addon.core import metrics, reference, shading, synthetic, vsgl  # noqa: E402


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--rsm", type=int, default=64)
    ap.add_argument("--width", type=int, default=96)
    ap.add_argument("--height", type=int, default=64)
    args = ap.parse_args()
    quads, light, cam = synthetic.wall_and_floor()
    rsm = synthetic.spot_rsm(quads, light[0], light[1], light[2], args.rsm, light[3])
    gb = synthetic.camera_gbuffer(quads, cam[0], cam[1], cam[2], args.width, args.height)
    t = time.perf_counter()
    ref = reference.vpl_brute_force(gb, rsm)
    print(f"brute force: {rsm.valid.sum()} VPLs x {gb.valid.sum()} pixels in {time.perf_counter() - t:.1f} s")
    levels = int(np.log2(args.rsm))
    configs = [(f"{2 * (args.rsm >> l) ** 2}" if l < levels else "2", "tiles", {"level": l})
               for l in (levels, levels - 2, levels - 4)] + [("all texels", "texels", {})]
    print("| VSGLs | " + " | ".join(f"{m} relMSE (ms)" for m in shading.MODELS) + " |")
    print("|---" * (len(shading.MODELS) + 1) + "|")
    for label, clustering, kw in configs:
        vs = vsgl.generate(rsm, clustering, **kw)
        cells = []
        for m in shading.MODELS:
            t = time.perf_counter()
            out = shading.shade(gb, vs, m, dtype=np.float32)
            ms = 1000 * (time.perf_counter() - t)
            cells.append(f"{metrics.relmse(out.total, ref.total):.4f} ({ms:.0f})")
        print(f"| {label} ({len(vs)}) | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
