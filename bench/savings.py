"""Price of each saving (issue 6): time saved and error added, on the bench scenes.

    python bench/savings.py [--scenes open_room grazing] [--culling-only]

* RSM fitting (``fit_rsm``): each face's window fitted to the geometry it sees and empty faces
  culled, against the full frustum, at equal RSM resolution (64²) — and, for a point light in the
  open room, the cube faces culled;
* quality presets (Draft / Standard / High);
* the rough-receiver glossy shortcut (``rough_cutoff``): shading time, and the error it adds
  against the exact glossy path of the same VSGLs;
* per-tile VSGL culling (``cull_tolerance`` ε) at 480×270, K = 128, on both backends (and the
  other receiver models at ε = 0.01 on GLSL): culling and shading time, the share of pairs
  shaded, and the error added against the unculled frame (relMSE, and the largest pixel error
  over L_ref, which the bound keeps ≤ ε).
Error is relMSE of the indirect buffer against Cycles one bounce (the fitted and full RSMs are
different discretisations, so their common reference is Cycles), 160×90, GLSL, default model.
Prints markdown tables and writes bench/results/savings.json and culling.json.
"""
import argparse
import json
import os
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.dirname(HERE))
sys.path.insert(0, HERE)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--scenes", nargs="*", default=None)
    ap.add_argument("--frames", type=int, default=3)
    ap.add_argument("--out", default=os.path.join(os.path.dirname(HERE), "bench", "results"))
    ap.add_argument("--culling-only", action="store_true", help="only the tile-culling rows")
    args = ap.parse_args()
    os.makedirs(args.out, exist_ok=True)
    import bpy
    import scenes
    from run import cycles_reference, frame_runner, to_image_rows
    from vsgl_addon.core.metrics import relmse
    from vsgl_addon.frame.views import rsm_faces
    from vsgl_addon.frame import QUALITY_PRESETS, FrameSettings
    from vsgl_addon.scene.export import export_scene

    w, h = 160, 90
    rows, cull_rows = [], []
    names = list(args.scenes or scenes.SCENES) + ([] if args.culling_only else ["open_room_point"])
    with tempfile.TemporaryDirectory() as tmp:
        for name in names:
            scene = scenes.build(name.replace("_point", ""), w, h)
            if args.culling_only:
                culling_rows(scene, name, args.frames, cull_rows)
                bpy.data.scenes.remove(scene)
                continue
            if name.endswith("_point"):
                spot = next(ob for ob in scene.objects if ob.type == "LIGHT")
                spot.data.type = "POINT"
                spot.data.energy = 800.0
            with bpy.context.temp_override(scene=scene, view_layer=scene.view_layers[0]):
                snap = export_scene(bpy.context.evaluated_depsgraph_get(), w, h)
            run, _ = frame_runner(snap)
            cyc, _, noise, _ = cycles_reference(scene, tmp, 128)

            baseline = {}

            def measure(label, **kw):
                s = FrameSettings(backend="glsl", **kw)
                ind, t = run(s, args.frames)
                ind = to_image_rows(ind, w, h)
                if label == "K 128, exact glossy":
                    baseline["img"] = ind
                lo, hi = snap.bounds()
                faces = len(rsm_faces(snap, 0.5 * (lo + hi), s.rsm_resolution, s.fit_rsm))
                added = relmse(ind, baseline["img"]) if "img" in baseline and "glossy" in label else None
                row = {"scene": name, "setting": label, "ms": 1e3 * sum(t.values()),
                       "shade_ms": 1e3 * t.get("shade", 0.0), "relmse_vs_cycles": relmse(ind, cyc),
                       "relmse_added": added, "rsm_faces": faces, "cycles_noise": noise}
                rows.append(row)
                print(f"| {name} | {label} | {row['ms']:.1f} | {row['shade_ms']:.1f} | {row['relmse_vs_cycles']:.4f} | "
                      f"{'–' if added is None else f'{added:.2e}'} | {faces} |", flush=True)
            for fit in (False, True):
                measure(f"RSM 64², fit {'on' if fit else 'off'}", rsm_resolution=64, vsgl_count=64, fit_rsm=fit)
            if not name.endswith("_point"):
                for q, (rsm, k) in QUALITY_PRESETS.items():
                    measure(f"quality {q.lower()}", rsm_resolution=rsm, vsgl_count=k)
                measure("K 128, exact glossy", vsgl_count=128)
                for r in (0.8, 0.6, 0.4):
                    measure(f"K 128, rough glossy shortcut from roughness {r}", vsgl_count=128, rough_cutoff=r * r)
            if not name.endswith("_point"):
                culling_rows(scene, name, args.frames, cull_rows)
            bpy.data.scenes.remove(scene)
    if rows:
        with open(os.path.join(args.out, "savings.json"), "w") as fh:
            json.dump(rows, fh, indent=1)
    with open(os.path.join(args.out, "culling.json"), "w") as fh:
        json.dump(cull_rows, fh, indent=1)


