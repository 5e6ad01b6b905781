"""Lights as Cycles has them: VSGL's own direct light on washitsu against Cycles' direct light.

    python bench/light_shapes.py [--source worktree|REV] [--samples 256] [--size 96 54] [--lights] [--per-light] [--split]

The washitsu shot (../shared/scenes/README.md: Room.blend as saved, its active camera and ten
lights, a black world) at 96×54: Cycles' direct light ``DiffDir·DiffCol + GlossDir·GlossCol``
(CPU, ``--samples`` spp, clamps off, no denoising; cached under the system temp folder by scene,
size and samples) against the ``VSGL Direct`` pass (Direct Light: VSGL, the other settings at
their defaults) of the extension built from ``--source`` (the working tree, or a git revision:
bench/material_response.extension_source). Prints the image-mean ratio VSGL / Cycles and the
correlation of the pixels' luminances, for the whole image and the pixels Cycles lights most
(top 10 %), and the frame's timings, VSGLs and light views (RSM faces: a light cut where its radius
reaches past a fixture, frame/emitters.cut_light, has six lights' views). ``--lights`` also prints what scene/lights.export_lights makes of the ten lights;
``--per-light`` each light alone (the others hidden): Cycles' image mean, VSGL's, and VSGL's with
the light's shadows off (what its centre's shadow maps take away); ``--split`` also the lights cut
into six smaller lights on their extent (:func:`split`: what pieces would give), whole and, with
``--per-light``, one by one.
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
from mathutils import Vector  # noqa: E402

import material_response as mr  # noqa: E402
import real_shots  # noqa: E402
from run import cycles_one_bounce  # noqa: E402

ROOM = real_shots.path("blend_washitsu_room", "Room.blend")
LUM = np.array([0.2126, 0.7152, 0.0722])


def washitsu(width, height):
    """The shot (real_shots.washitsu: the .blend as saved, a black world) at ``width × height``."""
    scene = real_shots.build("washitsu")
    scene.render.resolution_x, scene.render.resolution_y = width, height
    for i, vl in enumerate(scene.view_layers):    # one layer, under the name the EXR reader expects
        vl.use = i == 0
    scene.view_layers[0].name = "ViewLayer"
    return scene


def cycles_direct(scene, samples, tmp, only=None):
    """Cycles' direct light at the camera's receivers (cached by file, size, samples and the one
    light left, ``only``)."""
    with open(ROOM, "rb") as f:
        digest = hashlib.sha1(f.read()).hexdigest()[:12]
    key = f"washitsu_{digest}_{scene.render.resolution_x}x{scene.render.resolution_y}_{samples}_{only or 'all'}"
    cache = os.path.join(tempfile.gettempdir(), "vsgl_light_shapes", key + ".npy")
    if os.path.exists(cache):
        return np.load(cache)
    cycles_one_bounce(scene, samples).seed = 1
    vl = scene.view_layers[0]
    vl.use_pass_diffuse_direct = vl.use_pass_glossy_direct = True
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
    notes += [line[line.index("VSGL timings"):] for line in log.splitlines() if "VSGL timings" in line]
    return mr.layer(path, "VSGL Direct"), notes


def compare(img, ref):
    """(mean ratio, luminance correlation) over all pixels and over Cycles' brightest 10 %."""
    a, b = img @ LUM, ref @ LUM
    top = b >= np.percentile(b, 90)
    out = []
    for m in (np.ones_like(top), top):
        out += [float(a[m].mean() / max(b[m].mean(), 1e-30)), float(np.corrcoef(a[m], b[m])[0, 1])]
    return out


def alone(scene, name, shadow=True):
    """Hide every light but ``name``; its shadows on or off."""
    for obj in scene.objects:
        if obj.type == "LIGHT":
            obj.hide_render = obj.name != name
            if obj.name == name:
                obj.data.use_shadow = shadow
    return scene


def split(scene, name, pieces=6):
    """Light ``name`` cut into ``pieces`` lights (an experiment: what pieces on its surface would
    give): copies at r/√2 — a disk's rms radius — from its centre along ±X, ±Y, ±Z, each of a
    sixth of its power and half its radius."""
    obj = scene.objects[name]
    data = obj.data
    r = data.shadow_soft_size
    for k in range(pieces):
        part = data.copy()
        part.energy = data.energy / pieces
        part.shadow_soft_size = 0.5 * r
        piece = bpy.data.objects.new(f"{name}.piece{k}", part)
        piece.matrix_world = obj.matrix_world.copy()
        offset = [0.0, 0.0, 0.0]
        offset[k // 2] = (1 if k % 2 == 0 else -1) * r / 2 ** 0.5
        piece.location = obj.matrix_world.translation + Vector(offset)
        scene.collection.objects.link(piece)
    obj.hide_render = True
    return scene


def per_light(args, tmp):
    print("each light alone (image mean of the luminance):")
    for name in sorted(o.name for o in washitsu(*args.size).objects if o.type == "LIGHT"):
        ref = cycles_direct(alone(washitsu(*args.size), name), args.samples, tmp, name) @ LUM
        if ref.mean() <= 0.0:
            print(f"  {name:<10} Cycles 0 (black)")
            continue
        ours = [vsgl_direct(alone(washitsu(*args.size), name, shadow), tmp)[0] @ LUM for shadow in (True, False)]
        line = (f"  {name:<10} Cycles {ref.mean():.4f}, VSGL {ours[0].mean():.4f} ({ours[0].mean() / ref.mean():.3f}), "
                f"shadows off {ours[1].mean():.4f} ({ours[1].mean() / ref.mean():.3f})")
        if args.split:
            cut = vsgl_direct(split(alone(washitsu(*args.size), name), name), tmp)[0] @ LUM
            line += (f", cut into 6 {cut.mean():.4f} ({cut.mean() / ref.mean():.3f}, "
                     f"correlation {np.corrcoef(cut, ref)[0, 1]:.3f} against {np.corrcoef(ours[0], ref)[0, 1]:.3f})")
        print(line)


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
    ap.add_argument("--per-light", action="store_true")
    ap.add_argument("--split", action="store_true", help="also every light of a radius cut into 6 (split)")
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
        if args.per_light:
            per_light(args, tmp)
        cut = None
        if args.split:
            scene = washitsu(*args.size)
            for name in [o.name for o in scene.objects if o.type == "LIGHT" and o.data.shadow_soft_size > 0]:
                split(scene, name)
            cut = vsgl_direct(scene, tmp)[0]
    ratio, corr, top_ratio, top_corr = compare(img, ref)
    print(f"washitsu {args.size[0]}x{args.size[1]}, VSGL direct ({what}) vs Cycles direct ({args.samples} spp):")
    print(f"  mean ratio {ratio:.3f}, luminance correlation {corr:.3f}; "
          f"Cycles' top 10 %: ratio {top_ratio:.3f}, correlation {top_corr:.3f}")
    if cut is not None:
        ratio, corr, top_ratio, top_corr = compare(cut, ref)
        print(f"  every light of a radius cut into 6 (split): mean ratio {ratio:.3f}, luminance correlation "
              f"{corr:.3f}; Cycles' top 10 %: ratio {top_ratio:.3f}, correlation {top_corr:.3f}")
    for n in notes:
        print("  " + n)


if __name__ == "__main__":
    main()
