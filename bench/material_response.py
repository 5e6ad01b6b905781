"""Material response: VSGL and the brute-force VPL sum against Cycles one bounce, per Principled
BSDF setting, on a lit wall + floor with no occlusion (bench/material_scene.py).

    python bench/material_response.py [--quick] [--out DIR] [--variants floor wall]

Sweep (variant ``floor``: the floor's Principled BSDF, base colour (0.8, 0.6, 0.3)):
metallic {0, 1} × roughness {0.05, 0.2, 0.5, 1} × IOR {1.3, 1.5, 2.0} × camera elevation
{10°, 30°, 60°}; metallic 1 renders IOR 1.5 only (Principled's metallic lobe ignores IOR): 48
cells. Variant ``wall``: the wall takes the swept material instead and the floor is diffuse
white — the swept BSDF is the sender's — a smaller sweep (metallic × roughness, IOR 1.5,
elevation 30°: 8 cells). ``--variants floor`` drops it. ``--quick``: 4 representative cells
(3 floor, 1 wall).

Per cell, three renders of the same Blender scene:

* Cycles one bounce (bench/run.py's settings: max bounces 1, clamps 0, filter glossy 0, no
  denoising, no adaptive sampling), two seeds × ``--samples``; diffuse = Diffuse Indirect ×
  Diffuse Color, glossy = Glossy Indirect × Glossy Color;
* VSGL through the installed extension (engine ``VSGL``; the zip is built from this working tree,
  or with ``--source REV`` from git revision REV exported by ``git archive``, read-only),
  default ``scene.vsgl`` settings, Direct Light ``NONE``; passes VSGL Diffuse / VSGL Glossy;
* the brute-force VPL sum (``scene.vsgl.indirect = "REFERENCE"``) on an RSM of ``--brute-rsm``²
  (default 64², everything else default), and again on half that RSM size: where the two means
  differ by more than 2 % the brute force is not converged in RSM size (sharp lobes) and its
  ratio is left out of the judged summary.

Per component: image mean (over pixels and RGB) of each, the ratio of the means to Cycles, relMSE
against Cycles (core.metrics.relmse, ε = 1e-2), Cycles' own noise — the relative standard error
of its mean (from the per-pixel difference of the two seeds, whose mean is reported) and its noise
relMSE (relMSE(seed 1, seed 2)/4) — and whether a ±5 % judgement is possible there (relative
standard error ≤ ``--judge-rse``, default 1 %, i.e. 3σ ≤ 3 %).

Writes ``<out>/material_response[_quick].json`` (everything), ``.md`` (one row per cell, the
summary, the command) and ``.png`` (ratio to Cycles per cell with ±5 % / ±10 % bands); ``--out``
defaults to docs/. ``--report-only docs/material_response.json`` rewrites the .md and .png from a
JSON without rendering. Runtime on 2 cores at the defaults (64×36, Cycles 2 × 256 spp, 56 cells):
about 4 min; ``--quick`` about 25 s.
"""
import argparse
import contextlib
import io
import json
import math
import os
import platform
import re
import subprocess
import sys
import tempfile
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
sys.path.insert(0, ROOT)
sys.path.insert(0, HERE)
sys.path.insert(0, os.path.join(ROOT, "tools"))

METALLIC = (0.0, 1.0)
ROUGHNESS = (0.05, 0.2, 0.5, 1.0)
IOR = (1.3, 1.5, 2.0)
ELEVATION = (10.0, 30.0, 60.0)
METAL_IOR = 1.5                       # the one IOR rendered for metallic 1
QUICK = ((0.0, 0.2, 1.5, 30.0), (0.0, 1.0, 1.5, 60.0), (1.0, 0.05, METAL_IOR, 10.0), (1.0, 0.5, METAL_IOR, 30.0))
RSM_TOLERANCE = 0.02                  # brute force "converged in RSM size" if half the RSM changes it less
COMPONENTS = ("diffuse", "glossy")
VSGL_PASSES = {"diffuse": "VSGL Diffuse", "glossy": "VSGL Glossy"}


