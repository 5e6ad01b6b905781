"""GLSL shading time of one frame (synthetic wall + floor, 480×270, 128 importance VSGLs, upload and
read-back included, median of 3 after a warm-up) for the extension in a given checkout — to
compare two versions on the same machine:

    git worktree add /tmp/old 946b57c
    python bench/shading_cost.py /tmp/old; python bench/shading_cost.py .

Measured on the 2-core llvmpipe VM (noisy: ±30 % run to run): pg2015 159–234 ms before the
Principled BSDF, 254–332 ms with it (per-VSGL Fresnel, coat branch, clamped-cosine emission).
"""
import os, sys, time, tempfile
root = os.path.abspath(sys.argv[1] if len(sys.argv) > 1 else ".")
sys.path.insert(0, root); sys.path.insert(0, os.path.join(root, "tools"))
os.environ.setdefault("BLENDER_USER_RESOURCES", tempfile.mkdtemp())
import numpy as np
import bpy
import subprocess
zipp = subprocess.run([sys.executable, os.path.join(root, "tools", "build_extension.py"), "--output", tempfile.mkdtemp()],
                      capture_output=True, text=True, check=True).stdout.strip().splitlines()[-1]
import vsgl_render
pkg = vsgl_render.install_extension(zipp)
import importlib
base = "bl_ext.user_default.vsgl.vsgl_addon"
syn = importlib.import_module(base + ".core.synthetic"); vsgl = importlib.import_module(base + ".core.vsgl")
gshade = importlib.import_module(base + ".gpu.shade"); ctx = importlib.import_module(base + ".gpu.context")
quads, (lp, la, lfov, li), (cp, cf, cfov) = syn.wall_and_floor()
rsm = syn.spot_rsm(quads, lp, la, lfov, 128, li)
gb = syn.camera_gbuffer(quads, cp, cf, cfov, 480, 270)
vs = vsgl.generate(rsm, "importance", count=128)
def job():
    out = {}
    for m in ("pg2015", "sg2024"):
        gshade.shade(gb, vs, m, width=480)
        ts = []
        for _ in range(3):
            t = time.perf_counter(); gshade.shade(gb, vs, m, width=480); ts.append(time.perf_counter() - t)
        out[m] = sorted(ts)[1]
    return out
print(root, {k: round(v * 1000, 1) for k, v in ctx.call_with_gpu_context(job).items()}, "ms (480x270, 128 VSGLs, GLSL incl. upload/read-back)")
