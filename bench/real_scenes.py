"""The real-scene scoreboard: VSGL against Cycles one bounce on the standard shots of the
third-party scenes (``../shared/scenes/README.md``).

    .venv/bin/python bench/real_scenes.py [--shots sponza_sun washitsu] [--samples 2048]
        [--brute-scale 2] [--out docs/real_scenes]

Per shot (bench/real_shots.py, 192×108) it renders, through the installed extension as a user's F12
does (``direct_source = 'NONE'``: the ``VSGL Indirect`` pass):

* ``vsgl``: VSGL at the defaults; ``vsgl_noshadow``: the same with indirect shadows off;
* ``brute_noshadow`` and ``brute``: the engine's brute-force VPL sum over the same light views
  (Indirect = Brute-force VPLs), without and with ray-cast visibility (Embree). They cost
  pixels × texels pairs, so they are rendered at 1/``--brute-scale`` of the resolution and the other
  images are box-filtered to it for their comparisons (means hardly depend on the resolution);
  the unshadowed one at an RSM of ``--brute-rsm``², the shadowed one at ``--brute-shadow-rsm``²
  (the RSM's flux integral does not depend on its resolution, so neither does the mean);
* ``eevee``: EEVEE's ray-traced GI, the peer a user already has (its image with ray tracing on minus
  off, 16 samples, screen tracing with fast GI);
* ``cycles``: the truth, Cycles one bounce (bench/run.cycles_one_bounce, ``--samples`` spp, CPU) —
  ``DiffInd·DiffCol + GlossInd·GlossCol`` — and its direct light ``DiffDir·DiffCol + GlossDir·GlossCol``.

Cycles and EEVEE images are cached in ``bench/cache/real_scenes/`` keyed by the shot, its scene
file (size and time), the settings and Blender's version; VSGL's are always rendered. For each
image against Cycles: luminance-mean ratio, luminance correlation, relMSE and HDR-FLIP (a fixed
exposure range from Cycles' image), and the render's seconds. The moving shot adds, per source, the
mean frame-to-frame change |ΔV|/V and the jerk J (README of the scenes). Writes ``<out>.json``,
``<out>.md`` and ``<out>.png`` (per shot: Cycles | brute force | VSGL | EEVEE, one exposure per row).
"""
import argparse
import glob
import hashlib
import json
import os
import platform
import sys
import tempfile
import time

os.environ.setdefault("BLENDER_USER_RESOURCES", tempfile.mkdtemp(prefix="vsgl_real_scenes_"))

import numpy as np  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path[:0] = [os.path.join(ROOT, "bench"), os.path.join(ROOT, "tools")]
CACHE = os.path.join(ROOT, "bench", "cache", "real_scenes")
from doc_tables import write_tables  # noqa: E402
LUMA = np.array([0.2126, 0.7152, 0.0722])
#: bump when the way a cached reference is made changes
CACHE_VERSION = 1


def read_pass(path, name):
    """(h, w, 3) float64, rows top to bottom, of a pass of a multilayer EXR whatever its view layer."""
    import OpenEXR
    with OpenEXR.File(str(path), separate_channels=True) as f:
        channels = {}
        for part in f.parts:
            channels.update(part.channels)
    planes = []
    for c in "RGB":
        key = next(k for k in channels if k.endswith(f".{name}.{c}") or k == f"{name}.{c}")
        planes.append(np.asarray(channels[key].pixels, np.float64))
    return np.stack(planes, -1)


def render(scene, path):
    import bpy
    im = scene.render.image_settings
    im.media_type, im.color_depth = "MULTI_LAYER_IMAGE", "32"
    scene.render.filepath = path
    t = time.perf_counter()
    bpy.ops.render.render(write_still=True, scene=scene.name)
    return time.perf_counter() - t


def file_digest(path, _seen={}):
    """SHA-1 of a scene file's bytes (once per run): a copy of ../shared/scenes with new
    modification times keeps its references, an edited file does not."""
    if path not in _seen:
        h = hashlib.sha1()
        with open(path, "rb") as f:
            for block in iter(lambda: f.read(1 << 20), b""):
                h.update(block)
        _seen[path] = h.hexdigest()
    return _seen[path]


