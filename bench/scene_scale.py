"""Frame cost against scene size: export, upload, raster and the rest, cold and warm, with memory.

    .venv/bin/python bench/scene_scale.py [--cases 1e4x1,1e5x1,1e6x1,1e7x1,1e6x1000,1e8x1000]
                                          [--size 480x270] [--frames 3] [--out docs] [--report-only]

Each case ``TxN`` is bench/scale_scene.py's room with N linked copies of one pebble mesh of T/N
triangles (T triangles drawn in all), rendered through the installed engine (F12's path:
``bpy.ops.render.render(animation=True)``, GLSL backend, Standard quality, direct light off so
only VSGL's own work is timed) over ``--frames`` frames of a camera-only animation: frame 1 is
cold (a fresh render job: every mesh read, every RSM face rasterized), the next ones warm (the
scene cache keeps the meshes and the light views). Per frame it prints the engine's own stage
timings (export, upload, raster, generate, visibility maps, visibility, shade), the wall time
of the whole frame as Blender sees it (render_pre → render_post, the depsgraph's evaluation and
the result's writing included), and whether the last frame — the camera back at frame 1's view,
every light view reused — is bit for bit frame 1 rendered cold by a second job. That job, traced
(``VSGL_TRACE_MEMORY=1``: tracing slows the export, so the timings come from the first), gives
the peak Python memory of a cold and a warm frame against the mesh data itself (the scene cache's
vertex and index arrays); the process's peak RSS is printed too.

Writes ``scene_scale.{md,json,png}`` into ``--out`` (``--report-only``: the .md and .png again from
the .json). About 10 minutes on 2 cores with llvmpipe.
"""
import argparse
import json
import math
import os
import platform
import resource
import subprocess
import sys
import tempfile
import time

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "tools"))

STAGES = ("export", "upload", "raster", "generate", "visibility maps", "visibility", "shade")


def install(tmp):
    """Build the zip into ``tmp`` and install it into a throw-away user folder (never the user's)."""
    os.environ.setdefault("BLENDER_USER_RESOURCES", tempfile.mkdtemp(prefix="vsgl_bench_user_"))
    import bpy  # noqa: F401  (addon_utils needs bpy loaded first)
    import vsgl_render
    zip_path = subprocess.run([sys.executable, os.path.join(ROOT, "tools", "build_extension.py"), "--output", tmp],
                              check=True, capture_output=True, text=True).stdout.strip().splitlines()[-1]
    return vsgl_render.install_extension(zip_path)


def parse_case(text):
    t, n = text.split("x")
    return int(float(t)), int(n)


def run_case(triangles, instances, w, h, frames, tmp):
    import bpy
    from bl_ext.user_default.vsgl.vsgl_addon import engine
    from scale_scene import build_scale_scene
    bpy.ops.wm.read_homefile(use_empty=True)
    t0 = time.perf_counter()
    scene, mesh = build_scale_scene(triangles, instances, w, h)
    build_s = time.perf_counter() - t0
    scene.render.engine = "VSGL"
    scene.vsgl.direct_source = "NONE"
    scene.vsgl.backend = "GLSL"
    scene.render.use_compositing = False
    scene.render.image_settings.file_format = "OPEN_EXR"
    scene.render.image_settings.color_depth = "32"
    scene.render.filepath = os.path.join(tmp, f"f{triangles}_{instances}_")
    cam = scene.camera
    scene.frame_start, scene.frame_end = 1, frames
    base = cam.location.copy()
    for f in range(1, frames + 1):          # a small orbit step per frame, back home at the last
        a = 0.0 if f in (1, frames) else 0.02 * (f - 1)
        cam.location = (base.x * math.cos(a) - base.y * math.sin(a), base.x * math.sin(a) + base.y * math.cos(a), base.z)
        cam.keyframe_insert("location", frame=f)
    timed = animate(scene, engine)
    images = [read_exr(scene.render.frame_path(frame=f)) for f in range(1, frames + 1)]
    os.environ["VSGL_TRACE_MEMORY"] = "1"           # memory.py: a second job, traced, for the peaks
    scene.frame_end = min(frames, 2)
    try:
        traced = animate(scene, engine)
    finally:
        del os.environ["VSGL_TRACE_MEMORY"]
    cold_first = read_exr(scene.render.frame_path(frame=1))     # frame 1 again, in a fresh job
    mesh_mib = timed[0]["sync"]["mesh_bytes"] / 2 ** 20
    out = {"triangles": triangles, "instances": instances, "drawn_triangles": timed[0]["stats"].get("triangles", 0),
           "mesh_triangles": sum(len(p.vertices) - 2 for p in mesh.polygons),
           "build_s": build_s, "mesh_data_mib": mesh_mib, "frames": [],
           "last_equals_first": bool(np.array_equal(cold_first, images[-1])),
           "max_rss_mib": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
           "peak_python_mib": [r.get("peak_mib") for r in traced]}
    for r in timed:
        t = r.get("timings", {})
        out["frames"].append({"frame": r["frame"], "wall_s": r["wall_s"], "engine_s": r.get("total", 0.0),
                              "rss_mib": r.get("rss_mib", 0.0), "meshes_read": r.get("sync", {}).get("meshes_read"),
                              "rsm_faces": r.get("stats", {}).get("rsm_faces"),
                              "rsm_faces_reused": r.get("stats", {}).get("rsm_faces_reused"),
                              **{k: t.get(k, 0.0) for k in STAGES}})
    bpy.data.meshes.remove(mesh)
    return out


