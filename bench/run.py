"""Speed against error on the benchmark scenes: references, sweeps, metrics, plots (``make bench``).

    python bench/run.py [--full] [--scenes open_room grazing] [--out bench/results]

Per scene (bench/scenes.py), at 160×90 (``--full``: 480×270, more samples, RSM up to 512²):

* references: Cycles one bounce (``max_bounces = 1``, clamps 0, filter glossy 0, no denoising;
  indirect = DiffInd·DiffCol + GlossInd·GlossCol; two seeds, whose disagreement gives its noise)
  and the brute-force VPL sum over every texel of the same RSM (core.reference; up to 128², 256²
  with ``--full``: it costs pixels × N² pairs in numpy);
* peers: EEVEE's own ray-traced indirect (screen-space tracing + fast GI, no probes: the scenes
  have none; its indirect is EEVEE with ray tracing minus EEVEE without) and clamped VPLs at the
  VSGL count (core.reference.representative_vpls, 1/d² clamped at 5 % of the scene size);
* sweeps: VSGL count 2 … 2048 (GLSL, default model), receiver model (GLSL, 128 VSGLs), RSM size,
  backend (numpy vs GLSL) and precision (numpy float32 vs float64);
* metrics on the indirect buffer — against the brute force (approximation error) and against
  Cycles (end to end) — and on the final image (EEVEE direct + indirect vs Cycles): relMSE
  (ε = 1e-2, top 0.01 % dropped), RMSE, mean HDR-FLIP with a per-scene fixed exposure range;
* time: median over ``--frames`` frames after one warm-up of raster + generate + shade.

Writes ``<out>/<scene>.json``, ``<out>/results.md``, ``<out>/<scene>_pareto.png`` and
``<out>/<scene>_images.png`` (Cycles indirect, brute force, the best VSGL count of the default
model, EEVEE ray-traced indirect; FLIP map of that VSGL image against Cycles).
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


def read_exr_layer(path, layer, names=("R", "G", "B")):
    import OpenEXR
    with OpenEXR.File(str(path), separate_channels=True) as f:
        ch = {}
        for part in f.parts:
            ch.update(part.channels)
    planes = [np.asarray(ch[f"ViewLayer.{layer}.{c}"].pixels, np.float64) for c in names]
    return np.stack(planes, -1).reshape(-1, len(names))


def render_to_exr(scene, path):
    import bpy
    im = scene.render.image_settings
    im.media_type = "MULTI_LAYER_IMAGE"
    im.color_depth = "32"
    scene.render.filepath = str(path)
    t = time.perf_counter()
    bpy.ops.render.render(write_still=True, scene=scene.name)
    return time.perf_counter() - t


def cycles_one_bounce(scene, samples):
    """Set ``scene`` up for Cycles one bounce, the truth (DESIGN.md, Oracles): max bounces 1,
    clamps off, filter glossy 0, no denoising or adaptive sampling, the four colour/light passes."""
    scene.render.engine = "CYCLES"
    c = scene.cycles
    c.device, c.samples, c.use_denoising, c.use_adaptive_sampling = "CPU", samples, False, False
    c.max_bounces = c.diffuse_bounces = c.glossy_bounces = 1
    c.transmission_bounces = c.volume_bounces = c.transparent_max_bounces = 0
    c.sample_clamp_direct = c.sample_clamp_indirect = 0.0
    c.blur_glossy = 0.0
    c.light_sampling_threshold = 0.0
    vl = scene.view_layers[0]
    for p in ("diffuse_indirect", "diffuse_color", "glossy_indirect", "glossy_color"):
        setattr(vl, f"use_pass_{p}", True)
    return c


def cycles_reference(scene, tmp, samples):
    """(indirect, combined, noise relMSE of the indirect, seconds) of Cycles one bounce."""
    from vsgl_addon.core.metrics import relmse
    c = cycles_one_bounce(scene, samples)
    halves, combined, secs = [], [], 0.0
    for seed in (1, 2):
        c.seed = seed
        path = os.path.join(tmp, f"cycles{seed}.exr")
        secs += render_to_exr(scene, path)
        ind = (read_exr_layer(path, "Diffuse Indirect") * read_exr_layer(path, "Diffuse Color")
               + read_exr_layer(path, "Glossy Indirect") * read_exr_layer(path, "Glossy Color"))
        halves.append(ind)
        combined.append(read_exr_layer(path, "Combined"))
    # the mean of two independent halves has a quarter of the variance of one half
    noise = relmse(halves[0], halves[1]) / 4.0
    return 0.5 * (halves[0] + halves[1]), 0.5 * (combined[0] + combined[1]), noise, secs


def eevee_images(scene, tmp):
    """(direct only, ray-traced indirect peer, seconds of the ray-traced render)."""
    scene.render.engine = "BLENDER_EEVEE"
    e = scene.eevee
    e.use_raytracing = False
    e.taa_render_samples = 1
    render_to_exr(scene, os.path.join(tmp, "eevee_direct.exr"))
    direct = read_exr_layer(os.path.join(tmp, "eevee_direct.exr"), "Combined")
    e.use_raytracing = True
    e.ray_tracing_method = "SCREEN"
    e.use_fast_gi = True
    e.taa_render_samples = 16
    secs = render_to_exr(scene, os.path.join(tmp, "eevee_rt.exr"))
    rt = read_exr_layer(os.path.join(tmp, "eevee_rt.exr"), "Combined")
    e.use_raytracing = False
    e.taa_render_samples = 1
    return direct, np.maximum(rt - direct, 0.0), secs


def flip_range(reference_final):
    """Fixed HDR-FLIP exposures per scene, from the full-illumination reference (§1.2)."""
    lum = reference_final @ np.array([0.2126, 0.7152, 0.0722])
    top = max(float(np.percentile(lum, 99.5)), 1e-6)
    start = float(np.log2(0.85 / top))
    return start, start + 4.0, 5


def metrics_for(img, ref, shape, frange):
    from imaging import hdr_flip
    from vsgl_addon.core.metrics import relmse, rmse
    h, w = shape
    flip_mean, _ = hdr_flip(ref.reshape(h, w, 3), img.reshape(h, w, 3), *frange)
    return {"relmse": relmse(img, ref), "rmse": rmse(img, ref), "flip": flip_mean}


def to_image_rows(arr, w, h):
    """Core pass order (rows bottom-to-top) → EXR order (top-to-bottom)."""
    return np.asarray(arr, np.float64).reshape(h, w, 3)[::-1].reshape(-1, 3)


def frame_runner(snapshot):
    """``run(settings, frames[, with_stats]) → (indirect, median stage seconds[, stats])`` and
    ``buffers(settings)`` for one exported frame, both inside a GPU context (the pipeline exactly
    as the engine runs it)."""
    from vsgl_addon.gpu.context import call_with_gpu_context
    from vsgl_addon.gpu.raster import rasterize
    from vsgl_addon.frame import frame_buffers, run_frame

    def run(settings, frames, with_stats=False):
        results = call_with_gpu_context(
            lambda: [run_frame(snapshot, rasterize, settings) for _ in range(frames + 1)])
        timed = results[1:]                           # the first frame compiles shaders
        stages = {k: float(np.median([r.timings[k] for r in timed])) for k in timed[0].timings}
        out = (results[-1].passes["VSGL Indirect"], stages)
        return out + (results[-1].stats,) if with_stats else out

    def buffers(settings):
        return call_with_gpu_context(lambda: frame_buffers(snapshot, rasterize, settings))
    return run, buffers


def gl_renderer():
    import gpu
    from vsgl_addon.gpu.context import call_with_gpu_context
    return call_with_gpu_context(gpu.platform.renderer_get)


def run_scene(name, args, tmp):
    import bpy
    import scenes
    from vsgl_addon.core import reference
    from vsgl_addon.frame import FrameSettings
    from vsgl_addon.scene.export import export_scene

    w, h = (480, 270) if args.full else (160, 90)
    scene = scenes.build(name, w, h)
    if bpy.context.window is not None:
        bpy.context.window.scene = scene
    with bpy.context.temp_override(scene=scene, view_layer=scene.view_layers[0]):
        depsgraph = bpy.context.evaluated_depsgraph_get()
        snapshot = export_scene(depsgraph, w, h)
    run, buffers = frame_runner(snapshot)

    cyc_ind, cyc_final, cyc_noise, cyc_secs = cycles_reference(scene, tmp, 512 if args.full else 128)
    eevee_direct, eevee_ind, eevee_secs = eevee_images(scene, tmp)
    frange = flip_range(cyc_final)
    brute_sizes = args.brute_sizes or ((64, 128, 256) if args.full else (64, 128))   # pixels × N² pairs
    rsm_sizes = (64, 128, 256, 512) if args.full else (64, 128, 256)
    out = {"scene": name, "resolution": [w, h], "cycles": {"seconds": cyc_secs, "noise_relmse": cyc_noise},
           "flip_exposures": frange, "references": {}, "configs": [], "peers": []}

    brute = {}
    for n in brute_sizes:
        _, gbuf, rsms = buffers(FrameSettings(rsm_resolution=n))
        t = time.perf_counter()
        b = sum(reference.vpl_brute_force(gbuf, r).total for r in rsms)
        secs = time.perf_counter() - t
        brute[n] = to_image_rows(b, w, h)
        out["references"][f"brute_force_rsm{n}"] = {
            "rsm": n, "seconds": secs, "vs_cycles": metrics_for(brute[n], cyc_ind, (h, w), frange)}

    from vsgl_addon.core.shading import DEFAULT_MODEL, MODELS
    configs = []
    for k in (2, 8, 32, 128, 512, 2048):
        configs.append(("count", dict(vsgl_count=k, backend="glsl")))
    for m in MODELS:
        if m != DEFAULT_MODEL:
            configs.append(("model", dict(vsgl_count=128, backend="glsl", model=m)))
    for n in rsm_sizes:
        if n != 128:
            configs.append(("rsm", dict(vsgl_count=128, backend="glsl", rsm_resolution=n)))
    for k in (32, 128):
        configs.append(("backend", dict(vsgl_count=k, backend="numpy")))
    for m in (DEFAULT_MODEL, "sg2024"):
        configs.append(("precision", dict(vsgl_count=128, backend="numpy", precision="float64", model=m)))
    images = {}
    for sweep, kw in configs:
        settings = FrameSettings(rsm_resolution=kw.get("rsm_resolution", 128), clustering="importance",
                                 vsgl_count=kw["vsgl_count"], model=kw.get("model", DEFAULT_MODEL),
                                 precision=kw.get("precision", "float32"), backend=kw["backend"])
        ind, timing = run(settings, args.frames)
        ind = to_image_rows(ind, w, h)
        final = eevee_direct + ind
        row = {"sweep": sweep, **{k: getattr(settings, k) for k in
                                  ("rsm_resolution", "vsgl_count", "model", "precision", "backend")},
               "ms": 1e3 * sum(timing.values()), "stage_ms": {k: 1e3 * v for k, v in timing.items()},
               "vs_brute_force": (metrics_for(ind, brute[settings.rsm_resolution], (h, w), frange)
                                  if settings.rsm_resolution in brute else None),
               "vs_cycles": metrics_for(ind, cyc_ind, (h, w), frange),
               "final_vs_cycles": metrics_for(final, cyc_final, (h, w), frange)}
        out["configs"].append(row)
        images[(settings.vsgl_count, settings.model, settings.backend, settings.rsm_resolution,
                settings.precision)] = ind
        vb = row["vs_brute_force"]["relmse"] if row["vs_brute_force"] else float("nan")
        print(f"  {name} {sweep:9s} K={settings.vsgl_count:5d} {settings.model:7s} {settings.backend:5s} "
              f"rsm {settings.rsm_resolution} {settings.precision}: {row['ms']:8.1f} ms  relMSE vs "
              f"brute {vb:.4f}, vs Cycles {row['vs_cycles']['relmse']:.4f}", flush=True)

    # peers
    out["peers"].append({"peer": "EEVEE ray tracing", "ms": 1e3 * eevee_secs,
                         "vs_cycles": metrics_for(eevee_ind, cyc_ind, (h, w), frange),
                         "final_vs_cycles": metrics_for(eevee_direct + eevee_ind, cyc_final, (h, w), frange)})
    _, gbuf, rsms = buffers(FrameSettings(rsm_resolution=128))
    lo, hi = snapshot.bounds()
    clamp = 0.05 * float(np.max(hi - lo))
    for k in (32, 128, 512):
        t = time.perf_counter()
        v = sum(reference.vpl_brute_force(gbuf, reference.representative_vpls(r, k), min_distance=clamp).total
                for r in rsms)
        secs = time.perf_counter() - t
        v = to_image_rows(v, w, h)
        out["peers"].append({"peer": f"clamped VPLs ({k})", "vpls": k, "ms": 1e3 * secs,
                             "vs_brute_force": metrics_for(v, brute[128], (h, w), frange),
                             "vs_cycles": metrics_for(v, cyc_ind, (h, w), frange)})
    pictures(name, args.out, out, (h, w), cyc_ind, brute[128], images, eevee_ind, frange)
    with open(os.path.join(args.out, f"{name}.json"), "w") as fh:
        json.dump(out, fh, indent=1)
    bpy.data.scenes.remove(scene)
    return out


def pareto(points):
    """Indices of the points not dominated in (ms, error), sorted by ms."""
    idx = sorted(range(len(points)), key=lambda i: (points[i][0], points[i][1]))
    front, best = [], np.inf
    for i in idx:
        if points[i][1] < best:
            front.append(i)
            best = points[i][1]
    return front


def pictures(name, out_dir, res, shape, cyc_ind, brute, images, eevee_ind, frange):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from imaging import hdr_flip, save_png, side_by_side, tonemap
    h, w = shape
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    for ax, key, title in ((axes[0], "vs_cycles", "end to end: indirect vs Cycles one bounce"),
                           (axes[1], "vs_brute_force", "approximation: indirect vs brute-force VPLs")):
        rows = [r for r in res["configs"] if r["backend"] == "glsl" and r["precision"] == "float32"
                and r[key] is not None]
        pts = [(r["ms"], r[key]["relmse"]) for r in rows]
        for r, (x, y) in zip(rows, pts):
            ax.scatter(x, y, c={"sg2024": "C0", "pg2015": "C1", "sg": "C2", "asg-asg": "C3"}[r["model"]], s=22)
            ax.annotate(f"{r['vsgl_count']}" + (f"/{r['rsm_resolution']}²" if r["rsm_resolution"] != 128 else ""),
                        (x, y), fontsize=7, xytext=(3, 3), textcoords="offset points")
        front = pareto(pts)
        ax.plot([pts[i][0] for i in front], [pts[i][1] for i in front], "k--", lw=0.8, label="Pareto front (GLSL)")
        nrows = [r for r in res["configs"] if r["backend"] == "numpy" and r[key] is not None]
        ax.scatter([r["ms"] for r in nrows], [r[key]["relmse"] for r in nrows], marker="s", facecolors="none",
                   edgecolors="grey", label="numpy backend")
        for p in res["peers"]:
            if key in p:
                ax.scatter(p["ms"], p[key]["relmse"], marker="^", c="C4" if "VPL" in p["peer"] else "C5")
                ax.annotate(p["peer"], (p["ms"], p[key]["relmse"]), fontsize=7, xytext=(3, -8), textcoords="offset points")
        if key == "vs_cycles":
            for ref in res["references"].values():
                ax.scatter(ref["seconds"] * 1e3, ref["vs_cycles"]["relmse"], marker="*", c="k", s=60)
                ax.annotate(f"brute force {ref['rsm']}²", (ref["seconds"] * 1e3, ref["vs_cycles"]["relmse"]),
                            fontsize=7, xytext=(3, 3), textcoords="offset points")
            ax.axhline(res["cycles"]["noise_relmse"], color="grey", lw=0.6, ls=":", label="Cycles noise")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("ms per frame (raster + generate + shade)")
        ax.set_ylabel("relMSE")
        ax.set_title(title, fontsize=9)
        for m, c in (("sg2024", "C0"), ("pg2015", "C1"), ("sg", "C2"), ("asg-asg", "C3")):
            ax.scatter([], [], c=c, label=m)
        ax.legend(fontsize=6)
    fig.suptitle(f"{name} ({w}×{h}); numbers: VSGL count (/RSM size)", fontsize=10)
    fig.tight_layout()
    fig.savefig(os.path.join(out_dir, f"{name}_pareto.png"), dpi=110)
    plt.close(fig)
    from vsgl_addon.core.shading import DEFAULT_MODEL
    best = min((r for r in res["configs"] if r["backend"] == "glsl" and r["model"] == DEFAULT_MODEL
                and r["rsm_resolution"] == 128), key=lambda r: r["vs_cycles"]["relmse"])
    vs = images[(best["vsgl_count"], DEFAULT_MODEL, "glsl", 128, "float32")]
    exposure = frange[0] + 2.0
    pics = [tonemap(x.reshape(h, w, 3), exposure) for x in (cyc_ind, brute, vs, eevee_ind)]
    _, fmap = hdr_flip(cyc_ind.reshape(h, w, 3), vs.reshape(h, w, 3), *frange)
    save_png(os.path.join(out_dir, f"{name}_images.png"), side_by_side(pics + [np.asarray(fmap)[..., :3]]))


def markdown(results, machine, command):
    lines = [f"Machine: {machine}. Command: `{command}`.", ""]
    for res in results:
        w, h = res["resolution"]
        lines += [f"### {res['scene']} ({w}×{h}; Cycles noise relMSE {res['cycles']['noise_relmse']:.4f})", "",
                  "| method | ms | relMSE vs brute force | relMSE vs Cycles | FLIP vs Cycles | final relMSE | final FLIP |",
                  "|---|---|---|---|---|---|---|"]
        for r in res["configs"]:
            label = (f"VSGL {r['vsgl_count']} {r['model']} {r['backend']} RSM {r['rsm_resolution']}² "
                     f"{r['precision']}")
            vb = f"{r['vs_brute_force']['relmse']:.4f}" if r["vs_brute_force"] else "–"
            lines.append(f"| {label} | {r['ms']:.1f} | {vb} | "
                         f"{r['vs_cycles']['relmse']:.4f} | {r['vs_cycles']['flip']:.4f} | "
                         f"{r['final_vs_cycles']['relmse']:.4f} | {r['final_vs_cycles']['flip']:.4f} |")
        for name, ref in res["references"].items():
            lines.append(f"| brute-force VPLs, RSM {ref['rsm']}² | {ref['seconds'] * 1e3:.0f} | 0 | "
                         f"{ref['vs_cycles']['relmse']:.4f} | {ref['vs_cycles']['flip']:.4f} | – | – |")
        for p in res["peers"]:
            vb = p.get("vs_brute_force", {}).get("relmse")
            fin = p.get("final_vs_cycles")
            fin_cells = f"{fin['relmse']:.4f} | {fin['flip']:.4f}" if fin else "– | –"
            lines.append(f"| {p['peer']} | {p['ms']:.0f} | {'–' if vb is None else f'{vb:.4f}'} | "
                         f"{p['vs_cycles']['relmse']:.4f} | {p['vs_cycles']['flip']:.4f} | {fin_cells} |")
        lines.append("")
    return "\n".join(lines)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--full", action="store_true", help="480×270, Cycles 2×512 samples, RSM up to 512²")
    ap.add_argument("--scenes", nargs="*", default=None)
    ap.add_argument("--frames", type=int, default=3, help="timed frames per configuration (after a warm-up)")
    ap.add_argument("--out", default=os.path.join(ROOT, "bench", "results"))
    ap.add_argument("--brute-sizes", type=int, nargs="*", default=None,
                    help="RSM sizes of the brute-force reference (default 64 128; --full 64 128 256)")
    args = ap.parse_args()
    import scenes
    os.makedirs(args.out, exist_ok=True)
    t0 = time.perf_counter()
    results = []
    with tempfile.TemporaryDirectory() as tmp:
        for name in args.scenes or scenes.SCENES:
            print(f"scene {name}", flush=True)
            results.append(run_scene(name, args, tmp))
    machine = (f"{os.cpu_count()} cores {platform.machine()}, Python {platform.python_version()}, "
               f"numpy {np.__version__}, GL renderer {gl_renderer()}")
    command = "python bench/run.py" + (" --full" if args.full else "")
    with open(os.path.join(args.out, "results.md"), "w") as fh:
        fh.write(markdown(results, machine, command))
    print(f"\nwrote {args.out}/results.md and plots in {time.perf_counter() - t0:.0f} s")


if __name__ == "__main__":
    main()