def cache_key(shot, what, frame, samples):
    """The cache file of a reference: the shot, its scene file (name and content), Blender's
    version and the settings are hashed; frame and samples stay readable so that :func:`cached`
    can serve a request from a reference of at least as many samples."""
    import bpy
    import real_shots
    f = real_shots.path(*real_shots.SHOTS[shot][0])
    blob = json.dumps({"shot": shot, "what": what, "file": [os.path.basename(f), file_digest(f)],
                       "blender": bpy.app.version_string, "version": CACHE_VERSION}, sort_keys=True)
    return os.path.join(CACHE, f"{shot}_{what}_{hashlib.sha1(blob.encode()).hexdigest()[:12]}_f{frame}_s{samples}.npz")


def cached(key, make):
    """The cached arrays of ``key`` or of the same reference at more samples, else ``make()``'s."""
    stem, samples = key.rsplit("_s", 1)
    have = sorted((int(p.rsplit("_s", 1)[1][:-4]), p) for p in glob.glob(glob.escape(stem) + "_s*.npz"))
    have = [p for n, p in have if n >= int(samples[:-4])]
    if have:
        with np.load(have[-1]) as z:
            return {k: z[k] for k in z.files}
    out = make()
    os.makedirs(CACHE, exist_ok=True)
    np.savez_compressed(key, **out)
    return out


def cycles_render(scene, samples, exr):
    """(indirect, direct, seconds) of ``scene`` in Cycles one bounce (run.cycles_one_bounce, seed 1),
    each ``DiffX·DiffCol + GlossX·GlossCol`` of its passes, rendered to ``exr``."""
    from run import cycles_one_bounce
    cycles_one_bounce(scene, samples).seed = 1
    vl = scene.view_layers[0]
    vl.use_pass_diffuse_direct = vl.use_pass_glossy_direct = True
    secs = render(scene, exr)
    p = {n: read_pass(exr, n) for n in ("Diffuse Indirect", "Diffuse Color", "Glossy Indirect",
                                       "Glossy Color", "Diffuse Direct", "Glossy Direct")}
    return (p["Diffuse Indirect"] * p["Diffuse Color"] + p["Glossy Indirect"] * p["Glossy Color"],
            p["Diffuse Direct"] * p["Diffuse Color"] + p["Glossy Direct"] * p["Glossy Color"], secs)


def cycles_images(shot, samples, frame, tmp):
    """Cycles one bounce (:func:`cycles_render`) of a shot's frame: indirect, direct, seconds."""
    import real_shots

    def make():
        scene = real_shots.build(shot)
        scene.frame_set(frame)
        indirect, direct, secs = cycles_render(scene, samples, os.path.join(tmp, "cycles.exr"))
        return {"indirect": indirect, "direct": direct, "seconds": np.float64(secs), "samples": np.int64(samples)}
    return cached(cache_key(shot, "cycles", frame, samples), make)


def eevee_images(shot, frame, tmp, samples=16):
    """EEVEE's ray-traced indirect: its image with ray tracing on (screen tracing, fast GI,
    ``samples`` TAA samples) minus the one with it off (1 sample), and the traced render's seconds."""
    import real_shots

    def make():
        scene = real_shots.build(shot)
        scene.frame_set(frame)
        scene.render.engine = "BLENDER_EEVEE"
        e = scene.eevee
        e.use_raytracing, e.taa_render_samples = False, 1
        render(scene, os.path.join(tmp, "eevee_direct.exr"))
        e.use_raytracing, e.ray_tracing_method, e.use_fast_gi = True, "SCREEN", True
        e.taa_render_samples = samples
        secs = render(scene, os.path.join(tmp, "eevee_rt.exr"))
        traced = read_pass(os.path.join(tmp, "eevee_rt.exr"), "Combined")
        direct = read_pass(os.path.join(tmp, "eevee_direct.exr"), "Combined")
        return {"indirect": np.maximum(traced - direct, 0.0), "seconds": np.float64(secs)}
    return cached(cache_key(shot, "eevee", frame, samples), make)


#: the brute force's RSM sides where a shot has many light views: washitsu's lights cut on their
#: extent give 62 views (12 uncut), and the brute force costs views × N² pairs per pixel
BRUTE_RSM = {"washitsu": (32, 16)}


