"""Rendered-viewport latency: the first image after a camera move, a light move and a material edit.

    .venv/bin/python bench/viewport_latency.py [--sizes 480x270 1920x1080] [--repeats 3] [--out docs]

Drives the viewport's own frame function (vsgl_addon/viewport.ViewportSession, what view_update
and view_draw call) on the demo scene, with the scene camera's view and projection matrices as a
3D view would give them, inside a GPU context. Changes are fed to the session the way Blender
feeds ``view_update`` (a depsgraph_update_post handler). Per region size and change it prints the
first (coarse) image's latency — for a light move or a material edit the sync (``view_update``)
plus the first draw — and the refined image's, each the median of ``--repeats``, and what was
reused (RSM faces kept, meshes read, materials recompiled). The first draw ends with a read of the
image, so the GPU's work is inside the figure (llvmpipe queues commands as any GL driver does).
Writes ``viewport_latency.{md,json}`` into ``--out`` (``--report-only``: the .md again from the
.json). About 15 minutes on 2 cores with llvmpipe, almost all of it the refined 1080p frames.
"""
import argparse
import json
import os
import platform
import statistics
import sys
import tempfile
import time

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from scene_scale import install  # noqa: E402

TARGET_MS = 150.0


def camera_view(scene, w, h):
    import bpy
    from bl_ext.user_default.vsgl.vsgl_addon.viewport import View
    dg = bpy.context.evaluated_depsgraph_get()
    proj = scene.camera.calc_matrix_camera(dg, x=w, y=h)
    return View(tuple(map(tuple, scene.camera.matrix_world.inverted())), tuple(map(tuple, proj)), w, h)


def moved(view, dx):
    from bl_ext.user_default.vsgl.vsgl_addon.viewport import View
    m = np.array(view.view_matrix)
    m[0, 3] += dx
    return View(tuple(map(tuple, m)), view.window_matrix, view.width, view.height)


def run_size(w, h, repeats):
    import bpy
    from bl_ext.user_default.vsgl.vsgl_addon.demo import build_demo_scene
    from bl_ext.user_default.vsgl.vsgl_addon.gpu.context import call_with_gpu_context
    from bl_ext.user_default.vsgl.vsgl_addon.gpu.textures import download
    from bl_ext.user_default.vsgl.vsgl_addon.properties import frame_settings
    from bl_ext.user_default.vsgl.vsgl_addon.viewport import ViewportSession, feed_updates
    bpy.ops.wm.read_homefile(use_empty=True)
    scene = build_demo_scene(width=w, height=h)
    if bpy.context.window is not None:
        bpy.context.window.scene = scene
    session = ViewportSession()
    settings = frame_settings(scene, scene.vsgl.viewport_quality)
    coarse = int(scene.vsgl.viewport_coarse)
    light = next(o for o in scene.objects if o.type == "LIGHT")
    material = next(m for o in scene.objects if o.type == "MESH" for m in o.data.materials if m is not None)
    bsdf = next(n for n in material.node_tree.nodes if n.bl_idname == "ShaderNodeBsdfPrincipled")

    def sync(edit):
        return feed_updates(session, scene, edit)

    def draw_steps(view):
        """(first image s, refined image s, longest redraw of the refinement s, its redraws): the
        refined step runs in slices (viewport.REFINE_SLICE), one redraw each, until it is done;
        each figure ends with a read of the image, so the GPU's queued work is counted."""
        t0 = time.perf_counter()
        image, more = session.draw(view, settings, coarse)
        download(image)
        first = time.perf_counter() - t0
        if coarse <= 1:
            return first, first, first, 1
        t_refine, longest, redraws = time.perf_counter(), 0.0, 0
        while more:
            t0 = time.perf_counter()
            image, more = session.draw(view, settings, coarse)
            download(image)
            longest, redraws = max(longest, time.perf_counter() - t0), redraws + 1
        return first, time.perf_counter() - t_refine, longest, redraws

    view = camera_view(scene, w, h)
    session.update(bpy.context.evaluated_depsgraph_get(), scene.vsgl.world_samples)   # the first view_update
    cold = call_with_gpu_context(lambda: draw_steps(view))
    rows = {"cold": {"first_ms": 1e3 * cold[0], "refined_ms": 1e3 * cold[1], "longest_redraw_ms": 1e3 * cold[2],
                     "redraws": cold[3]}}
    samples = {k: [] for k in ("camera move", "light move", "material edit")}
    reuse = {}
    for r in range(repeats):
        view = moved(view, 0.05 if r % 2 == 0 else -0.05)
        t = call_with_gpu_context(lambda: draw_steps(view))
        samples["camera move"].append((0.0, *t))
        reuse["camera move"] = dict(session.last["stats"], sync={})      # no view_update at all
        ts = sync(lambda: setattr(light, "location", light.location + type(light.location)((0.1, 0.0, 0.0))))
        t = call_with_gpu_context(lambda: draw_steps(view))
        samples["light move"].append((ts, *t))
        reuse["light move"] = dict(session.last["stats"], sync=dict(session.cache.last))
        c = 0.5 + 0.1 * r
        ts = sync(lambda: setattr(bsdf.inputs["Base Color"], "default_value", (c, 0.4, 0.3, 1.0)))
        t = call_with_gpu_context(lambda: draw_steps(view))
        samples["material edit"].append((ts, *t))
        reuse["material edit"] = dict(session.last["stats"], sync=dict(session.cache.last))
    for name, vals in samples.items():
        rows[name] = {"sync_ms": 1e3 * statistics.median(v[0] for v in vals),
                      "first_ms": 1e3 * statistics.median(v[0] + v[1] for v in vals),
                      "refined_ms": 1e3 * statistics.median(v[2] for v in vals),
                      "longest_redraw_ms": 1e3 * statistics.median(v[3] for v in vals),
                      "redraws": int(statistics.median(v[4] for v in vals)),
                      "rsm_faces": reuse[name].get("rsm_faces"), "rsm_faces_reused": reuse[name].get("rsm_faces_reused"),
                      "meshes_read": reuse[name]["sync"].get("meshes_read"),
                      "materials_recompiled": reuse[name]["sync"].get("materials_recompiled")}
    return rows