def animate(scene, engine):
    """Render the scene's frame range as one job; per frame the engine's record and the wall time."""
    import bpy
    rows, wall = [], {}

    def pre(*_):
        wall["t"] = time.perf_counter()

    def post(*_):
        rows.append({"frame": scene.frame_current, "wall_s": time.perf_counter() - wall["t"],
                     **{k: v for k, v in engine.LAST_FRAME.items()}})
    bpy.app.handlers.render_pre.append(pre)
    bpy.app.handlers.render_post.append(post)
    try:
        bpy.ops.render.render(animation=True, scene=scene.name)
    finally:
        bpy.app.handlers.render_pre.remove(pre)
        bpy.app.handlers.render_post.remove(post)
    return rows


def read_exr(path):
    import OpenEXR
    with OpenEXR.File(path) as f:
        ch = f.channels()
        return np.stack([np.asarray(ch[k].pixels) for k in sorted(ch)], -1) if "RGBA" not in ch else np.asarray(ch["RGBA"].pixels)


def markdown(res):
    lines = ["# Scene size: frame cost and memory", "",
             f"`{res['command']}` — {res['machine']}; {res['size'][0]}×{res['size'][1]}, GLSL backend, Standard "
             "quality, direct light off; frame 1 cold (a fresh render job), the next warm (a camera-only animation). "
             "Engine stages in ms; *frame* = the engine's render() in s; *wall* = render_pre → render_post in s "
             "(Blender's depsgraph evaluation and the EXR write included); *RSM reused* = RSM faces taken from the "
             "last frame. The first case's frame 1 also compiles the shaders (the process's first render).", "",
             "| triangles drawn | instances × mesh triangles | frame | export | upload | raster | gen | vis maps | vis "
             "| shade | frame s | wall s | RSM reused |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for c in res["cases"]:
        for f in c["frames"]:
            ms = " | ".join(f"{1e3 * f[k]:.0f}" for k in STAGES)
            lines.append(f"| {c['drawn_triangles']:,} | {c['instances']} × {c['mesh_triangles']:,} | {f['frame']} | {ms} "
                         f"| {f['engine_s']:.2f} | {f['wall_s']:.2f} | {f['rsm_faces_reused']}/{f['rsm_faces']} |")
    lines += ["", "Memory, from a second, traced job of the same scene (`VSGL_TRACE_MEMORY=1`, vsgl_addon/memory.py): "
              "the peak of Python allocations inside render() (numpy arrays included) in the cold and the warm "
              "frame, against the mesh data itself (the scene cache's vertex and index arrays); the process's peak "
              "RSS after the case (Blender's own mesh, the GPU driver's copy on llvmpipe and every earlier case "
              "included). *Same* = the timed job's last frame (camera back at frame 1's view, every light view "
              "reused) is bit for bit frame 1 of the traced job (cold).", "",
              "| triangles drawn | mesh data MiB | peak Python cold MiB | warm MiB | cold / mesh data | peak RSS MiB "
              "| same |", "|---|---|---|---|---|---|---|"]
    for c in res["cases"]:
        cold, warm = (c["peak_python_mib"] + [None, None])[:2]
        ratio = f"{cold / c['mesh_data_mib']:.2f}" if cold and c["mesh_data_mib"] > 1 else "—"
        mib = (lambda x: "—" if x is None else f"{x:.1f}")
        lines.append(f"| {c['drawn_triangles']:,} | {c['mesh_data_mib']:.1f} | {mib(cold)} | "
                     f"{mib(warm)} | {ratio} | {c['max_rss_mib']:.0f} "
                     f"| {'yes' if c['last_equals_first'] else 'NO'} |")
    return "\n".join(lines) + "\n"


def plot(res, path):
    """Frame time (engine, cold and warm) against triangles drawn: one mesh, and instanced."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(6.4, 3.6))
    for instanced, marker in ((False, "o"), (True, "s")):
        cases = sorted((c for c in res["cases"] if (c["instances"] > 1) == instanced), key=lambda c: c["drawn_triangles"])
        if not cases:
            continue
        x = [c["drawn_triangles"] for c in cases]
        label = "instances of one mesh" if instanced else "one mesh"
        ax.plot(x, [c["frames"][0]["engine_s"] for c in cases], marker=marker, ls="-", label=f"cold, {label}")
        ax.plot(x, [min(f["engine_s"] for f in c["frames"][1:]) for c in cases], marker=marker, ls="--",
                label=f"warm (camera moved), {label}")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("triangles drawn")
    ax.set_ylabel("frame (render()), s")
    ax.set_title(f"VSGL frame at {res['size'][0]}×{res['size'][1]}, llvmpipe, 2 cores")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--cases", default="1e4x1,1e5x1,1e6x1,1e7x1,1e6x1000,1e8x1000")
    ap.add_argument("--size", default="480x270")
    ap.add_argument("--frames", type=int, default=3)
    ap.add_argument("--out", default=os.path.join(ROOT, "docs"))
    ap.add_argument("--report-only", action="store_true", help="rewrite the .md and .png from the .json")
    args = ap.parse_args()
    if args.report_only:
        with open(os.path.join(args.out, "scene_scale.json")) as f:
            return write_reports(json.load(f), args.out, json_too=False)
    w, h = map(int, args.size.split("x"))
    tmp = tempfile.mkdtemp(prefix="vsgl_scale_")
    install(tmp)
    res = {"command": "python bench/scene_scale.py " + " ".join(sys.argv[1:]),
           "machine": f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores, Mesa llvmpipe",
           "size": [w, h], "cases": []}
    for text in args.cases.split(","):
        t, n = parse_case(text)
        case = run_case(t, n, w, h, args.frames, tmp)
        res["cases"].append(case)
        for f in case["frames"]:
            print(f"{case['drawn_triangles']:>11,} tris ({n} × {case['mesh_triangles']:,}) frame {f['frame']}: "
                  + ", ".join(f"{k} {1e3 * f[k]:.0f}" for k in STAGES)
                  + f" ms | frame {f['engine_s']:.2f} s, wall {f['wall_s']:.2f} s, RSM reused {f['rsm_faces_reused']}/"
                  f"{f['rsm_faces']}", flush=True)
        print(f"   mesh data {case['mesh_data_mib']:.1f} MiB, peak Python (cold, warm) {case['peak_python_mib']} MiB, "
              f"peak RSS {case['max_rss_mib']:.0f} MiB, last frame == first: {case['last_equals_first']}", flush=True)
    write_reports(res, args.out)


def write_reports(res, out, json_too=True):
    """scene_scale.{json,md,png} in ``out`` (the .md and .png alone from a saved .json)."""
    os.makedirs(out, exist_ok=True)
    if json_too:
        with open(os.path.join(out, "scene_scale.json"), "w") as f:
            json.dump(res, f, indent=1)
    with open(os.path.join(out, "scene_scale.md"), "w") as f:
        f.write(markdown(res))
    plot(res, os.path.join(out, "scene_scale.png"))


if __name__ == "__main__":
    main()
