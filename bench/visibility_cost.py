"""What indirect shadows cost per frame, against the shading they multiply (no Cycles).

    .venv/bin/python bench/visibility_cost.py [--scenes occluded two_rooms] [--sizes 480x270 1920x1080]
                                              [--repeats 5] [--json PATH]

GLSL backend, 128 VSGLs, RSM 128². Per scene and size the configurations shadows off / Quarter /
Half / Full run interleaved ``repeats`` times (after a warm-up that compiles the shaders); each
row gives the median frame time and its stages, and the visibility's cost as the frame's excess
over shadows off (the GPU runs asynchronously, so the stage clocks alone can shift work between
stages; the difference of whole frames cannot). ``bench/gpu_check.sh`` runs it on a real GPU.

``--proxy``: the caster proxy instead (core/visibility.caster_proxy): ``open_room`` with a
102 k-triangle ball at 160×90, the maps drawn over the full geometry and over the proxy — their
times and the relMSE between the two images.
"""
import argparse
import json
import os
import sys
import time

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

CONFIGS = (("off", dict(visibility="off")), ("quarter", dict(visibility_scale=4)),
           ("half", dict(visibility_scale=2)), ("full", dict(visibility_scale=1)))


def measure(name, w, h, repeats):
    import bpy
    import scenes
    from vsgl_addon.gpu.context import call_with_gpu_context
    from vsgl_addon.gpu.raster import rasterize
    from vsgl_addon.frame import FrameSettings, run_frame
    from vsgl_addon.scene.export import export_scene
    scene = scenes.build(name, w, h)
    with bpy.context.temp_override(scene=scene, view_layer=scene.view_layers[0]):
        snap = export_scene(bpy.context.evaluated_depsgraph_get(), w, h)
    runs = {key: [] for key, _ in CONFIGS}

    def body():
        for rep in range(repeats + 1):
            for key, kw in CONFIGS:
                st = FrameSettings(rsm_resolution=128, clustering="importance", vsgl_count=128, backend="glsl", **kw)
                t = time.perf_counter()
                res = run_frame(snap, rasterize, st)
                if rep:                       # the first round compiles the shaders
                    runs[key].append((time.perf_counter() - t, res.timings))
    call_with_gpu_context(body)
    bpy.data.scenes.remove(scene)
    rows = []
    off = float(np.median([r[0] for r in runs["off"]]))
    shade_off = float(np.median([r[1]["shade"] for r in runs["off"]]))
    for key, _ in CONFIGS:
        frame = float(np.median([r[0] for r in runs[key]]))
        stages = {k: float(np.median([r[1][k] for r in runs[key]])) for k in runs[key][0][1]}
        rows.append({"scene": name, "size": [w, h], "config": key, "frame_ms": 1e3 * frame,
                     "stage_ms": {k: 1e3 * v for k, v in stages.items()},
                     "visibility_ms": 1e3 * (frame - off), "over_shading": (frame - off) / max(shade_off, 1e-9)})
    return rows


def proxy_check():
    import bpy
    import scenes
    from vsgl_addon.core import visibility as cvis
    from vsgl_addon.core.metrics import relmse
    from vsgl_addon.demo import _material, _sphere
    from vsgl_addon.gpu.context import call_with_gpu_context
    from vsgl_addon.gpu.raster import rasterize
    from vsgl_addon.frame import FrameSettings, run_frame
    from vsgl_addon.scene.export import export_scene
    w, h = 160, 90
    scene = scenes.build("open_room", w, h)
    _sphere("Ball", 0.9, (1.2, 0.6, 0.9), _material("Grey", (0.5, 0.5, 0.5), roughness=0.8), scene.collection,
            segments=320, rings=160)
    with bpy.context.temp_override(scene=scene, view_layer=scene.view_layers[0]):
        snap = export_scene(bpy.context.evaluated_depsgraph_get(), w, h)
    st = FrameSettings(rsm_resolution=128, clustering="importance", vsgl_count=128, backend="glsl")
    out, limit0 = {}, cvis.PROXY_TRIANGLES
    for label, limit in (("proxy", limit0), ("full", 10 ** 12)):
        cvis.PROXY_TRIANGLES = limit
        rs = call_with_gpu_context(lambda: [run_frame(snap, rasterize, st) for _ in range(3)])[1:]
        out[label] = (rs[-1].passes["VSGL Indirect"].astype(np.float64),
                      1e3 * float(np.median([r.timings["visibility maps"] for r in rs])))
    cvis.PROXY_TRIANGLES = limit0
    print(f"{snap.n_triangles} triangles: visibility maps over the full geometry {out['full'][1]:.0f} ms, over the "
          f"proxy {out['proxy'][1]:.0f} ms; relMSE proxy vs full {relmse(out['proxy'][0], out['full'][0]):.2e}")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--scenes", nargs="*", default=["occluded", "two_rooms"])
    ap.add_argument("--sizes", nargs="*", default=["480x270"])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--json", default=None)
    ap.add_argument("--proxy", action="store_true", help="the caster proxy's cost and error instead")
    args = ap.parse_args()
    if args.proxy:
        return proxy_check()
    from vsgl_addon.gpu.context import call_with_gpu_context
    import gpu
    print("GL renderer:", call_with_gpu_context(gpu.platform.renderer_get))
    out = []
    for name in args.scenes:
        for size in args.sizes:
            w, h = map(int, size.split("x"))
            for row in measure(name, w, h, args.repeats):
                out.append(row)
                print(f"{name:10s} {size:9s} {row['config']:8s} frame {row['frame_ms']:8.1f} ms, "
                      f"visibility {row['visibility_ms']:7.1f} ms = {row['over_shading']:.2f}× the shading "
                      f"(shade {row['stage_ms']['shade']:.1f} ms)", flush=True)
    if args.json:
        os.makedirs(os.path.dirname(os.path.abspath(args.json)), exist_ok=True)
        with open(args.json, "w") as fh:
            json.dump(out, fh, indent=1)


if __name__ == "__main__":
    main()
