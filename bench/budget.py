"""Does the Time Budget rule meet its budget? Shading time against the budget, on this machine.

    .venv/bin/python bench/budget.py [--size 480x270] [--budgets 25 50 100 200] [--json docs/budget.json]

The rule (frame/settings.budget_vsgl_count) picks K VSGLs per source so that pixels × K × sources
≤ budget × throughput. First the throughput is measured once, on the demo scene with 64 VSGLs
(GLSL, the median shading time of three warm frames); then every scene — the demo (a spot and
the world's suns), the demo with its spot as a point light (six RSM faces), the Cornell box lit by
its emissive panel and the area-lit room (bench/area_scenes.py) — is rendered at each budget with
that throughput: the table gives the sources, the VSGLs the rule gave, the pairs as a share of
budget × throughput, and the measured shading time (median of three warm frames) against the
budget. Shading only: raster, generation and the visibility stages are not in the budget.
"""
import argparse
import json
import os
import sys

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path[:0] = [ROOT, os.path.join(ROOT, "bench")]


def scenes(w, h):
    import area_scenes
    import bpy
    from vsgl_addon.demo import build_demo_scene

    def point():
        scene = build_demo_scene(width=w, height=h)
        light = bpy.data.objects["Spot"]
        light.data.type = "POINT"
        light.location = (0.0, 0.0, 2.0)
        return scene
    return {"demo": lambda: build_demo_scene(width=w, height=h), "demo, point light": point,
            "cornell (emissive)": lambda: area_scenes.cornell(w, h), "area room": lambda: area_scenes.room(w, h)}


def shade_ms(snap, settings, repeats=3):
    """(median shading ms of ``repeats`` frames after a warm-up, the frame's statistics)."""
    from vsgl_addon.frame import run_frame
    from vsgl_addon.gpu.context import call_with_gpu_context
    from vsgl_addon.gpu.raster import rasterize
    times = []
    for i in range(repeats + 1):
        res = call_with_gpu_context(lambda: run_frame(snap, rasterize, settings))
        if i:
            times.append(1e3 * res.timings.get("shade", 0.0))
    return float(np.median(times)), res.stats


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--size", default="480x270")
    ap.add_argument("--budgets", type=float, nargs="+", default=[25.0, 50.0, 100.0, 200.0])
    ap.add_argument("--json", default=os.path.join(ROOT, "docs", "budget.json"))
    args = ap.parse_args()
    w, h = map(int, args.size.split("x"))
    import bpy

    class _Engine(bpy.types.RenderEngine):          # the scene builders pick the engine by name
        bl_idname = "VSGL"
        bl_label = "VSGL (bench)"
    bpy.utils.register_class(_Engine)
    from vsgl_addon.frame import FrameSettings
    from vsgl_addon.frame.run import sources
    from vsgl_addon.scene.export import export_scene

    def snapshot(build):
        bpy.ops.wm.read_homefile(use_empty=True)
        scene = build()
        with bpy.context.temp_override(scene=scene, view_layer=scene.view_layers[0]):
            return export_scene(bpy.context.evaluated_depsgraph_get(), w, h, None, 8)
    builds = scenes(w, h)
    snap = snapshot(builds["demo"])
    ms, st = shade_ms(snap, FrameSettings(backend="glsl", vsgl_count=64))
    throughput = st["vsgls"] * w * h / (ms * 1e-3) / 1e6
    print(f"throughput: {throughput:.1f} M pairs/s (demo, {st['vsgls']} VSGLs, {ms:.1f} ms at {w}×{h}, GLSL)\n")
    rows = []
    print("| scene | sources | light views | budget (ms) | VSGLs | pairs / (budget × throughput) | shading (ms) | "
          "shading / budget |")
    print("|---|---|---|---|---|---|---|---|")
    for name, build in builds.items():
        snap = snapshot(build)
        for budget in args.budgets:
            ms, st = shade_ms(snap, FrameSettings(backend="glsl", budget=(budget, throughput)))
            n = st["vsgls"]
            row = {"scene": name, "budget_ms": budget, "vsgls": n, "views": st["rsm_faces"], "shade_ms": ms,
                   "pair_share": n * w * h / (budget * 1e-3 * throughput * 1e6), "time_share": ms / budget}
            rows.append(row)
            print(f"| {name} | {sources_of(snap, sources)} | {st['rsm_faces']} | {budget:g} | {n} | {row['pair_share']:.2f} | "
                  f"{ms:.1f} | "
                  f"{row['time_share']:.2f} |")
    with open(args.json, "w") as f:
        json.dump({"size": [w, h], "throughput_mpairs": throughput, "rows": rows}, f, indent=1)


def sources_of(snap, sources):
    """The rule's sources of a snapshot once its emitters are prepared (patches are found then)."""
    from vsgl_addon.frame.run import prepare
    from vsgl_addon.frame import FrameSettings
    from vsgl_addon.gpu.context import call_with_gpu_context
    from vsgl_addon.gpu.raster import rasterize
    frame = call_with_gpu_context(lambda: prepare(snap, rasterize, FrameSettings(backend="glsl")))
    return sources(frame.snapshot.lights)


if __name__ == "__main__":
    main()
