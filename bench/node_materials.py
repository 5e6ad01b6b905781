"""Compiled node materials: accuracy against Cycles and raster cost (no GPU needed; llvmpipe).

    .venv/bin/python bench/node_materials.py [--size 160x90] [--samples 128] [--subdivide 8]
                                             [--cost-size 480x270] [--repeats 5] [--out docs]

1. The node suite (tests/blender/node_suite.py): per material, the camera G-buffer's diffuse
   albedo, glossy albedo and normal against Cycles' Diffuse Color, Glossy Color and Normal passes,
   and each input/texture node's value against Diffuse Color (max and mean abs error).
2. ``textured_room`` (bench/textured_scene.py): the indirect light of VSGL (GLSL, 128 VSGLs) with
   compiled materials and with the flat socket values used before (scene/materials.flat_surface)
   against Cycles one bounce: relMSE and the luminance correlation.
3. Raster cost: ``textured_room`` subdivided to ``4^subdivide`` quads a plane, the frame's raster
   stage (camera G-buffer + every RSM face) with compiled and with flat materials (warm, median of
   ``repeats``), and the first frame's shader compilation (cold cache) against a warm frame.

Writes ``node_materials.{md,json}`` into ``--out``.
"""
import argparse
import json
import os
import platform
import sys
import tempfile
import time

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "tests", "blender"))    # the node suite, its harness
sys.path.insert(0, os.path.join(ROOT, "tools"))


def suite(tmp):
    import subprocess
    import vsgl_render
    zip_path = subprocess.run([sys.executable, os.path.join(ROOT, "tools", "build_extension.py"), "--output", tmp],
                              check=True, capture_output=True, text=True).stdout.strip().splitlines()[-1]
    vsgl_render.install_extension(zip_path)
    import node_suite
    return {kind: node_suite.measure(kind, tempfile.mkdtemp(dir=tmp)) for kind in ("shaders", "values")}


def _snapshot(scene, w, h):
    import bpy
    from vsgl_addon.scene.export import export_scene
    with bpy.context.temp_override(scene=scene, view_layer=scene.view_layers[0]):
        return export_scene(bpy.context.evaluated_depsgraph_get(), w, h)


def _flat(snap):
    import dataclasses

    import bpy
    from vsgl_addon.scene.materials import flat_surface
    from vsgl_addon.scene.nodes import compile_material
    mats = [compile_material(None, flat_surface(bpy.data.materials.get(c.name) if c.name else None))
            for c in snap.materials]
    return dataclasses.replace(snap, materials=mats)


def _correlation(a, b):
    la, lb = a @ np.array([0.2126, 0.7152, 0.0722]), b @ np.array([0.2126, 0.7152, 0.0722])
    return float(np.corrcoef(la, lb)[0, 1])


def accuracy(w, h, samples, tmp):
    import bpy
    import textured_scene
    from run import cycles_reference, frame_runner, to_image_rows
    from vsgl_addon.core.metrics import relmse
    from vsgl_addon.frame import FrameSettings
    scene = textured_scene.build(w, h)
    if bpy.context.window is not None:
        bpy.context.window.scene = scene
    snap = _snapshot(scene, w, h)
    cyc, _, noise, secs = cycles_reference(scene, tmp, samples)
    st = FrameSettings(rsm_resolution=128, clustering="importance", vsgl_count=128, backend="glsl")
    out = {"size": [w, h], "cycles_samples": 2 * samples, "cycles_noise_relmse": noise, "warnings": snap.warnings}
    for key, s in (("compiled", snap), ("flat", _flat(snap))):
        run, _ = frame_runner(s)
        ind = to_image_rows(run(st, 1)[0], w, h)
        out[key] = {"relmse": relmse(ind, cyc), "correlation": _correlation(ind, cyc),
                    "mean_ratio": float(ind.mean() / max(cyc.mean(), 1e-30))}
        print(f"textured_room {key}: relMSE {out[key]['relmse']:.4f}, correlation {out[key]['correlation']:.3f}, "
              f"mean {out[key]['mean_ratio']:.3f} of Cycles", flush=True)
    bpy.data.scenes.remove(scene)
    return out