def variants(args, shot):
    """VSGL's variants: scene.vsgl settings over the defaults, and the resolution divisor they
    render at."""
    rsm, shadow_rsm = BRUTE_RSM.get(shot, (args.brute_rsm, args.brute_shadow_rsm))
    return {"vsgl": ({}, 1), "vsgl_noshadow": ({"indirect_shadows": False}, 1),
            "brute_noshadow": ({"indirect": "REFERENCE", "indirect_shadows": False, "rsm_resolution": rsm},
                               args.brute_scale),
            "brute": ({"indirect": "REFERENCE", "indirect_shadows": True, "rsm_resolution": shadow_rsm},
                      args.brute_scale),
            # the shadowed brute force's own RSMs unshadowed: the shadows' share of its light, which
            # moves with the RSM (washitsu 0.751 at 16², 0.714 at 32²), against VSGL's
            "brute_noshadow_same": ({"indirect": "REFERENCE", "indirect_shadows": False, "rsm_resolution": shadow_rsm},
                                    args.brute_scale)}


def vsgl_image(shot, frame, settings, scale, tmp):
    import real_shots
    scene = real_shots.build(shot)
    scene.frame_set(frame)
    scene.render.engine = "VSGL"
    scene.vsgl.direct_source = "NONE"
    for k, v in settings.items():
        setattr(scene.vsgl, k, v)
    scene.render.resolution_percentage = 100 // scale
    exr = os.path.join(tmp, "vsgl.exr")
    secs = render(scene, exr)
    return read_pass(exr, "VSGL Indirect"), secs


def downsample(img, scale):
    if scale == 1:
        return img
    h, w = img.shape[0] // scale, img.shape[1] // scale
    return img[:h * scale, :w * scale].reshape(h, scale, w, scale, 3).mean((1, 3))


def correlation(img, ref):
    """The luminance correlation of two images of one size (0 where either is flat)."""
    a, b = (img @ LUMA).ravel(), (ref @ LUMA).ravel()
    return float(np.corrcoef(a, b)[0, 1]) if a.std() > 0 and b.std() > 0 else 0.0


def metrics(img, ref):
    """Against the reference image of the same size: mean ratio and correlation of luminance,
    relMSE (core.metrics) and HDR-FLIP with exposures fixed from the reference."""
    from imaging import hdr_flip
    from vsgl_addon.core.metrics import relmse
    a, b = img @ LUMA, ref @ LUMA
    corr = correlation(img, ref)
    top = max(float(np.percentile(b, 99.5)), 1e-9)
    start = float(np.log2(0.85 / top))
    flip, _ = hdr_flip(ref, img, start, start + 4.0, 5)
    return {"mean_ratio": float(a.mean() / max(b.mean(), 1e-30)), "corr": corr,
            "relmse": float(relmse(img.reshape(-1, 3), ref.reshape(-1, 3))), "flip": flip}


def flicker(frames):
    """Per-frame mean |V_t − V_{t−1}| / mean of both, and the jerk
    J = Σ|V_t − (V_{t−1}+V_{t+1})/2|² / Σ|(V_{t+1} − V_{t−1})/2|² over the frames' luminance."""
    v = np.array([f @ LUMA for f in frames])
    delta = [float(np.abs(v[t] - v[t - 1]).mean() / max(0.5 * (v[t].mean() + v[t - 1].mean()), 1e-30))
             for t in range(1, len(v))]
    num = sum(float(((v[t] - 0.5 * (v[t - 1] + v[t + 1])) ** 2).sum()) for t in range(1, len(v) - 1))
    den = sum(float(((0.5 * (v[t + 1] - v[t - 1])) ** 2).sum()) for t in range(1, len(v) - 1))
    return {"delta": delta, "jerk": num / max(den, 1e-30)}


