"""Which clusters light their receivers too weakly: each VSGL against the brute force over its own texels.

    python bench/cluster_account.py [--shot sponza_sun] [--count 64] [--top 12] [--width 96 --height 54]

One frame of a standard shot (bench/real_shots.py, ../shared/scenes) with a single light view (a
sun), indirect shadows off, numpy backend: the diffuse component's importance clusters
(core/vsgl.importance_labels, as the frame made them) and, per cluster, the image sum (luminance)
of its VSGL's diffuse term (core.shading.shade, planar model, float64) and of the brute-force VPL
sum over the cluster's own texels (core.reference.vpl_brute_force, F = 1 BRDFs on both sides, so the
two differ only by the approximation). Prints the totals and the clusters of largest brute force
with their ratio, spread, mean normal and the heights their texels take.
"""
import argparse
import dataclasses
import os
import sys

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)
sys.path.insert(0, os.path.join(ROOT, "bench"))

import bpy  # noqa: E402

import real_shots  # noqa: E402
from vsgl_addon.core import vsgl  # noqa: E402
from vsgl_addon.core.reference import vpl_brute_force  # noqa: E402
from vsgl_addon.core.shading import shade  # noqa: E402
from vsgl_addon.frame import FrameSettings, run_frame  # noqa: E402
from vsgl_addon.gpu.context import call_with_gpu_context  # noqa: E402
from vsgl_addon.gpu.raster import rasterize  # noqa: E402

LUMA = np.array([0.2126, 0.7152, 0.0722])


def subset(vs, i):
    """VSGL ``i`` of ``vs`` as a set of one."""
    pick = (lambda a: None if a is None else a[[i]])
    return vsgl.VSGLSet(vs.origin, vs.mean[[i]], vs.variance[[i]], vs.axis[[i]], vs.sharpness[[i]],
                        vs.power[[i]], vs.component[[i]], vs.texels[[i]], vs.variance_floor, {},
                        pick(vs.receivers), pick(vs.lift), pick(vs.normal), pick(vs.covariance), pick(vs.grid))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--shot", default="sponza_sun")
    ap.add_argument("--count", type=int, default=64)
    ap.add_argument("--top", type=int, default=12)
    ap.add_argument("--width", type=int, default=96)
    ap.add_argument("--height", type=int, default=54)
    args = ap.parse_args()
    if not real_shots.available():
        sys.exit("../shared/scenes is missing")
    scene = real_shots.build(args.shot)
    snap = real_shots.snapshot(scene, args.width, args.height)
    fr = call_with_gpu_context(lambda: run_frame(
        snap, rasterize, FrameSettings(vsgl_count=args.count, visibility="off", backend="numpy"),
        keep_intermediates=True))
    if len(fr.rsms) != 1:
        sys.exit(f"{args.shot} has {len(fr.rsms)} light views; this account takes a shot with one (a sun)")
    rsm, vs, g = fr.rsms[0], fr.vsgls, fr.gbuffer
    comps = vsgl.vpl_components(rsm)
    present = [c for c in (vsgl.DIFFUSE, vsgl.GLOSSY) if comps[c][1].sum() > 0]
    _, rel, _ = vsgl.local_frame(rsm, vs.origin, None)
    weight = comps[vsgl.DIFFUSE][1]
    labels = vsgl.importance_labels(rsm.shape, weight, max(1, args.count // len(present)), rel, rsm.normal)
    kept = np.flatnonzero(np.bincount(labels, weights=weight) > 0)
    diffuse = np.flatnonzero(vs.component == vsgl.DIFFUSE)
    assert diffuse.size == kept.size, (diffuse.size, kept.size)
    rsm_d = dataclasses.replace(rsm, specular=np.zeros_like(rsm.specular), material=None)
    g_d = dataclasses.replace(g, material=None)
    rows, tot_b, tot_v = [], 0.0, 0.0
    for c, i in zip(kept, diffuse):
        own = rsm.valid & (labels == c)
        b = float((np.asarray(vpl_brute_force(g_d, dataclasses.replace(rsm_d, valid=own)).diffuse) @ LUMA).sum())
        v = float((np.asarray(shade(g_d, subset(vs, i), model="planar", dtype=np.float64).diffuse) @ LUMA).sum())
        z = np.unique(np.round(rsm.position[own & (weight > 0), 2], 1))
        rows.append((b, v, int(c), float(np.sqrt(2.0 * vs.variance[i])), vs.normal[i], z))
        tot_b += b
        tot_v += v
    print(f"{args.shot}, {args.count} VSGLs, {args.width}×{args.height}: VSGL {tot_v:.3f} / brute force "
          f"{tot_b:.3f} = {tot_v / max(tot_b, 1e-30):.3f}")
    print("cluster | brute | VSGL | ratio | σ m | mean normal | texel heights (m)")
    for b, v, c, s, n, z in sorted(rows, key=lambda r: -r[0])[:args.top]:
        zs = f"{z.min():.1f} … {z.max():.1f} ({z.size} values)" if z.size else "–"
        print(f"{c} | {b:.3f} | {v:.3f} | {v / max(b, 1e-30):.3f} | {s:.2f} | {np.round(n, 2).tolist()} | {zs}")


if __name__ == "__main__":
    main()
