"""Indirect visibility against Cycles one bounce and the ray-cast brute force, with its cost.

    .venv/bin/python bench/visibility.py [--scenes …] [--size 96x54] [--no-brute]

Per scene (bench/scenes.py): Cycles one bounce (2 × 128 spp), the brute-force VPL sum over the
same RSMs with every pair ray cast (Embree), and VSGL (GLSL, the defaults) with indirect shadows
off, seen from each VSGL's centre (1 Shadow Point) and from 4 points of its cluster at block scales
1, 2 and 4 — relMSE against both references, mean and luminance correlation against Cycles, the
frame's stage times (median of 3 after a warm-up), and for the two-room scenes the leak: room B's
mean indirect over room A's (the image's right and left halves, the wall's columns left out).
Writes its tables into ``docs/visibility.md`` between its markers (with the cost table of
``docs/visibility_cost.json``, written by ``bench/visibility_cost.py --json
docs/visibility_cost.json``), ``docs/visibility.json`` and ``docs/visibility.png``.
"""
import argparse
import json
import os
import sys
import tempfile

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

from doc_tables import write_tables  # noqa: E402

#: (label, FrameSettings over the defaults: 64 VSGLs, Shadow Points 4, 256 maps, Half): the default
#: is "4 points"; "1 point" sees each VSGL's shadows from its own centre (one map per VSGL)
CONFIGS = [("off", dict(visibility="off")), ("1 point", dict(visibility_points=1, visibility_maps=64)),
           ("4 points", {}), ("4 points, quarter", dict(visibility_scale=4)),
           ("4 points, full", dict(visibility_scale=1)), ("4 points, 64 maps", dict(visibility_maps=64))]
#: the scenes whose leak (room B over room A) is measured
LEAK_SCENES = ("two_rooms", "doorway", "door_gap", "big_rooms")