def cells(quick, variants):
    if quick:     # 4 cells: three floor cells and, with the wall variant, one wall cell
        grid = [("floor", *c) for c in QUICK]
        if "wall" in variants:
            grid[-1] = ("wall", 1.0, 0.5, METAL_IOR, 30.0)
        grid = [g for g in grid if g[0] in variants]
    else:
        grid = []
        for variant in variants:
            if variant == "floor":
                grid += [(variant, m, r, i, e) for m in METALLIC for r in ROUGHNESS
                         for i in (IOR if m == 0.0 else (METAL_IOR,)) for e in ELEVATION]
            else:
                grid += [(variant, m, r, 1.5, 30.0) for m in METALLIC for r in ROUGHNESS]
    return [dict(variant=v, metallic=m, roughness=r, ior=i, elevation=e) for v, m, r, i, e in grid]


def label(c):
    ior = f"ior {c['ior']:g}" if c["metallic"] == 0.0 else "ior –"
    v = "" if c["variant"] == "floor" else "wall: "
    return f"{v}m{c['metallic']:g} r{c['roughness']:g} {ior} e{c['elevation']:g}°"


# ---------------------------------------------------------------------------------------------
# rendering

def build_scene(metallic, roughness, ior, elevation_deg, width, height, variant="floor", name=None):
    """bench/material_scene.build_scene (imported on call, so that running this script can set
    BLENDER_USER_RESOURCES before bpy loads). A test can compare a cell against Cycles with
    :func:`cycles_components` and :func:`vsgl_components` once the extension is installed."""
    from material_scene import build_scene as build
    return build(metallic, roughness, ior, elevation_deg, width, height, variant=variant, name=name)


def extension_source(source, tmp):
    """(source folder, description) of the extension to build: the working tree, or the files of
    git revision ``source`` exported with ``git archive`` (read-only: no checkout, the repository's
    state is untouched) — so the benchmark can price committed code while the tree is being edited."""
    head = subprocess.run(["git", "-C", ROOT, "rev-parse", "HEAD"], capture_output=True, text=True).stdout.strip()
    if source == "worktree":
        dirty = subprocess.run(["git", "-C", ROOT, "status", "--porcelain", "--", "vsgl_addon", "__init__.py",
                                "blender_manifest.toml"], capture_output=True, text=True).stdout.strip()
        return ROOT, f"working tree at {head[:10]}" + (" with uncommitted changes to vsgl_addon" if dirty else "")
    rev = subprocess.run(["git", "-C", ROOT, "rev-parse", source], capture_output=True, text=True,
                         check=True).stdout.strip()
    dest = os.path.join(tmp, "source")
    os.makedirs(dest)
    archive = subprocess.run(["git", "-C", ROOT, "archive", rev], capture_output=True, check=True).stdout
    subprocess.run(["tar", "-x", "-C", dest], input=archive, check=True)
    if os.path.isdir(os.path.join(ROOT, "wheels")):          # the bundled wheels are not in git
        import shutil
        shutil.copytree(os.path.join(ROOT, "wheels"), os.path.join(dest, "wheels"))
    return dest, f"git revision {rev[:10]} ({source})"


def install_vsgl(tmp, source="worktree"):
    """Build the extension zip from ``source`` (bench.extension_source) and install it (as
    tests/blender do); returns the description of what was built."""
    import vsgl_render
    src, what = extension_source(source, tmp)
    res = subprocess.run([sys.executable, os.path.join(src, "tools", "build_extension.py"), "--output",
                          os.path.join(tmp, "dist")], check=True, capture_output=True, text=True)
    vsgl_render.install_extension(res.stdout.strip().splitlines()[-1])
    return what


