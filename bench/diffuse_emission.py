"""The diffuse VSGLs' emission lobe against the brute-force VPL sum, without Blender.

A spot-lit diffuse wall beside a diffuse floor (core.synthetic.wall_and_floor, specular off):
the floor's diffuse indirect from VSGLs over that from the brute force on the same RSM, per
clustering and receiver model. Before core/sg.lambert_cluster_emission the ratio was 0.90 at one
VSGL per texel (the vMF stand-in of each texel's cos⁺θ/π lobe, docs/numerics.md).

    python bench/diffuse_emission.py
"""
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from vsgl_addon.core import reference, shading, synthetic, vsgl  # noqa: E402


def main():
    quads, (lp, la, lfov, li), (cp, cf, cfov) = synthetic.wall_and_floor()
    for q in quads:
        q.specular = (0.0, 0.0, 0.0)
    rsm = synthetic.spot_rsm(quads, lp, la, lfov, 64, li)
    g = synthetic.camera_gbuffer(quads, cp, cf, cfov, 64, 36)
    floor = g.valid & (g.normal[:, 2] > 0.5)
    bf = reference.vpl_brute_force(g, rsm).diffuse[floor].mean()
    print("| clustering | VSGLs | model | floor diffuse VSGL / brute force |\n|---|---|---|---|")
    for clustering, count in (("texels", None), ("importance", 64), ("importance", 1024)):
        vs = vsgl.generate(rsm, clustering, count=count)
        for model in ("pg2015", "sg2024"):
            got = shading.shade(g, vs, model, dtype=np.float64).diffuse[floor].mean()
            print(f"| {clustering} | {len(vs)} | {model} | {got / bf:.4f} |")


if __name__ == "__main__":
    main()