def shaded(row):
    """The share of pairs shaded; where culling would keep too many to pay (culling.WORTH_IT) the
    frame shades all, and the share it would have kept follows in brackets."""
    if row["kept"] >= 1.0 and row["would_keep"] < 1.0:
        return f"100 % ({100 * row['would_keep']:.1f} %)"
    return f"{100 * row['kept']:.1f} %"


CULL_SIZE = (480, 270)
CULL_TOLERANCES = (None, 0.01, 0.05, 0.2)


def culling_rows(scene, name, frames, out):
    """Tile culling at each ε against the unculled frame, K = 128: the default model on both
    backends (numpy: one timed frame, it is slow), the other models at the default ε on GLSL."""
    import bpy
    import numpy as np
    from run import frame_runner
    from vsgl_addon.core.metrics import relmse
    from vsgl_addon.core.shading import DEFAULT_MODEL, MODELS
    from vsgl_addon.frame import FrameSettings
    from vsgl_addon.scene.export import export_scene
    w, h = CULL_SIZE
    with bpy.context.temp_override(scene=scene, view_layer=scene.view_layers[0]):
        snap = export_scene(bpy.context.evaluated_depsgraph_get(), w, h)
    run, _ = frame_runner(snap)
    cases = [("glsl", DEFAULT_MODEL, CULL_TOLERANCES), ("numpy", DEFAULT_MODEL, CULL_TOLERANCES)]
    cases += [("glsl", m, (None, 0.01)) for m in MODELS if m != DEFAULT_MODEL]
    for backend, model, tolerances in cases:
        base = None
        for eps in tolerances:
            ind, t, stats = run(FrameSettings(backend=backend, model=model, vsgl_count=128, cull_tolerance=eps),
                                frames if backend == "glsl" else 1, with_stats=True)
            ind = np.asarray(ind, np.float64)[:, :3]
            if base is None:
                base = ind
            ref = stats.get("cull_reference")
            row = {"scene": name, "backend": backend, "model": model, "tolerance": eps,
                   "cull_ms": 1e3 * t.get("cull", 0.0), "shade_ms": 1e3 * t["shade"],
                   "kept": stats.get("kept_pairs", 1.0), "would_keep": stats.get("cull_would_keep", 1.0),
                   "relmse_added": relmse(ind, base),
                   "max_error_over_ref": float(np.abs(ind - base).max() / ref) if ref else 0.0}
            out.append(row)
            print(f"| {name} | {backend} | {model} | {'off' if eps is None else eps} | {row['cull_ms']:.0f} | "
                  f"{row['shade_ms']:.0f} | {row['cull_ms'] + row['shade_ms']:.0f} | {shaded(row)} | "
                  f"{row['relmse_added']:.1e} | {row['max_error_over_ref']:.4f} |", flush=True)


if __name__ == "__main__":
    print("| scene | setting | ms | shade ms | relMSE vs Cycles | relMSE added | RSM faces |\n|---|---|---|---|---|---|---|")
    print("(tile culling rows: | scene | backend | model | ε | cull ms | shade ms | total ms | pairs shaded | "
          "relMSE added | max error / L_ref |)")
    main()