def leak(img, w, h):
    """Room B's mean indirect over room A's (columns right and left of the middle 10 %)."""
    lum = np.asarray(img, np.float64).reshape(h, w, 3).mean(-1)
    gap = max(1, w // 20)
    a = lum[:, :w // 2 - gap].mean()
    b = lum[:, w // 2 + gap:].mean()
    return float(b / max(a, 1e-30))


def run_scene(name, w, h, brute, tmp):
    import bpy
    import run as bench_run
    import scenes
    from vsgl_addon.core import reference
    from vsgl_addon.core.metrics import relmse
    from vsgl_addon.frame import FrameSettings, occluders
    from vsgl_addon.scene.export import export_scene
    scene = scenes.build(name, w, h)
    with bpy.context.temp_override(scene=scene, view_layer=scene.view_layers[0]):
        snapshot = export_scene(bpy.context.evaluated_depsgraph_get(), w, h)
    frames, buffers = bench_run.frame_runner(snapshot)
    cyc, _, noise, cyc_secs = bench_run.cycles_reference(scene, tmp, 128)
    out = {"scene": name, "size": [w, h], "cycles": {"seconds": cyc_secs, "noise_relmse": noise}, "configs": []}
    images = {"Cycles one bounce": cyc}
    bf = None
    if brute:
        import time
        origin, gbuf, rsms = buffers(FrameSettings(rsm_resolution=64))
        occ = occluders(snapshot, origin)
        t = time.perf_counter()
        bf = bench_run.to_image_rows(sum(reference.vpl_brute_force(gbuf, r, occluders=occ).total for r in rsms), w, h)
        out["brute_force"] = {"rsm": 64, "seconds": time.perf_counter() - t, "vs_cycles": relmse(bf, cyc),
                              "mean_vs_cycles": float(bf.mean() / max(cyc.mean(), 1e-30)), "engine": occ.engine}
        images["brute force, ray cast"] = bf
    if name in LEAK_SCENES:
        out["cycles"]["leak"] = leak(cyc, w, h)
        if bf is not None:
            out["brute_force"]["leak"] = leak(bf, w, h)
    for label, kw in CONFIGS:
        st = FrameSettings(rsm_resolution=128, clustering="importance", vsgl_count=64, backend="glsl", **kw)
        img, stages = frames(st, 3)
        img = bench_run.to_image_rows(img, w, h)
        a, b = img.mean(-1), cyc.mean(-1)
        row = {"config": label, "settings": kw, "stage_ms": {k: 1e3 * v for k, v in stages.items()},
               "ms": 1e3 * sum(stages.values()), "vs_cycles": relmse(img, cyc),
               "mean_vs_cycles": float(img.mean() / max(cyc.mean(), 1e-30)),
               "corr": float(np.corrcoef(a, b)[0, 1]) if a.std() > 0 and b.std() > 0 else 0.0}
        if bf is not None:
            row["vs_brute_force"] = relmse(img, bf)
            row["mean_vs_brute_force"] = float(img.mean() / max(bf.mean(), 1e-30))
        if name in LEAK_SCENES:
            row["leak"] = leak(img, w, h)
        out["configs"].append(row)
        print(f"  {name} {label}: {row['ms']:7.1f} ms, relMSE vs Cycles {row['vs_cycles']:.4f}, "
              f"mean {row['mean_vs_cycles']:.3f}, corr {row['corr']:.3f}"
              + (f", vs brute {row['vs_brute_force']:.4f}" if bf is not None else "")
              + (f", leak {row['leak']:.4f}" if "leak" in row else ""), flush=True)
        if label in ("off", "1 point", "4 points"):
            images[f"VSGL, shadows {label}"] = img
    bpy.data.scenes.remove(scene)
    return out, images


def figure(all_images, w, h, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    names = list(all_images)
    cols = max(len(v) for v in all_images.values())
    fig, axes = plt.subplots(len(names), cols, figsize=(2.4 * cols, 1.5 * len(names)), squeeze=False)
    for r, scene in enumerate(names):
        imgs = all_images[scene]
        top = max(float(np.percentile(imgs["Cycles one bounce"], 99.5)), 1e-6)
        for c, ax in enumerate(axes[r]):
            ax.axis("off")
            if c < len(imgs):
                label, img = list(imgs.items())[c]
                ax.imshow(np.clip(img.reshape(h, w, 3) / top, 0, 1) ** (1 / 2.2))
                ax.set_title(f"{scene}: {label}" if c == 0 else label, fontsize=6)
    fig.tight_layout()
    fig.savefig(path, dpi=150)


def cost_table(path):
    """The rows of ``bench/visibility_cost.py --json path`` as a markdown table (or a note)."""
    if not os.path.exists(path):
        return [f"(run `python bench/visibility_cost.py --json {os.path.relpath(path, ROOT)}` first)"]
    rows = json.load(open(path))
    out = ["| scene | size | shadows | frame ms | visibility ms | × shading |", "|---|---|---|---|---|---|"]
    for r in rows:
        out.append(f"| {r['scene']} | {r['size'][0]}×{r['size'][1]} | {r['config']} | {r['frame_ms']:.0f} | "
                   f"{r['visibility_ms']:.0f} | {r['over_shading']:.2f} |")
    return out


BEGIN, END = "<!-- bench/visibility.py writes from here -->", "<!-- end of bench/visibility.py -->"


def markdown(results, command, cost_path):
    """The measurement tables (written between :data:`BEGIN` and :data:`END` of docs/visibility.md)."""
    lines = [f"Command: `{command}` (2-core CI machine, Mesa llvmpipe; GLSL backend at the defaults: 64 VSGLs, "
             "RSM 128², Shadow Points 4, 256 maps of 32² per cube face, Half, unless the row says otherwise). "
             "relMSE against Cycles one bounce (2 × 128 spp) "
             "and against the brute-force VPL sum over RSM 64² with every pair ray cast (Embree). "
             "*Leak*: room B's mean indirect over room A's. Times: median frame stages in ms at 96×54 (small "
             "and noisy; the cost at 480×270 is `python bench/visibility_cost.py`, in the table below it).", "",
             "| scene | shadows | relMSE vs Cycles | vs brute force | mean / Cycles | corr | leak | visibility ms | shading ms | frame ms |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for res in results:
        bf = res.get("brute_force")
        if bf:
            lines.append(f"| {res['scene']} | brute force (ray cast) | {bf['vs_cycles']:.4f} | — | "
                         f"{bf.get('mean_vs_cycles', float('nan')):.3f} | — | {bf.get('leak', float('nan')):.4f} | — | — | "
                         f"{1e3 * bf['seconds']:.0f} |")
        for c in res["configs"]:
            st = c["stage_ms"]
            vis_ms = st.get("visibility maps", 0.0) + st.get("visibility", 0.0)
            lines.append(f"| {res['scene']} | {c['config']} | {c['vs_cycles']:.4f} | {c.get('vs_brute_force', float('nan')):.4f} | "
                         f"{c['mean_vs_cycles']:.3f} | {c['corr']:.3f} | {c.get('leak', float('nan')):.4f} | {vis_ms:.1f} | "
                         f"{st.get('shade', 0.0):.1f} | {c['ms']:.1f} |")
        lines.append(f"| {res['scene']} | Cycles | {res['cycles']['noise_relmse']:.4f} (noise) | — | 1 | 1 | "
                     f"{res['cycles'].get('leak', float('nan')):.4f} | — | — | {1e3 * res['cycles']['seconds']:.0f} |")
    lines += ["", "## Cost at 480×270", "",
              "`python bench/visibility_cost.py` (GLSL at the defaults, median of interleaved frames, llvmpipe): the "
              "visibility's cost is the frame's excess over shadows off, as a multiple of the shading's own time.", "",
              *cost_table(cost_path), "", "![visibility](visibility.png)", ""]
    return "\n".join(lines) + "\n"


def main():
    import scenes
    ap = argparse.ArgumentParser()
    ap.add_argument("--scenes", nargs="*", default=["two_rooms", "doorway", "door_gap", "big_rooms", "occluded",
                                                     "open_room", "colonnade", "window_room", "window_sky",
                                                     "glossy_glossy", "grazing"])
    ap.add_argument("--size", default="96x54")
    ap.add_argument("--no-brute", action="store_true")
    ap.add_argument("--out", default=os.path.join(ROOT, "docs"))
    args = ap.parse_args()
    w, h = map(int, args.size.split("x"))
    results, images = [], {}
    with tempfile.TemporaryDirectory() as tmp:
        for name in args.scenes:
            if name not in scenes.SCENES:
                raise SystemExit(f"unknown scene {name}")
            res, imgs = run_scene(name, w, h, not args.no_brute, tmp)
            results.append(res)
            images[name] = imgs
    os.makedirs(args.out, exist_ok=True)
    with open(os.path.join(args.out, "visibility.json"), "w") as fh:
        json.dump(results, fh, indent=1)
    figure(images, w, h, os.path.join(args.out, "visibility.png"))
    command = "python bench/visibility.py " + " ".join(sys.argv[1:])
    text = markdown(results, command.strip(), os.path.join(args.out, "visibility_cost.json"))
    write_tables(os.path.join(args.out, "visibility.md"), text, BEGIN, END, "Indirect visibility: measurements")
    print(text)


if __name__ == "__main__":
    main()
