"""Area lights, emissive surfaces and the world as bounce sources against Cycles one bounce.

    python bench/area_lights.py [--quick] [--out docs]

Scenes (bench/area_scenes.py, bench/world_bounce.py), each rendered with Cycles one bounce (two
seeds; bench/material_response.cycles_components), the brute-force VPL sum over the same RSMs
(``indirect = REFERENCE``, ray-cast shadows, RSM 64², ``--brute-rsm``) and VSGL at the defaults:

* the new-user room under its spot, under a 1 m area light and under an emissive panel of the
  same radiance (diffuse and glossy);
* the Cornell box under a spot, an area light, its two-sided emissive quad and the quad made
  one-sided (Backfacing);
* the unoccluded wall-and-floor scene under every area shape, a spread, normalize off, the light
  facing away, and plain, Principled and textured emission;
* the near-field scene (a 2 m light 0.4 m over the floor) with 1 and 3 pieces per side;
* the world alone (constant and HDRI) over the exterior; the interior's sun-through-window.

Per row: each component's mean over Cycles' (``mean / Cycles``), the relMSE of the total
against Cycles (core.metrics.relmse) and Cycles' own noise floor (relMSE between its seeds / 4),
and the VSGL frame's seconds. Writes ``<out>/area_lights.{md,json,png}``.
"""
import argparse
import json
import math
import os
import platform
import sys
import tempfile
import time

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)
sys.path.insert(0, os.path.join(ROOT, "bench"))
os.environ.setdefault("BLENDER_USER_RESOURCES", tempfile.mkdtemp(prefix="vsgl_bench_user_"))

import bpy  # noqa: E402

import area_scenes  # noqa: E402
import material_response as mr  # noqa: E402
import world_bounce  # noqa: E402
from vsgl_addon.core.metrics import relmse  # noqa: E402

AWAY = (0.0, math.radians(90.0), 0.0)


def rows():
    """(group, label, builder, resolution, VSGL scene settings)."""
    r = []
    for src in ("spot", "area", "emissive"):
        r.append(("room", src, lambda w, h, s=src: area_scenes.room(w, h, s), (64, 36), {}))
    for src, kw in (("spot", {}), ("area", {}), ("emissive", {}), ("emissive one-sided", {"one_sided": True})):
        r.append(("cornell", src, lambda w, h, s=src.split()[0], k=kw: area_scenes.cornell(w, h, s, **k), (48, 48), {}))
    for label, src, kw in (("square", "area", {}), ("rectangle 1.2×0.5", "area", {"shape": "RECTANGLE", "size": 1.2, "size_y": 0.5}),
                           ("disk", "area", {"shape": "DISK"}), ("ellipse 1.2×0.5", "area", {"shape": "ELLIPSE", "size": 1.2, "size_y": 0.5}),
                           ("spread 69° (disk)", "area", {"shape": "DISK", "spread": 1.2}),
                           ("normalize off", "area", {"normalize": False, "energy": 100.0}),
                           ("facing away", "area", {"rotation": AWAY}), ("emission", "emissive", {}),
                           ("Principled emission", "principled", {}), ("textured emission", "textured", {})):
        r.append(("wall + floor", label, lambda w, h, s=src, k=kw: area_scenes.wall_floor(w, h, s, **k), (48, 27), {}))
    for k in (1, 3):
        r.append(("near field", f"{k}×{k} piece{'s' if k > 1 else ''}", lambda w, h: area_scenes.near_field(w, h),
                  (48, 27), {"emitter_pieces": k}))
    r.append(("world", "sky alone, constant", lambda w, h: exterior(w, h), (64, 36), {}))
    r.append(("world", "sky alone, HDRI", lambda w, h: exterior(w, h, hdri=True), (64, 36), {}))
    r.append(("world", "exterior sun + sky", lambda w, h: exterior(w, h, which="a"), (64, 36), {}))
    r.append(("world", "exterior sun + sky, world off", lambda w, h: exterior(w, h, which="a"), (64, 36),
              {"world_bounce": False}))
    r.append(("world", "interior sun only (window)", lambda w, h: interior(w, h), (64, 36), {"world_bounce": False}))
    return r