def run_shot(shot, args, tmp):
    import real_shots
    frames = list(range(1, len(real_shots.MOVING_X) + 1)) if shot.endswith("_moving") else [1]
    out = {"shot": shot, "frames": len(frames), "sources": {}}
    per_frame = {}
    samples = args.moving_samples if shot.endswith("_moving") else args.samples
    for frame in frames:
        cyc = cycles_images(shot, samples, frame, tmp)
        images = {"cycles": (cyc["indirect"], float(cyc["seconds"]), 1)}
        eev = eevee_images(shot, frame, tmp)
        images["eevee"] = (eev["indirect"], float(eev["seconds"]), 1)
        out["cycles_samples"] = int(cyc.get("samples", samples))
        for name, (img, secs, scale) in images.items():
            per_frame.setdefault(name, []).append((img, secs, scale))
        if args.references_only:
            continue
        for name, (settings, scale) in variants(args, shot).items():
            if shot.endswith("_moving") and name.startswith("brute"):
                continue
            img, secs = vsgl_image(shot, frame, settings, scale, tmp)
            print(f"  {shot} frame {frame} {name}: {secs:.1f} s", flush=True)
            per_frame.setdefault(name, []).append((img, secs, scale))
    ref = per_frame["cycles"]
    bs = args.brute_scale
    for name, rows in per_frame.items():
        ms = [metrics(img, downsample(r[0], scale)) for (img, _, scale), r in zip(rows, ref)]
        # the correlation at the brute force's resolution as well: box-filtered, Cycles' noise
        # (1024 spp at 192×108 still has fireflies) no longer caps it
        for m, (img, _, scale), r in zip(ms, rows, ref):
            m["corr_coarse"] = correlation(downsample(img, max(1, bs // scale)), downsample(r[0], max(bs, scale)))
        entry = {k: float(np.mean([m[k] for m in ms])) for k in ms[0]}
        entry["seconds"] = float(np.mean([r[1] for r in rows]))
        entry["scale"] = rows[0][2]
        if len(rows) > 2:
            entry.update(flicker([r[0] for r in rows]))
            entry["mean_ratio_frames"] = [m["mean_ratio"] for m in ms]
        out["sources"][name] = entry
    # the approximation against its own oracle, over the same light views
    for a, b in (("vsgl_noshadow", "brute_noshadow"), ("vsgl", "brute")):
        if a in per_frame and b in per_frame:
            out[f"{a}_vs_{b}"] = metrics(downsample(per_frame[a][0][0], bs), per_frame[b][0][0])["mean_ratio"]
    # the shadows' share of the light: VSGL's shadowed over unshadowed mean, and the ray-cast brute force's
    src = out["sources"]
    for name, (on, off) in (("vsgl_shadow_share", ("vsgl", "vsgl_noshadow")),
                            ("brute_shadow_share", ("brute", "brute_noshadow_same"))):
        if on in src and off in src:
            out[name] = src[on]["mean_ratio"] / max(src[off]["mean_ratio"], 1e-30)
    return out, {k: v[len(v) // 2][0] for k, v in per_frame.items()}


def strip(results, images, path):
    """Per shot a row Cycles | brute force (shadowed) | VSGL | EEVEE at one exposure (Cycles' mean),
    labelled; the moving shot (no brute force) is left out."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from imaging import tonemap
    shots = [r["shot"] for r in results if "brute" in images[r["shot"]]]
    columns = (("cycles", "Cycles one bounce"), ("brute", "brute force, ray cast (¼ res.)"),
               ("vsgl", "VSGL (defaults)"), ("eevee", "EEVEE ray-traced GI"))
    fig, axes = plt.subplots(len(shots), 4, figsize=(12, 1.9 * len(shots) + 0.4), squeeze=False)
    for row, shot in zip(axes, shots):
        im = images[shot]
        exposure = -np.log2(max(float((im["cycles"] @ LUMA).mean()), 1e-12) / 0.18)
        for ax, (name, title) in zip(row, columns):
            ax.imshow(tonemap(im[name], exposure), interpolation="nearest")
            ax.set_xticks([])
            ax.set_yticks([])
            if ax is row[0]:
                ax.set_ylabel(shot, fontsize=9)
            if shot == shots[0]:
                ax.set_title(title, fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=80)
    plt.close(fig)


def markdown(results, args, machine):
    lines = [f"Against Cycles one bounce (CPU, {args.samples} spp or more: the shot's row says), 192×108, the standard shots of "
             "`../shared/scenes/README.md`; brute force at 1/%d resolution (others box-filtered to it), "
             "RSM %d² unshadowed, %d² shadowed (washitsu 32², 16²: its 62 light views). Command: `.venv/bin/python bench/real_scenes.py`. Machine: %s."
             % (args.brute_scale, args.brute_rsm, args.brute_shadow_rsm, machine), "",
             "Correlation also at the brute force's resolution (`corr ¼`: both images box-filtered, so Cycles' "
             "noise does not cap it).", "",
             "| shot | source | mean / Cycles | corr | corr ¼ | relMSE | FLIP | s |", "|---|---|---|---|---|---|---|---|"]
    for r in results:
        for name, e in r["sources"].items():
            if name == "cycles":
                lines.append(f"| {r['shot']} | Cycles, {r['cycles_samples']} spp | 1 | 1 | 1 | 0 | 0 | {e['seconds']:.1f} |")
                continue
            lines.append(f"| {r['shot']} | {name} | {e['mean_ratio']:.3f} | {e['corr']:.3f} | {e['corr_coarse']:.3f} | "
                         f"{e['relmse']:.3f} | {e['flip']:.3f} | {e['seconds']:.2f} |")
    lines += ["", "VSGL against the engine's brute force over the same light views (mean ratio):", "",
              "| shot | shadows off | shadows on | shadowed / unshadowed: VSGL | ray-cast brute force | VSGL / brute |",
              "|---|---|---|---|---|---|"]
    for r in results:
        if "vsgl_vs_brute" in r:
            share = (f"{r['vsgl_shadow_share']:.3f} | {r['brute_shadow_share']:.3f} | "
                     f"{r['vsgl_shadow_share'] / max(r['brute_shadow_share'], 1e-30):.3f}"
                     if "brute_shadow_share" in r else "– | – | –")
            lines.append(f"| {r['shot']} | {r['vsgl_noshadow_vs_brute_noshadow']:.3f} | {r['vsgl_vs_brute']:.3f} | {share} |")
    moving = [r for r in results if r["frames"] > 2]
    if moving:
        lines += ["", "Flicker (moving shot): mean per-frame |ΔV|/V and the jerk J:", "",
                  "| shot | source | mean |ΔV|/V | max |ΔV|/V | J |", "|---|---|---|---|---|"]
        for r in moving:
            for name, e in r["sources"].items():
                lines.append(f"| {r['shot']} | {name} | {np.mean(e['delta']):.3f} | {max(e['delta']):.3f} | "
                             f"{e['jerk']:.3f} |")
    return "\n".join(lines) + "\n"


BEGIN, END = "<!-- scoreboard: bench/real_scenes.py writes from here -->", "<!-- end of scoreboard -->"


def install():
    import subprocess

    import bpy  # noqa: F401  (addon_utils needs bpy imported first)
    import vsgl_render
    out = tempfile.mkdtemp(prefix="vsgl_dist_")
    res = subprocess.run([sys.executable, os.path.join(ROOT, "tools", "build_extension.py"), "--output", out],
                         check=True, capture_output=True, text=True)
    return vsgl_render.install_extension(res.stdout.strip().splitlines()[-1])


def main():
    import real_shots
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--shots", nargs="*", default=[s for s in real_shots.SHOTS])
    ap.add_argument("--samples", type=int, default=1024)
    ap.add_argument("--moving-samples", type=int, default=256)
    ap.add_argument("--brute-scale", type=int, default=4)
    ap.add_argument("--brute-rsm", type=int, default=64)
    ap.add_argument("--brute-shadow-rsm", type=int, default=32)
    ap.add_argument("--references-only", action="store_true", help="only fill the Cycles/EEVEE cache")
    ap.add_argument("--out", default=os.path.join(ROOT, "docs", "real_scenes"))
    args = ap.parse_args()
    if not real_shots.available():
        raise SystemExit(f"no scenes folder at {real_shots.SCENES}")
    install()
    sys.path.insert(0, ROOT)                   # vsgl_addon.core for the metrics (pure numpy)
    import bpy
    machine = f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores, bpy {bpy.app.version_string}"
    results, images = [], {}
    with tempfile.TemporaryDirectory() as tmp:
        for shot in args.shots:
            r, im = run_shot(shot, args, tmp)
            if args.references_only:
                continue
            results.append(r)
            images[shot] = im
            print(markdown([r], args, machine), flush=True)
    if args.references_only:
        return
    with open(args.out + ".json", "w") as fh:
        json.dump({"machine": machine, "samples": args.samples, "brute_scale": args.brute_scale,
                   "brute_rsm": args.brute_rsm, "results": results}, fh, indent=1)
    write_tables(args.out + ".md", markdown(results, args, machine), BEGIN, END, "Real-scene scoreboard")
    strip(results, images, args.out + ".png")
    print(f"wrote {args.out}.{{json,md,png}}")


if __name__ == "__main__":
    main()