def render_exr(scene, path):
    """Render ``scene`` to a multilayer EXR (bench/run.render_to_exr); (seconds, captured stdout)."""
    from run import render_to_exr
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        secs = render_to_exr(scene, path)
    return secs, buf.getvalue()


def layer(path, name):
    from run import read_exr_layer
    return read_exr_layer(path, name)


def cycles_components(scene, tmp, samples):
    """{component: [seed-1 image, seed-2 image]} of Cycles one bounce, and seconds."""
    from run import cycles_one_bounce
    c = cycles_one_bounce(scene, samples)
    halves, secs = {k: [] for k in COMPONENTS}, 0.0
    for seed in (1, 2):
        c.seed = seed
        path = os.path.join(tmp, f"cycles{seed}.exr")
        secs += render_exr(scene, path)[0]
        halves["diffuse"].append(layer(path, "Diffuse Indirect") * layer(path, "Diffuse Color"))
        halves["glossy"].append(layer(path, "Glossy Indirect") * layer(path, "Glossy Color"))
    return halves, secs


def vsgl_components(scene, tmp, indirect, rsm=None):
    """({component: image}, seconds, backend, engine timings line) of one VSGL render with the
    default scene settings except ``indirect`` (and ``rsm_resolution`` when given)."""
    scene.render.engine = "VSGL"
    s = scene.vsgl
    s.direct_source = "NONE"
    s.indirect = indirect
    if rsm is not None:
        s.rsm_resolution = rsm
    path = os.path.join(tmp, f"vsgl_{indirect.lower()}.exr")
    secs, log = render_exr(scene, path)
    m = re.search(r"VSGL timings \((\w+)\): ([^\n]*)", log)
    if "VSGL render failed" in log or m is None:
        raise RuntimeError(f"VSGL render ({indirect}) failed:\n{log}")
    s.property_unset("indirect")
    s.property_unset("rsm_resolution")
    return {k: layer(path, VSGL_PASSES[k]) for k in COMPONENTS}, secs, m.group(1), m.group(2)


def default_vsgl_settings(scene):
    s = scene.vsgl
    return {p.identifier: getattr(s, p.identifier) for p in s.bl_rna.properties
            if p.identifier not in ("rna_type", "name")}


# ---------------------------------------------------------------------------------------------
# metrics

def image_mean(img):
    return float(np.mean(img))


def cycles_noise(h1, h2):
    """(mean, relative standard error of the mean of the two-seed average, noise relMSE, half-mean
    disagreement). The standard error comes from the per-pixel seed difference d (pixels are
    independent; RGB of one pixel are not, so d is averaged over RGB first):
    SE² = Σ d²/(4 N²) for the average of two seeds."""
    from vsgl_addon.core.metrics import relmse
    avg = 0.5 * (h1 + h2)
    mean = image_mean(avg)
    d = (h1 - h2).mean(axis=1)
    se = math.sqrt(float(np.sum(d * d))) / (2.0 * d.size)
    rse = se / mean if mean > 0 else float("nan")
    m1, m2 = image_mean(h1), image_mean(h2)
    half = abs(m1 - m2) / (m1 + m2) if m1 + m2 > 0 else float("nan")
    return mean, rse, relmse(h1, h2) / 4.0, half


def compare(img, ref, ref_mean):
    from vsgl_addon.core.metrics import relmse
    mean = image_mean(img)
    return {"mean": mean, "ratio": mean / ref_mean if ref_mean > 0 else float("nan"),
            "relmse": relmse(img, ref), "mean_rgb": [float(x) for x in img.mean(axis=0)]}


