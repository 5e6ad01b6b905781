"""The diffuse VSGLs' emission lobe against the brute-force VPL sum, without Blender.

A spot-lit diffuse wall beside a diffuse floor (core.synthetic.wall_and_floor, specular off):
the floor's diffuse indirect from VSGLs over that from the brute force on the same RSM, per
clustering and receiver model. Before core/sg.lambert_cluster_emission the ratio was 0.90 at one
VSGL per texel (the vMF stand-in of each texel's cos⁺θ/π lobe, docs/numerics.md).

    python bench/diffuse_emission.py [--rough]

``--rough``: the same scene with a glossy floor (F = 1, specular 0.9) per floor roughness, the
floor's glossy indirect from 64 VSGLs over the brute force's, with the ASG × SG product and with
the rough-receiver shortcut (the BRDF at the light's axis) — the measurement behind the shortcut's
default (roughness 0.6).
"""
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from vsgl_addon.core import reference, shading, synthetic, vsgl  # noqa: E402


def rough():
    print("| floor roughness | ASG × SG | rough shortcut |\n|---|---|---|")
    for r in (0.5, 0.6, 0.7, 0.8, 1.0):
        quads, (lp, la, lfov, li), (cp, cf, cfov) = synthetic.wall_and_floor(floor_roughness=r)
        quads[0].albedo, quads[0].specular = (0.0, 0.0, 0.0), (0.9, 0.9, 0.9)
        quads[1].specular = (0.0, 0.0, 0.0)
        rsm = synthetic.spot_rsm(quads, lp, la, lfov, 48, li)
        g = synthetic.camera_gbuffer(quads, cp, cf, cfov, 48, 27)
        floor = g.valid & (g.normal[:, 2] > 0.5)
        bf = reference.vpl_brute_force(g, rsm).glossy[floor].mean()
        vs = vsgl.generate(rsm, "importance", count=64)
        got = [shading.shade(g, vs, "pg2015", dtype=np.float64, rough_cutoff=c).glossy[floor].mean() / bf
               for c in (None, 0.0)]
        print(f"| {r:g} | {got[0]:.4f} | {got[1]:.4f} |")


def main():
    if "--rough" in sys.argv[1:]:
        return rough()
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
