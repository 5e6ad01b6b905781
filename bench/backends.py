"""Speed of the two backends: stage times and (pixel × VSGL) pairs per second.

    python bench/backends.py [--quick] [--culling-only] [--numpy-pixels 8192] [--json FILE]

Shading: the synthetic wall + glossy floor G-buffer at 480×270, 960×540 and 1920×1080 with 2, 32,
128, 512 and 2048 VSGLs (importance clusters of a 128² RSM), receiver model sg2024 for the sweep
plus every model at 1080p/128. GLSL times cover the dispatches and the one read-back (the G-buffer
is uploaded first, as the raster stage leaves it on the GPU); numpy runs on ``--numpy-pixels``
pixels of the same frame (a full 1080p × 2048 frame would take about an hour) and its frame time
is that throughput scaled to the frame — labelled as such. Generation: a 512² RSM into 2 … 8192
VSGLs on both backends. Tile culling: GLSL frames of the largest resolution at 128 and 512
VSGLs with the default model and ε = 0.01, cull pass included. Each figure is the median of
``--repeats`` runs after one warm-up.
Prints the machine, the GL renderer and markdown tables; writes JSON.
"""
import argparse
import json
import os
import platform
import sys
import time

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)

RESOLUTIONS = ((480, 270), (960, 540), (1920, 1080))
COUNTS = (2, 32, 128, 512, 2048)
#: generation cases on a 512² RSM: (label, clustering, arguments)
GENERATION = (("two (2 VSGLs)", "two", {}), ("tiles level 4 (2048)", "tiles", {"level": 4}),
              ("tiles level 3 (8192)", "tiles", {"level": 3}), ("importance 128", "importance", {"count": 128}),
              ("importance 2048", "importance", {"count": 2048}))


#: VSGL counts of the tile-culled frames (largest resolution, default model, ε = CULL_TOLERANCE)
CULL_COUNTS = (128, 512)
CULL_TOLERANCE = 0.01


def culled_frame(gtex, w, h, local, table, cam, repeats):
    """GLSL frame time with tile culling: the cull pass (L_ref, tile statistics, bounds) plus the
    culled shading and the read-back, against the share of pairs it shades."""
    from vsgl_addon.core import shading
    from vsgl_addon.gpu import cull as gcull
    from vsgl_addon.gpu import shade as gshade
    from vsgl_addon.gpu import textures
    eye = (cam[0], cam[1], False)
    floors = (shading.variance_floor(local, np.float64), shading.variance_floor(local))
    state = {}

    def cull():
        state["mask"], state["tc"] = gcull.cull_textures(gtex, w, h, table, len(local), floors,
                                                         shading.DEFAULT_MODEL, CULL_TOLERANCE, eye)

    def frame():
        cull()
        d, g = gshade.shade_textures(gtex, w, h, table, len(local), floors[1], shading.DEFAULT_MODEL,
                                     eye=eye, cull=state["mask"])
        textures.download(d)
        textures.download(g)
    def full():
        d, g = gshade.shade_textures(gtex, w, h, table, len(local), floors[1], shading.DEFAULT_MODEL,
                                     eye=eye)
        textures.download(d)
        textures.download(g)
    t_full = median_time(full, repeats)
    t_cull = median_time(cull, repeats)
    t = median_time(frame, repeats)
    return {"width": w, "height": h, "vsgls": len(local), "model": shading.DEFAULT_MODEL,
            "tolerance": CULL_TOLERANCE, "seconds": t, "cull_seconds": t_cull,
            "unculled_seconds": t_full, "kept": state["tc"].kept_fraction}


