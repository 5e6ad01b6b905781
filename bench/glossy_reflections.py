"""Glossy reflections of bounce light: the paper's isotropic VSGLs against planar ones (issue 15).

    python bench/glossy_reflections.py [--quick] [--out docs]

Scenes at 160 × 90 (the speed-against-error bench's size), each against Cycles one bounce (two
seeds of ``--spp`` samples; bench/material_response.cycles_components) and the brute-force VPL
sum over the same 64² RSMs with ray-cast shadows (``indirect = "reference"``):

* ``metal room``  the new-user room (bench/room_scene.py) with its floor made metal (metallic 1,
  roughness 0.25): the floor reflects the spot-lit yellow wall — the issue's case;
* ``room``        the same room with its dielectric floor (base 0.5, roughness 0.25);
* ``glossy_glossy``, ``open_room``, ``grazing``, ``occluded`` from bench/scenes.py.

VSGL runs through the pipeline as the engine does (GLSL, visibility maps, tile culling at 0.01),
with the receiver model ``pg2015`` (the paper: every VSGL an isotropic ball) and ``planar``
(flat Lambertian clusters as soft-edged rectangles for glossy receivers, core/planar.py), at
16, 64 (the default), 128 and 256 VSGLs per light on RSM 128², and at High (RSM 256², 256).
Time is the median of ``--frames`` frames after a warm-up (raster + generate + maps + shade);
the shared VM's timings drift by up to 2× within a run, so the old/new frame-time ratio is
measured apart (``--timing-only`` reruns just that, keeping the scenes' rows): the metal room at
160 × 90 and 480 × 270, both models interleaved ``--repeats`` times, the fastest frame of each.
Metrics: relMSE (core.metrics.relmse, ε = 1e-2) of the glossy component and of the total
against Cycles, the glossy relMSE against the brute force, and the glossy mean over Cycles'.
Writes ``<out>/glossy_reflections.{md,json,png}`` (error against time, old and new).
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
sys.path.insert(0, os.path.join(ROOT, "bench"))

import bpy  # noqa: E402

import material_response as mr  # noqa: E402
import room_scene  # noqa: E402
import scenes  # noqa: E402
from run import frame_runner, to_image_rows  # noqa: E402
from vsgl_addon.core.metrics import relmse  # noqa: E402
from vsgl_addon.frame import FrameSettings  # noqa: E402
from vsgl_addon.scene.export import export_scene  # noqa: E402

W, H = 160, 90
SCENES = ("metal room", "room", "glossy_glossy", "open_room", "grazing", "occluded")
MODELS = ("pg2015", "planar")
COUNTS = (16, 64, 128, 256)
ENGINE = dict(backend="glsl", visibility="maps", cull_tolerance=0.01)


def build(name):
    if name == "metal room":
        return room_scene.build_room(W, H, "metal room", floor_metallic=1.0)
    if name == "room":
        return room_scene.build_room(W, H, "dielectric room")
    return scenes.build(name, W, H)


def configs():
    for model in MODELS:
        for k in COUNTS:
            yield f"{model} {k}", FrameSettings(model=model, vsgl_count=k, **ENGINE)
        yield f"{model} High", FrameSettings(model=model, vsgl_count=256, rsm_resolution=256, **ENGINE)


def components(res):
    return {"diffuse": to_image_rows(res.passes["VSGL Diffuse"], W, H),
            "glossy": to_image_rows(res.passes["VSGL Glossy"], W, H)}


def run_scene(name, args, tmp):
    from vsgl_addon.gpu.context import call_with_gpu_context
    from vsgl_addon.gpu.raster import rasterize
    from vsgl_addon.frame import run_frame
    bpy.ops.wm.read_homefile(use_empty=True)
    scene = build(name)
    if bpy.context.window is not None:
        bpy.context.window.scene = scene
    halves, cyc_secs = mr.cycles_components(scene, tmp, args.spp)
    ref = {k: 0.5 * (halves[k][0] + halves[k][1]) for k in mr.COMPONENTS}
    total = ref["diffuse"] + ref["glossy"]
    noise = {"glossy": relmse(halves["glossy"][0], halves["glossy"][1]) / 4,
             "total": relmse(halves["diffuse"][0] + halves["glossy"][0],
                             halves["diffuse"][1] + halves["glossy"][1]) / 4}
    with bpy.context.temp_override(scene=scene, view_layer=scene.view_layers[0]):
        snapshot = export_scene(bpy.context.evaluated_depsgraph_get(), W, H)
    run, _ = frame_runner(snapshot)
    t = time.perf_counter()
    brute = components(call_with_gpu_context(
        lambda: run_frame(snapshot, rasterize, FrameSettings(indirect="reference", rsm_resolution=64))))
    out = {"scene": name, "cycles": {"glossy_mean": float(ref["glossy"].mean()), "seconds": cyc_secs,
                                     "noise_relmse": noise},
           "brute_force": {"glossy_relmse": relmse(brute["glossy"], ref["glossy"]),
                           "total_relmse": relmse(brute["diffuse"] + brute["glossy"], total),
                           "glossy_ratio": float(brute["glossy"].mean() / max(ref["glossy"].mean(), 1e-30)),
                           "seconds": time.perf_counter() - t},
           "configs": []}
    images = {}
    for label, settings in configs():
        _, timing = run(settings, args.frames)
        img = components(call_with_gpu_context(lambda: run_frame(snapshot, rasterize, settings)))
        images[label] = img["glossy"]
        row = {"label": label, "model": settings.model, "vsgl_count": settings.vsgl_count,
               "rsm": settings.rsm_resolution, "ms": 1e3 * sum(timing.values()),
               "glossy_relmse": relmse(img["glossy"], ref["glossy"]),
               "total_relmse": relmse(img["diffuse"] + img["glossy"], total),
               "glossy_vs_brute": relmse(img["glossy"], brute["glossy"]),
               "glossy_ratio": float(img["glossy"].mean() / max(ref["glossy"].mean(), 1e-30))}
        out["configs"].append(row)
        print(f"{name:>13} | {label:<12} | {row['ms']:7.0f} ms | glossy relMSE {row['glossy_relmse']:.4f} "
              f"(mean {row['glossy_ratio']:.3f}, vs brute {row['glossy_vs_brute']:.4f}) | total "
              f"{row['total_relmse']:.4f}", flush=True)
    out["images"] = {"cycles": ref["glossy"], "brute": brute["glossy"], "pg2015": images["pg2015 64"],
                     "planar": images["planar 64"]}
    bpy.data.scenes.remove(scene)
    return out


TIMED = (("metal room", 160, 90), ("metal room", 480, 270), ("glossy_glossy", 160, 90))


def timing(args, cases=TIMED):
    """Frame time (ms, fastest of ``args.repeats`` interleaved single frames after a warm-up) of
    pg2015 and planar at the default settings per (scene, width, height), with the stages."""
    from vsgl_addon.gpu.context import call_with_gpu_context
    from vsgl_addon.gpu.raster import rasterize
    from vsgl_addon.frame import run_frame
    rows = []
    global W, H
    for name, w, h in cases:
        bpy.ops.wm.read_homefile(use_empty=True)
        W, H = w, h
        scene = build(name)
        with bpy.context.temp_override(scene=scene, view_layer=scene.view_layers[0]):
            snapshot = export_scene(bpy.context.evaluated_depsgraph_get(), w, h)
        best = {m: None for m in MODELS}
        for i in range(args.repeats + 1):
            for model in MODELS:
                r = call_with_gpu_context(lambda: run_frame(snapshot, rasterize, FrameSettings(model=model, **ENGINE)))
                total = sum(r.timings.values())
                if i and (best[model] is None or total < sum(best[model].values())):
                    best[model] = dict(r.timings)
        row = {"scene": name, "size": [w, h], **{m: {"ms": 1e3 * sum(t.values()), "stages_ms": {k: 1e3 * v for k, v in t.items()}}
                                  for m, t in best.items()}}
        row["ratio"] = row["planar"]["ms"] / row["pg2015"]["ms"]
        rows.append(row)
        print(f"timing {name} {w}×{h}: pg2015 {row['pg2015']['ms']:.0f} ms, planar {row['planar']['ms']:.0f} ms "
              f"(× {row['ratio']:.2f}; shade {row['pg2015']['stages_ms']['shade']:.0f} → "
              f"{row['planar']['stages_ms']['shade']:.0f} ms)", flush=True)
        bpy.data.scenes.remove(scene)
    W, H = 160, 90
    return rows


def markdown(res):
    lines = ["# Glossy reflections: isotropic against planar VSGLs\n",
             f"`{res['command']}` — {res['machine']}, {res['date']}, Cycles 2 × {res['spp']} spp, "
             f"{W} × {H}, {res['seconds']:.0f} s in all.\n",
             "relMSE against Cycles one bounce (ε = 1e-2) of the glossy component / of the total; "
             "glossy mean over Cycles' in brackets; ms per frame (GLSL, visibility maps, tile culling).\n"]
    for s in res["scenes"]:
        lines += [f"## {s['scene']}\n",
                  f"Cycles noise (relMSE between seeds / 4): glossy {s['cycles']['noise_relmse']['glossy']:.4f}, "
                  f"total {s['cycles']['noise_relmse']['total']:.4f}. Brute force (RSM 64²): glossy "
                  f"{s['brute_force']['glossy_relmse']:.4f} ({s['brute_force']['glossy_ratio']:.3f}), total "
                  f"{s['brute_force']['total_relmse']:.4f}.\n",
                  "| VSGLs | pg2015 glossy | pg2015 total | pg2015 ms | planar glossy | planar total | planar ms |",
                  "|---|---|---|---|---|---|---|"]
        by = {(c["model"], c["label"].split()[1]): c for c in s["configs"]}
        for k in [str(c) for c in COUNTS] + ["High"]:
            a, b = by[("pg2015", k)], by[("planar", k)]
            lines.append(f"| {k} | {a['glossy_relmse']:.4f} ({a['glossy_ratio']:.3f}) | {a['total_relmse']:.4f} | "
                         f"{a['ms']:.0f} | {b['glossy_relmse']:.4f} ({b['glossy_ratio']:.3f}) | "
                         f"{b['total_relmse']:.4f} | {b['ms']:.0f} |")
        lines.append("")
    if res.get("timing"):
        lines += ["## Frame time, old and new\n",
                  f"Default settings (GLSL, 64 VSGLs, visibility maps, tile culling), the "
                  f"fastest of {res['timing_repeats']} interleaved frames (`{res['timing_command']}`):\n",
                  "| scene | size | pg2015 ms | planar ms | planar / pg2015 | shade ms pg2015 → planar |",
                  "|---|---|---|---|---|---|"]
        for t in res["timing"]:
            lines.append(f"| {t['scene']} | {t['size'][0]} × {t['size'][1]} | {t['pg2015']['ms']:.0f} | {t['planar']['ms']:.0f} | "
                         f"{t['ratio']:.2f} | {t['pg2015']['stages_ms']['shade']:.0f} → "
                         f"{t['planar']['stages_ms']['shade']:.0f} |")
        lines.append("")
    lines.append("![error against time](glossy_reflections.png)\n")
    return "\n".join(lines)


def plot(res, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from imaging import tonemap
    n = len(res["scenes"])
    fig, axes = plt.subplots(2, n, figsize=(3.2 * n, 5.6), gridspec_kw={"height_ratios": [1.2, 1]}, squeeze=False)
    for i, s in enumerate(res["scenes"]):
        ax = axes[0, i]
        for model, color in (("pg2015", "#7570b3"), ("planar", "#d95f02")):
            cs = [c for c in s["configs"] if c["model"] == model]
            ax.plot([c["ms"] for c in cs], [c["glossy_relmse"] for c in cs], "o-", color=color, label=model, ms=4)
            for c in cs:
                ax.annotate(c["label"].split()[1], (c["ms"], c["glossy_relmse"]), fontsize=6)
        ax.axhline(s["cycles"]["noise_relmse"]["glossy"], color="k", lw=0.6, ls=":", label="Cycles noise")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_title(s["scene"], fontsize=9)
        ax.set_xlabel("ms per frame", fontsize=8)
        if i == 0:
            ax.set_ylabel("glossy relMSE vs Cycles", fontsize=8)
            ax.legend(fontsize=7)
        ims = s["images"]
        strip = np.concatenate([tonemap(np.asarray(ims[k]).reshape(H, W, 3)) for k in ("cycles", "pg2015", "planar")], 0)
        axes[1, i].imshow(strip)
        axes[1, i].set_axis_off()
        axes[1, i].set_title("Cycles / pg2015 64 / planar 64 (glossy)", fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=100)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="64 Cycles samples per seed, 1 timed frame")
    ap.add_argument("--spp", type=int, default=None)
    ap.add_argument("--frames", type=int, default=None)
    ap.add_argument("--repeats", type=int, default=7, help="interleaved frames of the old/new timing")
    ap.add_argument("--timing-only", action="store_true", help="rerun the old/new timing, keep the scenes")
    ap.add_argument("--scenes", nargs="*", default=list(SCENES))
    ap.add_argument("--out", default=os.path.join(ROOT, "docs"))
    args = ap.parse_args()
    args.spp = args.spp or (64 if args.quick else 256)
    args.frames = args.frames or (1 if args.quick else 3)
    t0 = time.perf_counter()
    path = os.path.join(args.out, "glossy_reflections.json")
    if args.timing_only:
        with open(path) as f:
            res = json.load(f)
    else:
        tmp = tempfile.mkdtemp(prefix="vsgl_glossy_")
        res = {"command": "python bench/glossy_reflections.py" + (" --quick" if args.quick else ""),
               "machine": f"{os.cpu_count()} cores {platform.machine()}, Python {platform.python_version()}, "
                          f"bpy {bpy.app.version_string}", "date": time.strftime("%Y-%m-%d %H:%M"),
               "spp": args.spp, "scenes": [run_scene(name, args, tmp) for name in args.scenes]}
        res["seconds"] = time.perf_counter() - t0
        os.makedirs(args.out, exist_ok=True)
        plot(res, os.path.join(args.out, "glossy_reflections.png"))
        for s in res["scenes"]:
            del s["images"]
    res["timing"] = timing(args)
    res["timing_repeats"] = args.repeats
    res["timing_command"] = "python bench/glossy_reflections.py --timing-only"
    with open(path, "w") as f:
        json.dump(res, f, indent=1)
    with open(os.path.join(args.out, "glossy_reflections.md"), "w") as f:
        f.write(markdown(res))
    print(markdown(res))


if __name__ == "__main__":
    main()