def report(results, out):
    lines = ["# Rendered viewport latency", "",
             "`python bench/viewport_latency.py` — the demo scene through the viewport's frame function "
             "(viewport.ViewportSession), Standard viewport quality, first image at half resolution "
             "with a quarter of the VSGLs and no indirect shadows, then the refined image, in slices of "
             "about 0.1 s a redraw (the longest redraw is how long the UI waits at most). "
             f"Medians of {results['repeats']}; machine: {results['machine']}, GL: {results['renderer']}. "
             f"Target: first image ≤ {TARGET_MS:.0f} ms at 480×270.", "",
             "A camera move calls no view_update (sync 0, nothing read). A material edit changes what "
             "every lit surface bounces, so every light view is rendered again, and on llvmpipe the "
             "material's two raster shaders compile again.", "",
             "| region | change | sync (view_update) ms | first image ms | refined image ms | longest redraw ms | "
             "redraws | RSM faces reused | meshes read | materials recompiled |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for size, rows in results["sizes"].items():
        for name, r in rows.items():
            faces = "" if r.get("rsm_faces") is None else f"{r['rsm_faces_reused']}/{r['rsm_faces']}"
            read = "" if r.get("meshes_read") is None else r["meshes_read"]
            sync = "" if name == "cold" else f"{r['sync_ms']:.0f}"     # cold: shaders compiled, every view made
            lines.append(f"| {size} | {name} | {sync} | {r['first_ms']:.0f} | {r['refined_ms']:.0f} | "
                         f"{r['longest_redraw_ms']:.0f} | {r['redraws']} | "
                         f"{faces} | {read} | {', '.join(r.get('materials_recompiled') or [])} |")
    with open(os.path.join(out, "viewport_latency.md"), "w") as fh:
        fh.write("\n".join(lines) + "\n")
    print("\n".join(lines))


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", nargs="+", default=["480x270", "1920x1080"])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--out", default=os.path.join(ROOT, "docs"))
    ap.add_argument("--report-only", action="store_true", help="write the .md again from the .json in --out")
    args = ap.parse_args()
    if args.report_only:
        with open(os.path.join(args.out, "viewport_latency.json")) as fh:
            report(json.load(fh), args.out)
        return
    with tempfile.TemporaryDirectory() as tmp:
        install(tmp)
        results = {"repeats": args.repeats, "machine": f"{platform.machine()}, {os.cpu_count()} cores", "sizes": {}}
        for size in args.sizes:
            w, h = map(int, size.split("x"))
            results["sizes"][size] = run_size(w, h, args.repeats)
        from bl_ext.user_default.vsgl.vsgl_addon.gpu.context import call_with_gpu_context

        def renderer():
            import gpu
            return gpu.platform.renderer_get()
        results["renderer"] = call_with_gpu_context(renderer)
    os.makedirs(args.out, exist_ok=True)
    with open(os.path.join(args.out, "viewport_latency.json"), "w") as fh:
        json.dump(results, fh, indent=1)
    report(results, args.out)


if __name__ == "__main__":
    main()
