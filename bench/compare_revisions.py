"""The passes of this working tree against another revision's, on the same scenes (no GPU needed).

    .venv/bin/python bench/compare_revisions.py --old 81af06f [--size 160x90]

For a change that should not alter images (a refactor, the scene cache): checks the old revision
out into a temporary git worktree, renders the demo scene, the room, ``open_room`` and a field of
linked-duplicate pebbles (bench/scale_scene.py), the Cornell box lit by its emissive panel and the
area-lit room (bench/area_scenes.py) with both trees' ``export_scene`` + ``run_frame`` (GLSL and
numpy backends at the engine defaults, the VSGL direct path on both, and the brute-force oracle),
each tree in its own process, and prints per pass whether the images are bit-identical, and else
the largest difference over the largest value and the relative L2 difference.
"""
import argparse
import os
import subprocess
import sys
import tempfile

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PASSES = ("VSGL Diffuse", "VSGL Glossy", "Depth", "Normal")
DIRECT_PASSES = PASSES + ("VSGL Direct", "Combined")


def render(root, out, w, h):
    """Run in a child process: the scenes through ``root``'s pipeline, passes saved to ``out``."""
    sys.path[:0] = [root, os.path.join(root, "bench")]
    import bpy

    class _Engine(bpy.types.RenderEngine):          # build_demo_scene picks the engine by name
        bl_idname = "VSGL"
        bl_label = "VSGL (comparison)"
    bpy.utils.register_class(_Engine)
    import scenes
    from room_scene import build_room
    from vsgl_addon.demo import build_demo_scene
    from vsgl_addon.gpu.context import call_with_gpu_context
    from vsgl_addon.gpu.raster import rasterize
    try:
        from vsgl_addon.frame import FrameSettings, run_frame
    except ImportError:                                    # trees before the frame package
        from vsgl_addon.pipeline import FrameSettings, run_frame
    from vsgl_addon.scene.export import export_scene
    sys.path.insert(0, os.path.join(ROOT, "bench"))       # this tree's scenes (older trees lack some)
    import area_scenes
    from scale_scene import build_scale_scene
    res = {}
    cases = {"demo": lambda: build_demo_scene(width=w, height=h), "room": lambda: build_room(w, h),
             "open_room": lambda: scenes.build("open_room", w, h),
             "pebbles": lambda: build_scale_scene(10000, 10, w, h)[0],
             "cornell_emissive": lambda: area_scenes.cornell(w, h), "area_room": lambda: area_scenes.room(w, h)}
    runs = {"glsl": (dict(backend="glsl"), PASSES), "numpy": (dict(backend="numpy"), PASSES),
            "glsl_direct": (dict(backend="glsl", direct=True), DIRECT_PASSES),
            "numpy_direct": (dict(backend="numpy", direct=True), DIRECT_PASSES),
            "reference": (dict(indirect="reference", rsm_resolution=32, visibility="off"), PASSES)}
    for name, build in cases.items():
        scene = build()
        with bpy.context.temp_override(scene=scene, view_layer=scene.view_layers[0]):
            snap = export_scene(bpy.context.evaluated_depsgraph_get(), w, h, None, 4, world=True)
        for run, (kw, names) in runs.items():
            r = call_with_gpu_context(lambda: run_frame(snap, rasterize, FrameSettings(**kw)))
            for k in names:
                res[f"{name}/{run}/{k}"] = np.asarray(r.passes[k])
    np.savez(out, **res)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--old", required=True, help="the revision to compare with")
    ap.add_argument("--size", default="160x90")
    ap.add_argument("--child", nargs=2, help=argparse.SUPPRESS)
    args = ap.parse_args()
    w, h = map(int, args.size.split("x"))
    if args.child:
        return render(args.child[0], args.child[1], w, h)
    tmp = tempfile.mkdtemp(prefix="vsgl_revs_")
    tree = os.path.join(tmp, "old")
    subprocess.run(["git", "-C", ROOT, "worktree", "add", "--detach", tree, args.old], check=True, capture_output=True)
    try:
        out = {}
        for label, root in (("old", tree), ("new", ROOT)):
            out[label] = os.path.join(tmp, f"{label}.npz")
            subprocess.run([sys.executable, os.path.abspath(__file__), "--old", args.old, "--size", args.size,
                            "--child", root, out[label]], check=True, capture_output=True)
    finally:
        subprocess.run(["git", "-C", ROOT, "worktree", "remove", "--force", tree], capture_output=True)
    a, b = np.load(out["old"]), np.load(out["new"])
    print(f"{args.old} → working tree, {w}×{h}")
    for k in a.files:
        x, y = a[k], b[k]
        if k.endswith("Depth"):
            x, y = np.where(x < 1e9, x, 0.0), np.where(y < 1e9, y, 0.0)
        same = np.array_equal(a[k], b[k])
        big = max(float(np.abs(x).max()), 1e-30)
        rel = float(np.linalg.norm(x - y)) / max(float(np.linalg.norm(x)), 1e-30)
        print(f"{k:28s} " + ("bit-identical" if same else
                             f"max |Δ| / max {float(np.abs(x - y).max()) / big:.1e}, relative L2 {rel:.1e}"))


if __name__ == "__main__":
    main()