def median_time(fn, repeats):
    fn()  # warm-up (shader compilation, caches)
    ts = []
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t)
    return float(np.median(ts))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="480×270 and 960×540, K ≤ 512 (CI smoke)")
    ap.add_argument("--numpy-pixels", type=int, default=8192)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--json", default=None, help="default bench/results/backends[_culling].json")
    ap.add_argument("--culling-only", action="store_true",
                    help="only the tile-culled frames (largest resolution); prints that table")
    args = ap.parse_args()
    if args.json is None:
        name = "backends_culling.json" if args.culling_only else "backends.json"
        args.json = os.path.join(ROOT, "bench", "results", name)

    import bpy  # noqa: F401  (the gpu module needs Blender)
    from vsgl_addon.core import shading, synthetic, vsgl
    from vsgl_addon.gpu import generate as ggen
    from vsgl_addon.gpu import shade as gshade
    from vsgl_addon.gpu import textures
    from vsgl_addon.gpu.context import call_with_gpu_context

    resolutions = RESOLUTIONS[:2] if args.quick else RESOLUTIONS
    counts = COUNTS[:4] if args.quick else COUNTS
    if args.culling_only:
        resolutions, counts = resolutions[-1:], tuple(k for k in counts if k in CULL_COUNTS)
    quads, light, cam = synthetic.wall_and_floor()
    rsm128 = synthetic.spot_rsm(quads, light[0], light[1], light[2], 128, light[3])
    rsm512 = synthetic.spot_rsm(quads, light[0], light[1], light[2], 512, light[3])
    sets = {k: vsgl.generate(rsm128, "importance", count=k) for k in counts}
    gbuffers = {(w, h): synthetic.camera_gbuffer(quads, cam[0], cam[1], cam[2], w, h) for w, h in resolutions}

    def models_for(w, h, k):
        """Every model at 1080p (960×540 with --quick) and 128 VSGLs; sg2024 elsewhere."""
        every = (w, h, k) == (1920, 1080, 128) or (args.quick and (w, k) == (960, 128))
        return shading.MODELS if every else ("sg2024",)

    def gpu_job():
        import gpu
        out = {"renderer": gpu.platform.renderer_get(), "vendor": gpu.platform.vendor_get(),
               "version": gpu.platform.version_get(), "shade": [], "generate": [], "culled": []}
        for w, h in resolutions:
            gb = gbuffers[(w, h)]
            x = np.where(gb.valid[:, None], gb.position, 0.0)
            # as the engine runs it: the view direction comes from the camera position
            cols = {"pos": [x, gb.valid], "nor": [gb.normal, np.zeros(len(gb))],
                    "albedo": [gb.albedo, np.zeros(len(gb))], "spec": [gb.specular, gb.alpha]}
            gtex = {key: textures.upload(*textures.pack(c, w * h, w)) for key, c in cols.items()}
            for k in counts:
                local = sets[k].about(np.zeros(3))
                table = gshade.vsgl_table(local)
                for model in () if args.culling_only else models_for(w, h, k):
                    def run():
                        d, g = gshade.shade_textures(gtex, w, h, table, len(local),
                                                     shading.variance_floor(local), model,
                                                     eye=(cam[0], cam[1], False))
                        textures.download(d)
                        textures.download(g)
                    t = median_time(run, args.repeats)
                    out["shade"].append({"width": w, "height": h, "vsgls": len(local), "model": model,
                                         "seconds": t, "pairs_per_s": w * h * len(local) / t})
                if (w, h) == resolutions[-1] and k in CULL_COUNTS:
                    out["culled"].append(culled_frame(gtex, w, h, local, table, cam, args.repeats))
        for label, clustering, kw in () if args.culling_only else GENERATION:
            t = median_time(lambda: ggen.generate(rsm512, clustering, **kw), args.repeats)
            out["generate"].append({"rsm": 512, "clustering": label, "seconds": t})
        return out

    gpu_res = call_with_gpu_context(gpu_job)

    np_res = {"shade": [], "generate": []}
    for w, h in () if args.culling_only else resolutions:
        gb_full = gbuffers[(w, h)]
        idx = np.linspace(0, len(gb_full) - 1, min(args.numpy_pixels, len(gb_full))).astype(int)
        sub = gb_full.take(idx)
        for k in counts:
            for model in models_for(w, h, k):
                t = median_time(lambda: shading.shade(sub, sets[k], model), 1)
                rate = len(sub) * len(sets[k]) / t
                np_res["shade"].append({"width": w, "height": h, "vsgls": len(sets[k]), "model": model,
                                        "seconds": w * h * len(sets[k]) / rate, "pairs_per_s": rate,
                                        "measured_pixels": len(sub)})
    for label, clustering, kw in () if args.culling_only else GENERATION:
        t = median_time(lambda: vsgl.generate(rsm512, clustering, **kw), 1)
        np_res["generate"].append({"rsm": 512, "clustering": label, "seconds": t})

    machine = {"cpu": platform.processor() or platform.machine(), "cores": os.cpu_count(),
               "python": platform.python_version(), "numpy": np.__version__,
               "gl_renderer": gpu_res["renderer"], "gl_vendor": gpu_res["vendor"],
               "gl_version": gpu_res["version"]}
    print(f"machine: {machine['cores']} cores {machine['cpu']}; GL renderer: {machine['gl_renderer']}"
          f" ({machine['gl_vendor']}, {machine['gl_version']})")
    print(f"numpy frame times are its throughput on {args.numpy_pixels} pixels scaled to the frame\n")
    print("| resolution | VSGLs | model | GLSL ms | GLSL M pairs/s | numpy ms (scaled) | numpy M pairs/s | GLSL/numpy |")
    print("|---|---|---|---|---|---|---|---|")
    for g, n in zip(gpu_res["shade"], np_res["shade"]):
        print(f"| {g['width']}×{g['height']} | {g['vsgls']} | {g['model']} | {g['seconds'] * 1e3:.1f} | "
              f"{g['pairs_per_s'] / 1e6:.1f} | {n['seconds'] * 1e3:.0f} | {n['pairs_per_s'] / 1e6:.2f} | "
              f"{g['pairs_per_s'] / n['pairs_per_s']:.0f}× |")
    print(f"\n| resolution | VSGLs | model | GLSL ms unculled | GLSL ms, tile culling ε = {CULL_TOLERANCE} | "
          "of which culling | pairs shaded |")
    print("|---|---|---|---|---|---|---|")
    for c in gpu_res["culled"]:
        print(f"| {c['width']}×{c['height']} | {c['vsgls']} | {c['model']} | {c['unculled_seconds'] * 1e3:.1f} | "
              f"{c['seconds'] * 1e3:.1f} | {c['cull_seconds'] * 1e3:.1f} | {100 * c['kept']:.1f} % |")
    print("\n| generation, 512² RSM | GLSL ms | numpy ms |")
    print("|---|---|---|")
    for g, n in zip(gpu_res["generate"], np_res["generate"]):
        print(f"| {g['clustering']} | {g['seconds'] * 1e3:.1f} | {n['seconds'] * 1e3:.1f} |")
    os.makedirs(os.path.dirname(args.json), exist_ok=True)
    with open(args.json, "w") as fh:
        json.dump({"machine": machine, "glsl": gpu_res, "numpy": np_res}, fh, indent=1)
    print(f"\nwrote {args.json}")


if __name__ == "__main__":
    main()