def exterior(w, h, which="c", hdri=False):
    scene, sun, sky, bg = world_bounce.build("exterior", w, h)
    world_bounce.configure(scene, sun, sky, bg, which)
    if hdri:
        sys.path.insert(0, os.path.join(ROOT, "tests", "blender"))
        from test_area_lights import hdri as make_hdri
        make_hdri(scene, bg)
    return scene


def interior(w, h):
    scene, sun, sky, bg = world_bounce.build("interior", w, h)
    world_bounce.configure(scene, sun, sky, bg, "b")
    return scene


def run_row(row, tmp, spp, brute_rsm):
    group, label, build, (w, h), settings = row
    bpy.ops.wm.read_homefile(use_empty=True)
    scene = build(w, h)
    if bpy.context.window is not None:
        bpy.context.window.scene = scene
    halves, _ = mr.cycles_components(scene, tmp, spp)
    ref = {k: 0.5 * (halves[k][0] + halves[k][1]) for k in mr.COMPONENTS}
    total = ref["diffuse"] + ref["glossy"]
    noise = relmse(halves["diffuse"][0] + halves["glossy"][0], halves["diffuse"][1] + halves["glossy"][1]) / 4
    out = {"group": group, "label": label, "size": [w, h], "settings": settings,
           "cycles": {k: float(ref[k].mean()) for k in mr.COMPONENTS}, "cycles_noise": float(noise)}
    for k, v in settings.items():
        setattr(scene.vsgl, k, v)
    for method, ind, rsm in (("brute", "REFERENCE", brute_rsm), ("vsgl", "VSGL", None)):
        t = time.perf_counter()
        img, secs, backend, timings = mr.vsgl_components(scene, tmp, ind, rsm)
        inner = interior_pixels(os.path.join(tmp, f"vsgl_{ind.lower()}.exr"), w, h)
        x = img["diffuse"] + img["glossy"]
        out[method] = {"ratio": {k: (float(img[k].mean() / ref[k].mean()) if ref[k].mean() > 0 else None)
                                 for k in mr.COMPONENTS},
                       "relmse": float(relmse(x, total)), "relmse_interior": float(relmse(x[inner], total[inner])),
                       "seconds": secs, "backend": backend, "timings": timings}
        print(f"{group:>13} | {label:<28} | {method:<5} "
              + " ".join(f"{k} {out[method]['ratio'][k]:.3f}" if out[method]["ratio"][k] is not None else f"{k} —"
                         for k in mr.COMPONENTS)
              + f" relMSE {out[method]['relmse']:.4f} (Cycles noise {noise:.4f}) {time.perf_counter() - t:.1f} s",
              flush=True)
    bpy.data.scenes.remove(scene)
    return out


def interior_pixels(path, w, h):
    """Pixels away from silhouettes: covered, with all 8 neighbours covered and within 10 % of its
    depth. Cycles averages a pixel's area, the raster samples its centre: at a silhouette the two
    see different surfaces (the relMSE's largest terms on scenes whose bright surfaces have edges
    against black)."""
    from run import read_exr_layer
    z = read_exr_layer(path, "Depth", ("Z",))[:, 0].reshape(h, w)
    cov = z < 1e9
    ok = cov.copy()
    pad = np.pad(z, 1, constant_values=1e10)
    for dy in (-1, 0, 1):
        for dx in (-1, 0, 1):
            nb = pad[1 + dy:1 + dy + h, 1 + dx:1 + dx + w]
            ok &= (nb < 1e9) & (np.abs(nb - z) <= 0.1 * np.abs(z))
    return ok.reshape(-1)


def fmt(x):
    return "—" if x is None else f"{x:.3f}"