def run_cell(cell, args, tmp):
    import bpy
    w, h = args.width, args.height
    scene = build_scene(cell["metallic"], cell["roughness"], cell["ior"], cell["elevation"], w, h,
                        variant=cell["variant"])
    if bpy.context.window is not None:
        bpy.context.window.scene = scene
    row = dict(cell, label=label(cell), cycles={}, brute_force={}, vsgl={}, seconds={})
    halves, row["seconds"]["cycles"] = cycles_components(scene, tmp, args.samples)
    refs = {}
    for k in COMPONENTS:
        h1, h2 = halves[k]
        mean, rse, noise, half = cycles_noise(h1, h2)
        refs[k] = (0.5 * (h1 + h2), mean)
        row["cycles"][k] = {"mean": mean, "rse": rse, "noise_relmse": noise, "half_disagreement": half,
                            "mean_rgb": [float(x) for x in (0.5 * (h1 + h2)).mean(axis=0)],
                            "judgeable": bool(mean > 0 and rse <= args.judge_rse)}
    for key, indirect, rsm in (("brute_force", "REFERENCE", args.brute_rsm), ("vsgl", "VSGL", None)):
        imgs, secs, backend, timings = vsgl_components(scene, tmp, indirect, rsm)
        row["seconds"][key] = secs
        row[f"{key}_backend"], row[f"{key}_timings"] = backend, timings
        for k in COMPONENTS:
            row[key][k] = compare(imgs[k], *refs[k])
    half = max(8, args.brute_rsm // 2)
    imgs, secs, _, _ = vsgl_components(scene, tmp, "REFERENCE", half)
    row["seconds"]["brute_force_half_rsm"] = secs
    row["brute_force_half_rsm"] = {"rsm": half}
    for k in COMPONENTS:
        m_half, m_full = image_mean(imgs[k]), row["brute_force"][k]["mean"]
        dev = m_half / m_full - 1.0 if m_full > 0 else float("nan")
        row["brute_force_half_rsm"][k] = {"mean": m_half, "change": dev}
        row["brute_force"][k]["rsm_converged"] = bool(not math.isfinite(dev) or abs(dev) <= RSM_TOLERANCE)
    settings = default_vsgl_settings(scene)
    bpy.data.scenes.remove(scene)
    return row, settings


# ---------------------------------------------------------------------------------------------
# report

def fmt(x, spec=".3f"):
    return "–" if x is None or (isinstance(x, float) and not math.isfinite(x)) else format(x, spec)


def worst(rows, method, comp, judged=True):
    """(|ratio − 1|, ratio, label) of the worst cell, over the judgeable cells if ``judged``."""
    best = None
    for r in rows:
        cyc = r["cycles"][comp]
        ratio = r[method][comp]["ratio"]
        if not math.isfinite(ratio) or (judged and not cyc["judgeable"]):
            continue
        if judged and method == "brute_force" and not r[method][comp].get("rsm_converged", True):
            continue
        e = abs(ratio - 1.0)
        if best is None or e > best[0]:
            best = (e, ratio, r["label"])
    return best


def subsets(rows):
    """(name, rows) of the summary's groups: all cells, then floor dielectric, floor metal, wall."""
    groups = [("all cells", rows),
              ("floor, metallic 0", [r for r in rows if r["variant"] == "floor" and r["metallic"] == 0.0]),
              ("floor, metallic 1", [r for r in rows if r["variant"] == "floor" and r["metallic"] == 1.0]),
              ("wall variant", [r for r in rows if r["variant"] == "wall"])]
    return [(n, g) for n, g in groups if g]


def judged_devs(rows, method, comp):
    return [abs(r[method][comp]["ratio"] - 1.0) for r in rows
            if math.isfinite(r[method][comp]["ratio"]) and r["cycles"][comp]["judgeable"]
            and r[method][comp].get("rsm_converged", True)]


def summary(rows):
    out = {}
    for method in ("brute_force", "vsgl"):
        for comp in COMPONENTS:
            for judged in (True, False):
                wst = worst(rows, method, comp, judged)
                n = sum(1 for r in rows if math.isfinite(r[method][comp]["ratio"])
                        and (not judged or (r["cycles"][comp]["judgeable"]
                                            and r[method][comp].get("rsm_converged", True))))
                out[f"{method}_{comp}_{'judged' if judged else 'all'}"] = {
                    "cells": n, "worst_abs_dev": wst[0] if wst else None,
                    "worst_ratio": wst[1] if wst else None, "worst_cell": wst[2] if wst else None}
            groups = {}
            for name, g in subsets(rows):
                d = judged_devs(g, method, comp)
                wst = worst(g, method, comp, True)
                groups[name] = {"cells": len(d), "within_5pct": sum(x <= 0.05 for x in d),
                                "within_10pct": sum(x <= 0.10 for x in d),
                                "median_abs_dev": float(np.median(d)) if d else None,
                                "worst_abs_dev": wst[0] if wst else None,
                                "worst_ratio": wst[1] if wst else None, "worst_cell": wst[2] if wst else None}
            out[f"{method}_{comp}_groups"] = groups
    return out


def markdown(res):
    a = res["args"]
    rows = res["rows"]
    s = res["summary"]
    L = [f"# Material response: VSGL and brute-force VPLs against Cycles one bounce", "",
         f"Made by `{res['command']}` in {res['seconds']:.0f} s on {res['machine']} ({res['date']}).", "",
         "Scene (bench/material_scene.py): a 4 × 4 m floor and a 4 × 2.5 m back wall, a point spot whose "
         "whole cone lands on the wall, world black, nothing else — the floor is lit only by the wall's bounce "
         "and nothing is occluded. Variant *floor*: the floor's Principled BSDF is swept (base colour "
         f"{tuple(res['scene']['floor_base'])}, Specular IOR Level 0.5, multiscatter GGX, Blender's defaults "
         f"otherwise), the wall is diffuse {tuple(res['scene']['wall_base'])} (roughness 1, Specular IOR Level 0). "
         "Metallic 1 is rendered at IOR 1.5 only: Principled's metallic lobe does not depend on IOR. "
         + ("Variant *wall*: the wall takes the swept material and the floor is the diffuse white. "
            if "wall" in a["variants"] else ""),
         "",
         f"{a['width']}×{a['height']} px. Cycles: one bounce (max bounces 1, clamps 0, filter glossy 0, no "
         f"denoising, no adaptive sampling), 2 seeds × {a['samples']} spp; diffuse = Diffuse Indirect × Diffuse "
         "Color, glossy = Glossy Indirect × Glossy Color. VSGL: the engine of the extension built from the working "
         f"tree or a git revision (here: {res['extension']}), default `scene.vsgl` settings ({res['vsgl_settings_text']}), backend {res['vsgl_backend']}; "
         f"passes VSGL Diffuse / VSGL Glossy. Brute force: `scene.vsgl.indirect = \"REFERENCE\"` (every RSM "
         f"texel a VPL, numpy) on a {a['brute_rsm']}² RSM, the other settings default.", "",
         "Means are image means over pixels and RGB; *ratio* = mean / Cycles mean; relMSE against Cycles "
         "(ε = 1e-2, top 0.01 % dropped). Cycles noise: *rse* = relative standard error of its mean (per-pixel "
         "seed difference), *noise* = its relMSE noise floor (relMSE(seed 1, seed 2)/4). A ratio can be judged "
         f"to ±5 % where rse ≤ {100 * a['judge_rse']:g} % (3σ ≤ {300 * a['judge_rse']:g} %); cells over it are "
         "marked *, components with zero Cycles energy –. † : the brute force changes by more than "
         f"{100 * RSM_TOLERANCE:g} % on half the RSM size (last column), i.e. it is not converged in RSM size; "
         "such cells are left out of its judged worst case.", ""]
    L += ["**Summary** (worst |ratio − 1| over the judgeable cells — Cycles rse within the limit and, for the brute "
          "force, converged in RSM size; in brackets over all cells with energy):", ""]
    for method, name in (("brute_force", f"brute force (RSM {a['brute_rsm']}²)"), ("vsgl", "VSGL (defaults)")):
        parts = []
        for comp in COMPONENTS:
            j, al = s[f"{method}_{comp}_judged"], s[f"{method}_{comp}_all"]
            if j["worst_abs_dev"] is None:
                parts.append(f"{comp}: no judgeable cell")
                continue
            parts.append(f"{comp} {100 * j['worst_abs_dev']:.1f} % (ratio {j['worst_ratio']:.3f} at "
                         f"{j['worst_cell']}, {j['cells']} cells) [all: {100 * al['worst_abs_dev']:.1f} %, "
                         f"{al['worst_cell']}]")
        L.append(f"- {name}: " + "; ".join(parts))
    L += ["", "Judged cells by group (Cycles rse within the limit; brute force also converged in RSM size):", "",
          "| method | component | group | judged cells | within ±5 % | within ±10 % | median \\|ratio − 1\\| "
          "| worst ratio (cell) |", "|---|---|---|---|---|---|---|---|"]
    for method, name in (("brute_force", "brute force"), ("vsgl", "VSGL")):
        for comp in COMPONENTS:
            for group, g in s[f"{method}_{comp}_groups"].items():
                if not g["cells"]:
                    continue
                L.append(f"| {name} | {comp} | {group} | {g['cells']} | {g['within_5pct']} | {g['within_10pct']} | "
                         f"{100 * g['median_abs_dev']:.1f} % | {g['worst_ratio']:.3f} ({g['worst_cell']}) |")
    L += ["", "| cell | Cycles diffuse (rse, noise) | Cycles glossy (rse, noise) | BF diffuse ratio | BF glossy ratio "
          "| VSGL diffuse ratio | VSGL glossy ratio | relMSE BF diff / gloss | relMSE VSGL diff / gloss "
          f"| BF {res['args']['brute_rsm'] // 2}² vs {res['args']['brute_rsm']}² diff / gloss |",
          "|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        cells_ = [r["label"]]
        for comp in COMPONENTS:
            c = r["cycles"][comp]
            if c["mean"] <= 0:
                cells_.append("0")
            else:
                cells_.append(f"{c['mean']:.4g} ({100 * c['rse']:.2f} %, {c['noise_relmse']:.1e})"
                              + ("" if c["judgeable"] else " *"))
        for method in ("brute_force", "vsgl"):
            for comp in COMPONENTS:
                x = r[method][comp]
                mark = "" if r["cycles"][comp]["judgeable"] or not math.isfinite(x["ratio"]) else " *"
                if method == "brute_force" and not x["rsm_converged"]:
                    mark += " †"
                cells_.append(fmt(x["ratio"]) + mark)
        for method in ("brute_force", "vsgl"):
            cells_.append(f"{r[method]['diffuse']['relmse']:.1e} / {r[method]['glossy']['relmse']:.1e}")
        hr = r["brute_force_half_rsm"]
        cells_.append(" / ".join("–" if not math.isfinite(hr[k]["change"]) else f"{100 * hr[k]['change']:+.1f} %"
                                 for k in COMPONENTS))
        L.append("| " + " | ".join(cells_) + " |")
    t = res["timing"]
    L += ["", f"Render seconds per cell (median): Cycles {t['cycles']:.1f} (both seeds), brute force "
          f"{t['brute_force']:.1f} (half RSM {t['brute_force_half_rsm']:.1f}), VSGL {t['vsgl']:.2f}. Plot: {os.path.basename(res['png'])}; every number: "
          f"{os.path.basename(res['json'])}.", ""]
    return "\n".join(L)


def plot(res, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import matplotlib.ticker  # noqa: F401
    rows = res["rows"]
    x = np.arange(len(rows))
    fig, axes = plt.subplots(2, 1, figsize=(max(8.0, 0.28 * len(rows) + 3.0), 8.0), sharex=True)
    for ax, comp in zip(axes, COMPONENTS):
        ax.axhspan(0.9, 1.1, color="0.92", lw=0)
        ax.axhspan(0.95, 1.05, color="0.82", lw=0)
        ax.axhline(1.0, color="k", lw=0.6)
        for method, col, mk, dx in (("brute_force", "C0", "o", -0.15), ("vsgl", "C3", "s", 0.15)):
            ratio = np.array([r[method][comp]["ratio"] for r in rows])
            ok = np.array([r["cycles"][comp]["judgeable"] for r in rows])
            conv = np.array([r[method][comp].get("rsm_converged", True) for r in rows])
            rse = np.array([r["cycles"][comp]["rse"] if r["cycles"][comp]["mean"] > 0 else np.nan for r in rows])
            fin = np.isfinite(ratio)
            name = f"brute force (RSM {res['args']['brute_rsm']}²)" if method == "brute_force" else "VSGL defaults"
            for sel, style, tag in ((fin & ok & conv, dict(fmt=mk), ""),
                                    (fin & ~ok & conv, dict(fmt=mk, mfc="none"), ": Cycles too noisy to judge ±5 %"),
                                    (fin & ~conv, dict(fmt="x"), ": not converged in RSM size")):
                if np.any(sel):
                    ax.errorbar(x[sel] + dx, ratio[sel], yerr=2 * rse[sel] * ratio[sel], color=col, ms=4, lw=0.7,
                                capsize=1.5, label=name + tag, **style)
        ax.set_yscale("log")
        ax.yaxis.set_major_locator(matplotlib.ticker.FixedLocator(
            [0.05, 0.1, 0.2, 0.3, 0.5, 0.8, 1.0, 1.25, 1.5, 2.0, 3.0]))
        ax.yaxis.set_major_formatter(matplotlib.ticker.FormatStrFormatter("%g"))
        ax.yaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
        vals = [r[m][comp]["ratio"] for r in rows for m in ("brute_force", "vsgl")]
        vals = [v for v in vals if math.isfinite(v) and v > 0]
        if vals:
            lo, hi = min(min(vals), 0.85), max(max(vals), 1.15)
            ax.set_ylim(lo / 1.1, hi * 1.1)
        ax.set_ylabel(f"{comp}: mean / Cycles mean")
        ax.grid(True, axis="x", lw=0.3, color="0.85")
        ax.legend(fontsize=7, loc="best")
        ax.set_title(f"{comp} (bands ±5 %, ±10 %; error bars: ±2σ of Cycles' mean)", fontsize=9)
    axes[-1].set_xticks(x)
    axes[-1].set_xticklabels([r["label"] for r in rows], rotation=90, fontsize=6.5)
    fig.suptitle(f"Material response vs Cycles one bounce ({res['args']['width']}×{res['args']['height']}, "
                 f"Cycles 2×{res['args']['samples']} spp; VSGL: {res['extension']})\n{res['command']}", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="4 representative cells (≤ 2 min)")
    ap.add_argument("--out", default=os.path.join(ROOT, "docs"))
    ap.add_argument("--variants", nargs="+", default=["floor", "wall"], choices=("floor", "wall"))
    ap.add_argument("--width", type=int, default=64)
    ap.add_argument("--height", type=int, default=36)
    ap.add_argument("--samples", type=int, default=256, help="Cycles samples per seed (2 seeds)")
    ap.add_argument("--brute-rsm", type=int, default=64, help="RSM resolution of the brute-force VPL sum")
    ap.add_argument("--source", default="worktree",
                    help="extension to benchmark: 'worktree' (default) or a git revision, e.g. HEAD (exported "
                         "with git archive; the repository is not touched)")
    ap.add_argument("--judge-rse", type=float, default=0.01,
                    help="largest relative standard error of Cycles' mean at which ±5 %% is judged")
    ap.add_argument("--report-only", metavar="JSON",
                    help="rewrite the .md and .png next to JSON from its numbers (no rendering; the "
                         "command stated stays the one that rendered them)")
    args = ap.parse_args()
    if args.report_only:
        with open(args.report_only) as fh:
            res = json.load(fh)
        res["summary"] = summary(res["rows"])
        stem = os.path.splitext(os.path.abspath(args.report_only))[0]
        res.update(json=stem + ".json", md=stem + ".md", png=stem + ".png")
        write_report(res)
        return
    argv = [a for a in sys.argv[1:]]
    command = "python bench/material_response.py" + ("" if not argv else " " + " ".join(argv))
    os.environ.setdefault("BLENDER_USER_RESOURCES", tempfile.mkdtemp(prefix="vsgl_material_user_"))
    import bpy
    import material_scene
    os.makedirs(args.out, exist_ok=True)
    stem = os.path.join(args.out, "material_response" + ("_quick" if args.quick else ""))
    t0 = time.perf_counter()
    rows, settings = [], None
    with tempfile.TemporaryDirectory() as tmp:
        built = install_vsgl(tmp, args.source)
        print(f"VSGL extension built from the {built}", flush=True)
        todo = cells(args.quick, args.variants)
        for i, cell in enumerate(todo):
            row, settings = run_cell(cell, args, tmp)
            rows.append(row)
            c, b, v = row["cycles"], row["brute_force"], row["vsgl"]
            print(f"[{i + 1}/{len(todo)}] {row['label']:28s} Cycles d {c['diffuse']['mean']:.4g} "
                  f"(rse {100 * c['diffuse']['rse']:.2f} %) g {c['glossy']['mean']:.4g} "
                  f"(rse {100 * c['glossy']['rse']:.2f} %) | BF d {fmt(b['diffuse']['ratio'])} g "
                  f"{fmt(b['glossy']['ratio'])} | VSGL d {fmt(v['diffuse']['ratio'])} g {fmt(v['glossy']['ratio'])}"
                  f" | {sum(row['seconds'].values()):.1f} s", flush=True)
    seconds = time.perf_counter() - t0
    import gpu  # noqa: F401
    keys = ("quality", "rsm_resolution", "clustering", "vsgl_count", "model", "precision", "backend", "fit_rsm",
            "rough_shortcut", "tile_culling", "cull_tolerance")
    res = {"command": command, "seconds": seconds, "extension": built, "date": time.strftime("%Y-%m-%d %H:%M"),
           "machine": f"{os.cpu_count()} cores {platform.machine()}, Python {platform.python_version()}, "
                      f"bpy {bpy.app.version_string}, numpy {np.__version__}",
           "args": vars(args), "vsgl_default_settings": settings,
           "vsgl_settings_text": ", ".join(f"{k} {round(settings[k], 6) if isinstance(settings[k], float) else settings[k]}"
                                     for k in keys if k in settings),
           "vsgl_backend": sorted({r["vsgl_backend"] for r in rows}),
           "scene": {"floor_base": material_scene.FLOOR_BASE, "wall_base": material_scene.WALL_BASE,
                     "spot_energy_w": material_scene.SPOT_ENERGY, "spot_size_deg": material_scene.SPOT_SIZE_DEG,
                     "camera_distance": material_scene.CAMERA_DISTANCE, "lens_mm": material_scene.CAMERA_LENS},
           "timing": {k: float(np.median([r["seconds"][k] for r in rows]))
                      for k in ("cycles", "brute_force", "brute_force_half_rsm", "vsgl")},
           "rows": rows, "summary": summary(rows),
           "json": stem + ".json", "md": stem + ".md", "png": stem + ".png"}
    res["vsgl_backend"] = "/".join(res["vsgl_backend"])
    write_report(res)


def write_report(res):
    plot(res, res["png"])
    with open(res["json"], "w") as fh:
        json.dump(res, fh, indent=1)
    md = markdown(res)
    with open(res["md"], "w") as fh:
        fh.write(md)
    print(md.split("| cell |")[0])
    print(f"wrote {res['md']}, {res['png']}, {res['json']} ({res['seconds']:.0f} s of rendering)")


if __name__ == "__main__":
    main()