def cost(w, h, subdivide, repeats):
    import textured_scene
    from vsgl_addon.gpu import raster
    from vsgl_addon.gpu.context import call_with_gpu_context
    from vsgl_addon.frame import FrameSettings, run_frame
    scene = textured_scene.build(w, h, subdivide=subdivide)
    t = time.perf_counter()
    snap = _snapshot(scene, w, h)
    export_s = time.perf_counter() - t
    flat = _flat(snap)
    st = FrameSettings(rsm_resolution=128, clustering="importance", vsgl_count=128, backend="glsl")
    rows = {"triangles": snap.n_triangles, "size": [w, h], "export_ms": 1e3 * export_s}

    def body():
        raster._SHADERS.clear()
        t0 = time.perf_counter()
        cold = run_frame(snap, raster.rasterize, st)
        cold_s = time.perf_counter() - t0
        run_frame(flat, raster.rasterize, st)            # compiles the flat shaders
        runs = {"compiled": [], "flat": []}
        for _ in range(repeats):
            for key, s in (("compiled", snap), ("flat", flat)):
                t0 = time.perf_counter()
                r = run_frame(s, raster.rasterize, st)
                runs[key].append((time.perf_counter() - t0, r.timings["raster"], dict(r.timings)))
        return cold_s, cold.timings["raster"], runs
    cold_s, cold_raster, runs = call_with_gpu_context(body)
    for key, rr in runs.items():
        rows[key] = {"frame_ms": 1e3 * float(np.median([r[0] for r in rr])),
                     "raster_ms": 1e3 * float(np.median([r[1] for r in rr]))}
    rows["cold_frame_ms"], rows["cold_raster_ms"] = 1e3 * cold_s, 1e3 * cold_raster
    rows["materials"] = len(snap.materials)
    rows["stage_ms"] = {k: 1e3 * float(np.median([r[2][k] for r in runs["compiled"]])) for k in runs["compiled"][0][2]}
    print(f"cost: {rows['triangles']} triangles at {w}×{h}: raster compiled {rows['compiled']['raster_ms']:.1f} ms, "
          f"flat {rows['flat']['raster_ms']:.1f} ms; frame {rows['compiled']['frame_ms']:.1f} / "
          f"{rows['flat']['frame_ms']:.1f} ms; cold first frame {rows['cold_frame_ms']:.0f} ms", flush=True)
    return rows


