"""Lights as Cycles has them: VSGL's own direct light on washitsu against Cycles' direct light.

    python bench/light_shapes.py [--source worktree|REV] [--samples 256] [--size 96 54] [--lights]

The washitsu shot (../shared/scenes/README.md: Room.blend as saved, its active camera and ten
lights, a black world) at 96×54: Cycles' direct light ``DiffDir·DiffCol + GlossDir·GlossCol``
(CPU, ``--samples`` spp, clamps off, no denoising; cached under the system temp folder by scene,
size and samples) against the ``VSGL Direct`` pass (Direct Light: VSGL, the other settings at
their defaults) of the extension built from ``--source`` (the working tree, or a git revision:
bench/material_response.extension_source). Prints the image-mean ratio VSGL / Cycles and the
correlation of the pixels' luminances, for the whole image and the pixels Cycles lights most
(top 10 %). ``--lights`` also prints what scene/lights.export_lights makes of the ten lights.
"""
import argparse
import hashlib
import os
import sys
import tempfile

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)
sys.path.insert(0, os.path.join(ROOT, "bench"))
sys.path.insert(0, os.path.join(ROOT, "tools"))
os.environ.setdefault("BLENDER_USER_RESOURCES", tempfile.mkdtemp(prefix="vsgl_bench_user_"))

import bpy  # noqa: E402

import material_response as mr  # noqa: E402

ROOM = "/work/shared/scenes/blend_washitsu_room/Room.blend"
LUM = np.array([0.2126, 0.7152, 0.0722])


def washitsu(width, height):
    """The shot: the .blend as saved, a black world, ``width × height`` at 100 %."""
    bpy.ops.wm.open_mainfile(filepath=ROOM)
    scene = bpy.context.scene
    world = bpy.data.worlds.new("black")
    world.node_tree.nodes["Background"].inputs["Strength"].default_value = 0.0
    scene.world = world
    r = scene.render
    r.resolution_x, r.resolution_y, r.resolution_percentage = width, height, 100
    r.use_border = False
    for i, vl in enumerate(scene.view_layers):    # one layer, under the name the EXR reader expects
        vl.use = i == 0
    scene.view_layers[0].name = "ViewLayer"
    return scene


def cycles_direct(scene, samples, tmp):
    """Cycles' direct light at the camera's receivers (cached by file, size and samples)."""
    with open(ROOM, "rb") as f:
        digest = hashlib.sha1(f.read()).hexdigest()[:12]
    key = f"washitsu_{digest}_{scene.render.resolution_x}x{scene.render.resolution_y}_{samples}"
    cache = os.path.join(tempfile.gettempdir(), "vsgl_light_shapes", key + ".npy")
    if os.path.exists(cache):
        return np.load(cache)
    scene.render.engine = "CYCLES"
    c = scene.cycles
    c.device, c.samples, c.seed, c.use_denoising, c.use_adaptive_sampling = "CPU", samples, 1, False, False
    c.max_bounces = c.diffuse_bounces = c.glossy_bounces = 1
    c.transmission_bounces = c.volume_bounces = c.transparent_max_bounces = 0
    c.sample_clamp_direct = c.sample_clamp_indirect = 0.0
    c.blur_glossy = 0.0
    c.light_sampling_threshold = 0.0
    vl = scene.view_layers[0]
    for p in ("diffuse_direct", "diffuse_color", "glossy_direct", "glossy_color"):
        setattr(vl, f"use_pass_{p}", True)
    path = os.path.join(tmp, "cycles.exr")
    mr.render_exr(scene, path)
    img = (mr.layer(path, "Diffuse Direct") * mr.layer(path, "Diffuse Color")
           + mr.layer(path, "Glossy Direct") * mr.layer(path, "Glossy Color"))
    os.makedirs(os.path.dirname(cache), exist_ok=True)
    np.save(cache, img)
    return img


def vsgl_direct(scene, tmp):
    scene.render.engine = "VSGL"
    scene.vsgl.direct_source = "VSGL"
    path = os.path.join(tmp, "vsgl.exr")
    _, log = mr.render_exr(scene, path)
    if "VSGL timings" not in log:
        raise RuntimeError(f"VSGL render failed:\n{log}")
    notes = [line for line in log.splitlines() if "VSGL" in line and "timings" not in line]
    return mr.layer(path, "VSGL Direct"), notes


def compare(img, ref):
    """(mean ratio, luminance correlation) over all pixels and over Cycles' brightest 10 %."""
    a, b = img @ LUM, ref @ LUM
    top = b >= np.percentile(b, 90)
    out = []
    for m in (np.ones_like(top), top):
        out += [float(a[m].mean() / max(b[m].mean(), 1e-30)), float(np.corrcoef(a[m], b[m])[0, 1])]
    return out


def print_lights(scene):
    """Each light object: its node tree's factor (scene/lights.node_tree_factor) and what the
    export makes of it (a black light is dropped)."""
    from bl_ext.user_default.vsgl.vsgl_addon.scene.lights import export_lights, node_tree_factor
    lights, warnings = export_lights(bpy.context.evaluated_depsgraph_get())
    by_name = {e["name"]: e for e in lights}
    for obj in sorted((o for o in scene.objects if o.type == "LIGHT"), key=lambda o: o.name):
        factor, constant = node_tree_factor(obj.data)
        e = by_name.get(obj.name)
        shape = f"r {obj.data.shadow_soft_size:.2f} soft {obj.data.use_soft_falloff}"
        if e is None:
            print(f"  {obj.name:<10} {obj.data.type:<5} {shape}: node factor {np.round(factor, 3)} -> black, dropped")
            continue
        q = e["intensity"]
        print(f"  {obj.name:<10} {obj.data.type:<5} {shape}: node factor {np.round(factor, 3)}"
              f"{'' if constant else ' (not constant)'} -> I = ({q[0]:.4f}, {q[1]:.4f}, {q[2]:.4f}) W/sr")
    for w in warnings:
        print("  warning:", w)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--source", default="worktree")
    ap.add_argument("--samples", type=int, default=256)
    ap.add_argument("--size", type=int, nargs=2, default=(96, 54))
    ap.add_argument("--lights", action="store_true")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        what = mr.install_vsgl(tmp, args.source)
        scene = washitsu(*args.size)
        ref = cycles_direct(scene, args.samples, tmp)
        scene = washitsu(*args.size)
        if args.lights:
            print("exported lights:")
            print_lights(scene)
        img, notes = vsgl_direct(scene, tmp)
    ratio, corr, top_ratio, top_corr = compare(img, ref)
    print(f"washitsu {args.size[0]}x{args.size[1]}, VSGL direct ({what}) vs Cycles direct ({args.samples} spp):")
    print(f"  mean ratio {ratio:.3f}, luminance correlation {corr:.3f}; "
          f"Cycles' top 10 %: ratio {top_ratio:.3f}, correlation {top_corr:.3f}")
    for n in notes:
        print("  " + n)


if __name__ == "__main__":
    main()