def markdown(res):
    lines = [f"# Area lights, emissive surfaces and the world: against Cycles one bounce", "",
             f"Command: `{res['command']}` — {res['machine']}; {res['date']}; {res['seconds']:.0f} s in all.",
             f"Cycles CPU one bounce, 2 seeds × {res['spp']} spp; brute force = the VPL sum over the same RSMs "
             f"(RSM {res['brute_rsm']}², ray-cast shadows); VSGL at the defaults (RSM 128², 64 VSGLs per face, "
             f"backend {res['rows'][0]['vsgl']['backend']}). Ratios are image means over Cycles'; relMSE of "
             "diffuse + glossy against Cycles (ε = 1e-2), Cycles' own noise floor beside it.", "",
             "relMSE away from silhouettes: over the pixels whose 3×3 neighbourhood is covered and "
             "within 10 % of their depth (Cycles averages each pixel's area, the raster samples its "
             "centre; on scenes whose bright surfaces have edges against black those edge pixels "
             "hold most of the error).", "",
             "| scene | source | brute diffuse | brute glossy | VSGL diffuse | VSGL glossy | relMSE brute | relMSE VSGL | … away from silhouettes: brute, VSGL | Cycles noise | VSGL s |",
             "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for r in res["rows"]:
        b, v = r["brute"], r["vsgl"]
        lines.append(f"| {r['group']} | {r['label']} | {fmt(b['ratio']['diffuse'])} | {fmt(b['ratio']['glossy'])} | "
                     f"{fmt(v['ratio']['diffuse'])} | {fmt(v['ratio']['glossy'])} | {b['relmse']:.4f} | "
                     f"{v['relmse']:.4f} | {b['relmse_interior']:.4f}, {v['relmse_interior']:.4f} | "
                     f"{r['cycles_noise']:.4f} | {v['seconds']:.2f} |")
    return "\n".join(lines) + "\n"


def plot(res, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    rs = res["rows"]
    labels = [f"{r['group']}: {r['label']}" for r in rs]
    y = np.arange(len(rs))
    fig, ax = plt.subplots(figsize=(8, 0.32 * len(rs) + 1.2))
    for off, method, color in ((-0.18, "brute", "#888888"), (0.18, "vsgl", "#d95f02")):
        d = [r[method]["ratio"]["diffuse"] or 0.0 for r in rs]
        ax.barh(y + off, d, height=0.34, color=color, label=f"{'brute force' if method == 'brute' else 'VSGL'} (diffuse)")
    ax.axvline(1.0, color="k", lw=0.8)
    for x in (0.9, 1.1):
        ax.axvline(x, color="k", lw=0.5, ls=":")
    ax.set_yticks(y, labels, fontsize=7)
    ax.invert_yaxis()
    ax.set_xlim(0.0, 2.0)
    ax.set_xlabel("diffuse indirect mean / Cycles one bounce (dotted: ±10 %)")
    ax.legend(fontsize=7, loc="lower right")
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer Cycles samples")
    ap.add_argument("--out", default=os.path.join(ROOT, "docs"))
    ap.add_argument("--brute-rsm", type=int, default=64, help="the brute force's RSM side (its cost grows with its square)")
    args = ap.parse_args()
    spp = 64 if args.quick else 256
    t0 = time.perf_counter()
    tmp = tempfile.mkdtemp(prefix="vsgl_area_")
    what = mr.install_vsgl(tmp)
    res = {"command": "python bench/area_lights.py" + (" --quick" if args.quick else "")
           + (f" --brute-rsm {args.brute_rsm}" if args.brute_rsm != 64 else ""), "built": what,
           "machine": f"{os.cpu_count()} cores {platform.machine()}, Python {platform.python_version()}, "
                      f"bpy {bpy.app.version_string}", "date": time.strftime("%Y-%m-%d %H:%M"),
           "spp": spp, "brute_rsm": args.brute_rsm, "rows": []}
    for row in rows():
        res["rows"].append(run_row(row, tmp, spp, args.brute_rsm))
    res["seconds"] = time.perf_counter() - t0
    os.makedirs(args.out, exist_ok=True)
    with open(os.path.join(args.out, "area_lights.json"), "w") as f:
        json.dump(res, f, indent=1)
    with open(os.path.join(args.out, "area_lights.md"), "w") as f:
        f.write(markdown(res))
    plot(res, os.path.join(args.out, "area_lights.png"))
    print(markdown(res))


if __name__ == "__main__":
    main()