def markdown(res, command):
    lines = ["# Node materials: accuracy against Cycles and raster cost", "",
             f"Generated by `{command}` on {platform.machine()} ({os.cpu_count()} cores, Mesa llvmpipe).", "",
             "## 1. Per material, against Cycles' passes of the same view", "",
             "Cycles at one sample in each pixel's centre (box filter 0.01 px); VSGL's camera G-buffer "
             "(tests/blender/node_suite.py). Max / mean abs error over each plane's inner pixels; the "
             "normal's in degrees.", "",
             "| material (shader nodes) | diffuse albedo vs Diffuse Color | glossy albedo vs Glossy Color | normal vs Normal (°) |",
             "|---|---|---|---|"]
    for name, e in res["suite"]["shaders"]:
        lines.append(f"| {name} | {e['albedo'][0]:.1e} / {e['albedo'][1]:.1e} | {e['gloss'][0]:.1e} / "
                     f"{e['gloss'][1]:.1e} | {e['normal'][0]:.2f} / {e['normal'][1]:.2f} |")
    lines += ["", "| node (its value as a Diffuse BSDF colour) | max / mean abs error vs Diffuse Color |", "|---|---|"]
    for name, e in res["suite"]["values"]:
        lines.append(f"| {name} | {e['value'][0]:.1e} / {e['value'][1]:.1e} |")
    a = res["accuracy"]
    lines += ["", "## 2. A textured room: the indirect light against Cycles one bounce", "",
              f"`textured_room` (bench/textured_scene.py) at {a['size'][0]}×{a['size'][1]}, Cycles "
              f"{a['cycles_samples']} spp (noise relMSE {a['cycles_noise_relmse']:.4f}); VSGL GLSL, 128 VSGLs.", "",
              "| materials | relMSE | luminance correlation | mean / Cycles |", "|---|---|---|---|"]
    for key, label in (("flat", "flat socket values (before)"), ("compiled", "compiled node trees")):
        lines.append(f"| {label} | {a[key]['relmse']:.4f} | {a[key]['correlation']:.3f} | {a[key]['mean_ratio']:.3f} |")
    c, cf = res["cost"], res["cost_fragments"]
    lines += ["", "## 3. Raster cost", "",
              f"`textured_room`'s {c['materials']} materials, compiled and flat, median of "
              "warm frames; the raster stage is the camera G-buffer and the spot's RSM (128²): once with "
              "many triangles (vertex-bound), once with few at a large frame (fragment-bound: what the "
              "node trees themselves cost). The frames also differ in what they shade (the flat "
              "materials have other roughness and colours, so culling and the rough shortcut differ); "
              "llvmpipe times vary ±15–30 % between runs.", "",
              "| scene | materials | raster ms | frame ms |", "|---|---|---|---|"]
    for label, cc in ((f"{c['triangles']:,} triangles, {c['size'][0]}×{c['size'][1]}", c),
                      (f"{cf['triangles']:,} triangles, {cf['size'][0]}×{cf['size'][1]}", cf)):
        for key in ("flat", "compiled"):
            lines.append(f"| {label} | {key} | {cc[key]['raster_ms']:.1f} | {cc[key]['frame_ms']:.1f} |")
    lines += ["", f"First frame with an empty shader cache ({c['triangles']:,} triangles): {c['cold_frame_ms']:.0f} ms, "
              f"its raster stage {c['cold_raster_ms']:.0f} ms against {c['compiled']['raster_ms']:.0f} ms warm — "
              "the difference compiles the materials' shaders; later frames compile nothing (the cache is "
              "keyed by each material's generated source). The heavy frame's other stages (warm, ms): "
              + ", ".join(f"{k} {v:.0f}" for k, v in c["stage_ms"].items()) + "."]
    lines += ["", "## 4. Every option of the procedural, converter and colour nodes", "",
              "The suite above has one cell per node; the node families' own tests cover every mode "
              "(printed by `pytest -s`):", "",
              "| test | what | max abs error against Cycles |", "|---|---|---|",
              "| `tests/blender/test_node_textures.py` | Noise 1D–4D × 5 fractal types, Voronoi 1D–4D × "
              "5 features × 4 metrics, Wave, Checker, Brick, Gradient (7), Magic, White Noise — the "
              "GLSL at Cycles' own sample positions | ≤ 2e-5 (most < 1e-6; cells, checker, brick "
              "bit-exact) |",
              "| same, end to end (raster vs Diffuse Color) | the raster's sample positions differ from "
              "Cycles' by ~7e-5 in object space | 2e-4 – 3e-3 (smooth), 1e-2 (Magic, distortion 2) |",
              "| `tests/blender/test_node_color.py` | Math (41 operations), Vector Math (29), Mix (float, "
              "vector, 19 colour blend modes), MixRGB, Color Ramp (5 interpolations × RGB/HSV/HSL), "
              "RGB / Float / Vector Curves, HSV, Bright/Contrast, Invert, Gamma, Separate/Combine "
              "(RGB, HSV, HSL, XYZ), Clamp, Map Range (4 modes, float and vector), Blackbody, "
              "Wavelength, RGB to BW, Mapping, Vector Rotate | ≤ 2e-6 (Divide blends and Degrees: "
              "≤ 2.4e-5, float32 rounding of results up to ~170) |",
              "", "## 5. Where VSGL differs from Cycles, on purpose or not yet", "",
              "* Mix / Add Shader of two different closures: one Principled BSDF with the parameters "
              "blended by weight (section 1's 30 % metal mix: 0.12). Exact for the same closure twice, "
              "or with an Emission, Transparent or Holdout (weight), and for Principled Alpha.",
              "* Bump evaluates the height at Cycles' offsets; on a noise 1–3 px wide the sample "
              "positions' shift leaves 0.6° (section 1).",
              "* Tangent-space normal maps use Blender's mikktspace tangents interpolated per vertex "
              "(0.5° from Cycles' in section 1).",
              "* Light Path knows two kinds of point: the camera's (a camera ray) and a lit surface "
              "(a diffuse reflection ray of depth 1); a lit surface's Ray Length is its distance to "
              "the light (the receiver is not known when the RSM is drawn).",
              "* UDIM images: tile 1001 only (Blender's Python API reads no other tile's pixels; a "
              "decoder for the tile files, or per-tile pixel access in bpy, would reach the rest).",
              "* 8-bit images in colour spaces other than sRGB, Non-Color and the linear ones are "
              "decoded as sRGB; Blackbody, RGB to BW and Wavelength assume the Linear Rec. 709 working "
              "space (others are warned about).",
              "* Not evaluated (socket defaults, one warning): Texture Coordinate Camera/Window, "
              "Geometry Parametric/Pointiness/Random Per Island, object/instancer/view-layer "
              "attributes, Ambient Occlusion, Bevel, Wireframe, Gabor, script nodes. "
              "Shader nodes without a form here (Sheen, Toon, Translucent, Glass, Refraction, "
              "Subsurface …) become a diffuse surface of their Color input."]
    return "\n".join(lines) + "\n"


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--size", default="160x90")
    ap.add_argument("--samples", type=int, default=128)
    ap.add_argument("--subdivide", type=int, default=8)
    ap.add_argument("--cost-size", default="480x270")
    ap.add_argument("--fragment-size", default="1920x1080")
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--out", default=os.path.join(ROOT, "docs"))
    args = ap.parse_args()
    import bpy  # noqa: F401
    tmp = tempfile.mkdtemp(prefix="vsgl_nodes_")
    w, h = map(int, args.size.split("x"))
    cw, ch = map(int, args.cost_size.split("x"))
    res = {"suite": suite(tmp)}
    res["accuracy"] = accuracy(w, h, args.samples, tmp)
    fw, fh = map(int, args.fragment_size.split("x"))
    res["cost"] = cost(cw, ch, args.subdivide, args.repeats)
    res["cost_fragments"] = cost(fw, fh, 0, args.repeats)
    command = "python bench/node_materials.py " + " ".join(sys.argv[1:])
    os.makedirs(args.out, exist_ok=True)
    with open(os.path.join(args.out, "node_materials.json"), "w") as fh:
        json.dump(res, fh, indent=1)
    with open(os.path.join(args.out, "node_materials.md"), "w") as fh:
        fh.write(markdown(res, command.strip()))
    print(f"wrote {args.out}/node_materials.md")


if __name__ == "__main__":
    main()
