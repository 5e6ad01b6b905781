"""Why the brute force is 2–8 % darker than Cycles at 10° elevation on the material sweep: per
image row, the pixels each lights, and the ratio over the pixels both light.

    python bench/coverage_check.py

Measured: over the pixels both render the brute force is at 1.006 of Cycles; the deficit is the
floor's boundary rows, which Cycles' anti-aliased pixels partly cover and the one-sample raster
misses (docs/numerics.md).
"""
import os, sys, tempfile
sys.path.insert(0, "bench"); sys.path.insert(0, "."); sys.path.insert(0, "tools")
os.environ.setdefault("BLENDER_USER_RESOURCES", tempfile.mkdtemp())
import bpy
import material_response as mr
import numpy as np
tmp = tempfile.mkdtemp()
mr.install_vsgl(tmp)
bpy.ops.wm.read_homefile(use_empty=True)
sc = mr.build_scene(0.0, 0.2, 2.0, 10.0, 64, 36)
halves, _ = mr.cycles_components(sc, tmp, 256)
c = (halves["diffuse"][0] + halves["glossy"][0] + halves["diffuse"][1] + halves["glossy"][1]).reshape(36, 64, 3) / 2
imgs, _, _, _ = mr.vsgl_components(sc, tmp, "REFERENCE", rsm=32)
v = (imgs["diffuse"] + imgs["glossy"]).reshape(36, 64, 3)
cyc_cov = (c.sum(-1) > 0); bf_cov = (v.sum(-1) > 0)
print("pixels lit: Cycles", cyc_cov.sum(), "BF", bf_cov.sum(), "both", (cyc_cov & bf_cov).sum())
rows_c = cyc_cov.sum(1); rows_b = bf_cov.sum(1)
print("per row Cycles", rows_c.tolist()); print("per row BF    ", rows_b.tolist())
both = cyc_cov & bf_cov
print("ratio over common pixels", v[both].mean() / c[both].mean(), "overall", v.mean() / c.mean())
# per row ratio
print([round(float(v[i].sum() / max(c[i].sum(), 1e-12)), 3) for i in range(v.shape[0])])
