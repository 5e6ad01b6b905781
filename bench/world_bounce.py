"""World bounce: how much the world (sky) adds as a one-bounce indirect source, and what a
VSGL stand-in (the world as K directional lights) would cost.

    .venv/bin/python bench/world_bounce.py [--quick] [--out docs]

Two scenes, built here with bpy (diffuse Principled everywhere: roughness 1, Specular IOR Level 0),
one sun (3 W/m², 0.5° wide, 40° above the horizon, 20° off the −y axis) and a constant sky-blue
world (colour (0.4, 0.6, 1.0), strength 1):

* ``interior``  a closed 4 × 4 × 2.5 m room with one 1.5 × 1.2 m window in its −y wall (the wall is
                four quads around the hole) standing on the exterior's 20 × 20 m ground (1 cm below
                its floor, so that no sky below the horizon shines in); the sun falls through the
                window onto the floor; the camera stands inside at the back wall and looks at the
                lit patch and the window;
* ``exterior``  a 20 × 20 m ground plane and four boxes (buildings), camera outside.

Cycles one bounce (bench/run.cycles_one_bounce: max bounces 1, clamps off, no denoising), two
seeds per configuration; indirect = DiffInd·DiffCol + GlossInd·GlossCol, surface direct =
DiffDir·DiffCol + GlossDir·GlossCol (the background seen through the window or above the
horizon is left out of "total": it is no surface's light). Per scene:

* (a) sun + world, (b) sun only (world strength 0), (c) world only (sun hidden): image means of
  the indirect; the world's share of the indirect mean(c)/mean(a); the world bounce's share of
  the total surface light mean(c)/mean(direct(a) + indirect(a)); relMSE(b, a) (core.metrics.relmse,
  ε = 1e-2: what ignoring the world bounce costs) next to Cycles' own noise floor relMSE(seed 1,
  seed 2) of (a) — relMSE(b, a) is between two independent renders, so that floor is its zero;
* (d) the world replaced by 8 suns (2 rings × 4 azimuths, equal solid-angle cells of the upper
  hemisphere, each of strength Ω·sky colour, Ω = π/4 sr): Cycles' indirect of (d) against (c) —
  how well 8 directional lights stand in for the sky as a bounce source when the visibility is
  exact (an upper bound on what VSGLs from 8 sun RSMs could reach);
* cost: VSGL frame time of the interior (installed extension, engine VSGL, default settings,
  Direct Light NONE, same resolution) with the sun alone and with the sun + the 8 sky suns;
  one warm-up render, then the median of ``--frames`` renders; the engine's "VSGL timings" line
  per stage.

Writes ``<out>/world_bounce.json`` and ``<out>/world_bounce.md`` (``--quick`` too: its JSON
says so). Runtime on 2 cores: about 3 min; ``--quick`` about 20 s.
"""
import argparse
import json
import math
import os
import platform
import re
import sys
import tempfile
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
sys.path.insert(0, ROOT)
sys.path.insert(0, HERE)
sys.path.insert(0, os.path.join(ROOT, "tools"))

SKY = (0.4, 0.6, 1.0)
SKY_STRENGTH = 1.0
SUN_STRENGTH, SUN_ANGLE_DEG = 3.0, 0.5
SUN_ELEVATION_DEG, SUN_AZIMUTH_DEG = 40.0, 20.0      # azimuth: from −y towards −x
ROOM, ROOM_HEIGHT = 4.0, 2.5
WINDOW_X, WINDOW_Z = (-0.75, 0.75), (0.9, 2.1)       # the hole in the y = −2 wall
FLOOR_BASE, WALL_BASE, GROUND_BASE, BUILDING_BASE = (0.6, 0.5, 0.4), (0.8, 0.8, 0.8), (0.35, 0.35, 0.3), (0.7, 0.65, 0.6)
BUILDINGS = (((-3.0, 2.0), (3.0, 3.0, 4.0)), ((2.5, 3.5), (2.5, 4.0, 7.0)),
             ((3.0, -2.5), (3.5, 2.0, 3.0)), ((-2.0, -3.5), (2.0, 2.0, 2.0)))
SKY_SUNS = 8


def to_sun(elevation_deg, azimuth_deg):
    """Unit vector from the scene towards a sun ``elevation_deg`` above the horizon, ``azimuth_deg``
    from −y towards −x."""
    e, a = math.radians(elevation_deg), math.radians(azimuth_deg)
    return (-math.sin(a) * math.cos(e), -math.cos(a) * math.cos(e), math.sin(e))


def sky_directions(k=SKY_SUNS):
    """(elevation°, azimuth°, solid angle sr) of ``k`` equal-solid-angle cells of the upper
    hemisphere: two rings in cos θ ([0, ½] and [½, 1]) of k/2 azimuths each, the upper ring
    offset by half a cell; each cell's centre direction."""
    half = k // 2
    omega = 2.0 * math.pi / k
    out = []
    for ring, cos_t in enumerate((0.25, 0.75)):
        elev = math.degrees(math.asin(cos_t))
        for j in range(half):
            out.append((elev, (j + 0.5 * ring) * 360.0 / half + 45.0, omega))
    return out


# ---------------------------------------------------------------------------------------------
# scenes

def _sun(col, name, elevation_deg, azimuth_deg, strength, color=(1.0, 1.0, 1.0)):
    import bpy
    from mathutils import Vector
    light = bpy.data.lights.new(name, "SUN")
    light.energy = strength
    light.color = color
    light.angle = math.radians(SUN_ANGLE_DEG)
    ob = bpy.data.objects.new(name, light)
    col.objects.link(ob)
    d = -Vector(to_sun(elevation_deg, azimuth_deg))          # the sun shines along its −Z
    ob.rotation_euler = d.to_track_quat("-Z", "Y").to_euler()
    return ob


def _sky_world(scene):
    world = scene.world
    bg = world.node_tree.nodes.get("Background")
    bg.inputs["Color"].default_value = (*SKY, 1.0)
    bg.inputs["Strength"].default_value = SKY_STRENGTH
    world.color = SKY
    return bg


def build(name, width, height):
    """(scene, sun object, [sky sun objects], world Background node) of ``interior`` or ``exterior``."""
    from material_scene import dark_scene, finish
    from room_scene import _box, _quad, diffuse
    scene = dark_scene(f"world bounce {name}")
    col = scene.collection
    if name == "interior":
        floor, wall = diffuse(f"{name} floor", FLOOR_BASE), diffuse(f"{name} wall", WALL_BASE)
        s, h = ROOM / 2, ROOM_HEIGHT
        _quad("Floor", [(-s, -s, 0), (s, -s, 0), (s, s, 0), (-s, s, 0)], (0, 0, 1), floor, col)
        _quad("Ceiling", [(-s, -s, h), (s, -s, h), (s, s, h), (-s, s, h)], (0, 0, -1), wall, col)
        _quad("Back Wall", [(-s, s, 0), (s, s, 0), (s, s, h), (-s, s, h)], (0, -1, 0), wall, col)
        _quad("Left Wall", [(-s, -s, 0), (-s, s, 0), (-s, s, h), (-s, -s, h)], (1, 0, 0), wall, col)
        _quad("Right Wall", [(s, -s, 0), (s, s, 0), (s, s, h), (s, -s, h)], (-1, 0, 0), wall, col)
        (x0, x1), (z0, z1) = WINDOW_X, WINDOW_Z
        for part, (a, b, c, d) in {"Below": (-s, s, 0, z0), "Above": (-s, s, z1, h),
                                   "Left": (-s, x0, z0, z1), "Right": (x1, s, z0, z1)}.items():
            _quad(f"Window Wall {part}", [(a, -s, c), (b, -s, c), (b, -s, d), (a, -s, d)], (0, 1, 0), wall, col)
        # the house stands on ground, so no sky below the horizon shines in (a centimetre under the
        # floor: no coplanar faces)
        _quad("Ground", [(-10, -10, -0.01), (10, -10, -0.01), (10, 10, -0.01), (-10, 10, -0.01)], (0, 0, 1),
              diffuse(f"{name} ground", GROUND_BASE), col)
        cam = ((0.3, 1.85, 1.75), (-0.2, -0.6, 0.45), 18.0)
    elif name == "exterior":
        ground, stone = diffuse(f"{name} ground", GROUND_BASE), diffuse(f"{name} building", BUILDING_BASE)
        _quad("Ground", [(-10, -10, 0), (10, -10, 0), (10, 10, 0), (-10, 10, 0)], (0, 0, 1), ground, col)
        for i, (c, size) in enumerate(BUILDINGS):
            _box(f"Building {i}", c, size, stone, col)
        cam = ((-7.0, -15.0, 5.0), (0.5, 0.5, 2.0), 30.0)
    else:
        raise ValueError(name)
    sun = _sun(col, "Sun", SUN_ELEVATION_DEG, SUN_AZIMUTH_DEG, SUN_STRENGTH)
    sky = [_sun(col, f"Sky Sun {i}", e, a, om * SKY_STRENGTH, SKY) for i, (e, a, om) in enumerate(sky_directions())]
    for ob in sky:
        ob.hide_render = True
    bg = _sky_world(scene)
    location, target, lens = cam
    finish(scene, col, f"{name} camera", lens, location, target, width, height)
    return scene, sun, sky, bg


def configure(scene, sun, sky, bg, which):
    """Turn on the light sources of configuration ``which`` (a/b/c/d, or vsgl1/vsgl9)."""
    sun_on = which in ("a", "b", "vsgl1", "vsgl9")
    world_on = which in ("a", "c")
    sky_on = which in ("d", "vsgl9")
    sun.hide_render = not sun_on
    for ob in sky:
        ob.hide_render = not sky_on
    bg.inputs["Strength"].default_value = SKY_STRENGTH if world_on else 0.0


# ---------------------------------------------------------------------------------------------
# rendering

def cycles_halves(scene, tmp, samples, tag):
    """[(indirect, surface direct)] of the two seeds of Cycles one bounce; seconds."""
    from material_response import layer, render_exr
    from run import cycles_one_bounce
    c = cycles_one_bounce(scene, samples)
    vl = scene.view_layers[0]
    vl.use_pass_diffuse_direct = vl.use_pass_glossy_direct = True
    out, secs = [], 0.0
    for seed in (1, 2):
        c.seed = seed
        path = os.path.join(tmp, f"{tag}_{seed}.exr")
        secs += render_exr(scene, path)[0]
        dc, gc = layer(path, "Diffuse Color"), layer(path, "Glossy Color")
        ind = layer(path, "Diffuse Indirect") * dc + layer(path, "Glossy Indirect") * gc
        direct = layer(path, "Diffuse Direct") * dc + layer(path, "Glossy Direct") * gc
        out.append((ind, direct))
    return out, secs


def cycles_scene(name, scene, parts, args, tmp):
    from vsgl_addon.core.metrics import relative_l2, relmse
    imgs, secs = {}, {}
    for which in ("a", "b", "c", "d"):
        configure(scene, *parts, which)
        halves, secs[which] = cycles_halves(scene, tmp, args.samples, f"{name}_{which}")
        imgs[which] = halves
    avg = {k: 0.5 * (v[0][0] + v[1][0]) for k, v in imgs.items()}        # two-seed indirect
    direct_a = 0.5 * (imgs["a"][0][1] + imgs["a"][1][1])
    mean = {k: float(v.mean()) for k, v in avg.items()}
    total_a = float((direct_a + avg["a"]).mean())
    noise = {k: relmse(v[0][0], v[1][0]) for k, v in imgs.items()}         # seed 1 vs seed 2
    res = {
        "mean_indirect": mean,
        "mean_indirect_rgb": {k: [float(x) for x in v.mean(axis=0)] for k, v in avg.items()},
        "mean_direct_a": float(direct_a.mean()),
        "mean_total_a": total_a,
        "world_share_of_indirect": mean["c"] / mean["a"] if mean["a"] > 0 else float("nan"),
        "world_bounce_share_of_total": mean["c"] / total_a if total_a > 0 else float("nan"),
        "additivity_b_plus_c_over_a": (mean["b"] + mean["c"]) / mean["a"] if mean["a"] > 0 else float("nan"),
        "relmse_b_vs_a": relmse(avg["b"], avg["a"]),
        "relative_l2_b_vs_a": relative_l2(avg["b"], avg["a"]),
        # relMSE(b, a) compares two 2-seed averages; relMSE(seed 1, seed 2) of one 1-seed render
        # has twice the per-image variance of each: halve it for the same footing
        "noise_floor_relmse_a": 0.5 * noise["a"],
        # the difference of two 1-seed renders has twice the noise variance of the difference of
        # two 2-seed averages: the relative L2 floor is ‖x₁ − x₂‖/‖x‖ over √2
        "noise_relative_l2_a": relative_l2(imgs["a"][0][0], imgs["a"][1][0]) / math.sqrt(2.0),
        "noise_relmse_seed_vs_seed": noise,
        "sky_suns_ratio_d_over_c": mean["d"] / mean["c"] if mean["c"] > 0 else float("nan"),
        "relmse_d_vs_c": relmse(avg["d"], avg["c"]),
        "relative_l2_d_vs_c": relative_l2(avg["d"], avg["c"]),
        "noise_relative_l2_c": relative_l2(imgs["c"][0][0], imgs["c"][1][0]) / math.sqrt(2.0),
        "noise_floor_relmse_c": 0.5 * noise["c"],
        "seconds": secs,
    }
    return res


def parse_timings(line):
    """{stage: seconds} and the VSGL count of an engine "VSGL timings" line."""
    stages = {k.strip(): float(v) / 1000.0 for k, v in re.findall(r"([A-Za-z][A-Za-z ]*?) ([\d.]+) ms", line)}
    m = re.search(r"VSGLs (\d+)", line)
    return stages, int(m.group(1)) if m else None


def vsgl_cost(scene, parts, args, tmp):
    """{"W×H": {config: {seconds (render wall, median), stages (median), vsgls, backend}}} at the
    bench resolution and at ``--cost-resolution``."""
    sizes = [(args.width, args.height)]
    if args.cost_resolution and tuple(args.cost_resolution) != sizes[0]:
        sizes.append(tuple(args.cost_resolution))
    out = {}
    for w, h in sizes:
        scene.render.resolution_x, scene.render.resolution_y = w, h
        out[f"{w}x{h}"] = vsgl_cost_at(scene, parts, args, tmp)
    scene.render.resolution_x, scene.render.resolution_y = args.width, args.height
    return out


def vsgl_cost_at(scene, parts, args, tmp):
    from material_response import vsgl_components
    out = {}
    configure(scene, *parts, "vsgl1")
    vsgl_components(scene, tmp, "VSGL")                        # warm-up: shader compilation
    for which in ("vsgl1", "vsgl9"):
        configure(scene, *parts, which)
        walls, stage_runs, count, backend = [], [], None, None
        for _ in range(args.frames):
            _, secs, backend, line = vsgl_components(scene, tmp, "VSGL")
            stages, count = parse_timings(line)
            walls.append(secs)
            stage_runs.append(stages)
        keys = stage_runs[0].keys()
        stages = {k: float(np.median([s.get(k, 0.0) for s in stage_runs])) for k in keys}
        out[which] = {"suns": 1 if which == "vsgl1" else 1 + SKY_SUNS, "render_seconds": float(np.median(walls)),
                      "render_seconds_all": walls, "stage_seconds": stages,
                      "stage_sum_seconds": float(sum(stages.values())), "vsgls": count, "backend": backend,
                      "timings_line": line}
    return out


# ---------------------------------------------------------------------------------------------
# report

def f3(x, spec=".3g"):
    return "–" if x is None or (isinstance(x, float) and not math.isfinite(x)) else format(x, spec)


def markdown(res):
    sc = res["scenes"]
    names = list(sc)
    rows = [
        ("mean indirect (a) sun + world", lambda r: f3(r["mean_indirect"]["a"], ".4g")),
        ("mean indirect (b) sun only", lambda r: f3(r["mean_indirect"]["b"], ".4g")),
        ("mean indirect (c) world only", lambda r: f3(r["mean_indirect"]["c"], ".4g")),
        ("check: (b + c)/a", lambda r: f3(r["additivity_b_plus_c_over_a"], ".3f")),
        ("**world share of the indirect** c/a", lambda r: f"**{100 * r['world_share_of_indirect']:.1f} %**"),
        ("world bounce share of the total surface light c/(direct a + indirect a)",
         lambda r: f"{100 * r['world_bounce_share_of_total']:.1f} %"),
        ("relMSE(b, a): the error of ignoring the world bounce", lambda r: f3(r["relmse_b_vs_a"], ".4f")),
        ("Cycles noise floor of that relMSE", lambda r: f3(r["noise_floor_relmse_a"], ".4f")),
        ("relative L2 ‖b − a‖/‖a‖ (noise floor)",
         lambda r: f"{100 * r['relative_l2_b_vs_a']:.0f} % ({100 * r['noise_relative_l2_a']:.0f} %)"),
        ("(d) 8 sky suns instead of the world: mean ratio d/c", lambda r: f3(r["sky_suns_ratio_d_over_c"], ".3f")),
        ("(d) relMSE(d, c) (noise floor)", lambda r: f"{f3(r['relmse_d_vs_c'], '.4f')} ({f3(r['noise_floor_relmse_c'], '.4f')})"),
        ("(d) relative L2 ‖d − c‖/‖c‖ (noise floor)",
         lambda r: f"{100 * r['relative_l2_d_vs_c']:.0f} % ({100 * r['noise_relative_l2_c']:.0f} %)"),
    ]
    lines = [f"# World bounce: the sky as a one-bounce source", "",
             f"Command: `{res['command']}` — {res['machine']}; {res['date']}; {res['seconds']:.0f} s in all.",
             f"Cycles CPU, {res['args']['width']}×{res['args']['height']}, one bounce, 2 seeds × "
             f"{res['args']['samples']} spp per configuration; sun {SUN_STRENGTH:g} W/m² at {SUN_ELEVATION_DEG:g}°, "
             f"world constant {SKY} × {SKY_STRENGTH:g}. Indirect = DiffInd·DiffCol + GlossInd·GlossCol; "
             "\"total\" = surface direct + indirect (background pixels excluded). Script and scene details: "
             "bench/world_bounce.py.", "",
             "| | " + " | ".join(names) + " |", "|---|" + "---:|" * len(names)]
    for label, fn in rows:
        lines.append(f"| {label} | " + " | ".join(fn(sc[n]) for n in names) + " |")
    backend = res["vsgl_cost"][next(iter(res["vsgl_cost"]))]["vsgl1"]["backend"]
    lines += ["", "relMSE's ε = 1e-2 is large next to these indirect values (≈ 0.01–0.05), so relMSE is close to "
              "MSE/ε here; the relative L2 is the scale-free measure.", "",
              f"VSGL cost, interior, default settings (64 VSGLs per light), backend {backend} on "
              f"{res.get('gl_renderer', '?')}, median of {res['args']['frames']} renders after a warm-up:", "",
              "| resolution | lights | VSGLs | render s/frame | × one sun | stages (median) |",
              "|---|---|---:|---:|---:|---|"]
    for size, v in res["vsgl_cost"].items():
        for r in (v["vsgl1"], v["vsgl9"]):
            st = ", ".join(f"{k} {1000 * s:.0f} ms" for k, s in r["stage_seconds"].items())
            x = r["render_seconds"] / v["vsgl1"]["render_seconds"]
            lines.append(f"| {size.replace('x', '×')} | {'1 sun' if r['suns'] == 1 else f'1 + {SKY_SUNS} suns'} | "
                         f"{r['vsgls']} | {r['render_seconds']:.2f} | {x:.1f} | {st} |")
    lines += ["", "## Conclusion", ""] + [f"{c}" for c in res["conclusion"]] + [""]
    return "\n".join(lines)


def conclusion(res):
    """3–5 plain lines from the numbers."""
    sc = res["scenes"]
    i, e = sc["interior"], sc["exterior"]
    costs = res["vsgl_cost"]
    cost_txt = "; ".join(
        f"{size.replace('x', '×')}: {v['vsgl1']['render_seconds']:.2f} s with the sun alone, "
        f"{v['vsgl9']['render_seconds']:.2f} s with 1 + {SKY_SUNS} suns "
        f"({v['vsgl9']['render_seconds'] / v['vsgl1']['render_seconds']:.1f}×)" for size, v in costs.items())
    per_sun = " / ".join(f"{(v['vsgl9']['render_seconds'] - v['vsgl1']['render_seconds']) / SKY_SUNS:.2f} s"
                         for v in costs.values())
    through = sum(1 for el, az, _ in sky_directions() if to_sun(el, az)[1] < -1e-6)
    worth = min(i["world_share_of_indirect"], e["world_share_of_indirect"]) >= 0.2
    return [
        f"- The sky is {100 * i['world_share_of_indirect']:.0f} % of the one-bounce indirect light in the sunlit "
        f"interior and {100 * e['world_share_of_indirect']:.0f} % outdoors ({100 * i['world_bounce_share_of_total']:.0f} % "
        f"and {100 * e['world_bounce_share_of_total']:.0f} % of all surface light); leaving it out makes the indirect "
        f"{100 * i['relative_l2_b_vs_a']:.0f} % / {100 * e['relative_l2_b_vs_a']:.0f} % wrong in relative L2 "
        f"(noise floor {100 * i['noise_relative_l2_a']:.0f} % / {100 * e['noise_relative_l2_a']:.0f} %; relMSE {i['relmse_b_vs_a']:.3f} / {e['relmse_b_vs_a']:.3f}, noise floor {i['noise_floor_relmse_a']:.4f} / "
        f"{e['noise_floor_relmse_a']:.4f}).",
        f"- Eight sky suns, even with Cycles' exact visibility, give {i['sky_suns_ratio_d_over_c']:.2f}× the true world "
        f"bounce indoors (relative L2 {100 * i['relative_l2_d_vs_c']:.0f} %, noise floor "
        f"{100 * i['noise_relative_l2_c']:.0f} %: only {through} of the {SKY_SUNS} suns shine through the window, each as a "
        f"hard-edged patch) and {e['sky_suns_ratio_d_over_c']:.2f}× outdoors "
        f"(relative L2 {100 * e['relative_l2_d_vs_c']:.0f} %, noise floor {100 * e['noise_relative_l2_c']:.0f} %).",
        f"- Cost with VSGL today ({costs[next(iter(costs))]['vsgl1']['backend']} backend, this machine): {cost_txt}, "
        f"i.e. about {per_sun} per extra sun (its RSM, VSGL generation, indirect visibility and shading).",
        ("- Verdict: the world bounce is " + ("worth modelling" if worth else "of secondary importance")
         + f" (≥ {100 * min(i['world_share_of_indirect'], e['world_share_of_indirect']):.0f} % of the indirect in both "
         f"scenes); {SKY_SUNS} suns get its mean within {100 * max(abs(i['sky_suns_ratio_d_over_c'] - 1), abs(e['sky_suns_ratio_d_over_c'] - 1)):.0f} % "
         "and are a good per-pixel stand-in outdoors but a patchy one through a window, and they multiply the "
         f"VSGL frame time by up to {max(v['vsgl9']['render_seconds'] / v['vsgl1']['render_seconds'] for v in costs.values()):.1f}× here."),
    ]


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="fewer samples and frames (about 1 min)")
    ap.add_argument("--out", default=os.path.join(ROOT, "docs"))
    ap.add_argument("--width", type=int, default=96)
    ap.add_argument("--height", type=int, default=54)
    ap.add_argument("--samples", type=int, default=None, help="Cycles spp per seed (default 2048, --quick 256)")
    ap.add_argument("--frames", type=int, default=None, help="timed VSGL renders per light set (default 5, --quick 2)")
    ap.add_argument("--cost-resolution", type=int, nargs=2, default=None, metavar=("W", "H"),
                    help="second resolution of the VSGL cost (default 480 270, --quick none)")
    args = ap.parse_args()
    if args.samples is None:
        args.samples = 256 if args.quick else 2048
    if args.frames is None:
        args.frames = 2 if args.quick else 5
    if args.cost_resolution is None and not args.quick:
        args.cost_resolution = [480, 270]
    command = ".venv/bin/python bench/world_bounce.py" + ("" if len(sys.argv) < 2 else " " + " ".join(sys.argv[1:]))
    os.environ.setdefault("BLENDER_USER_RESOURCES", tempfile.mkdtemp(prefix="vsgl_world_user_"))
    import bpy
    from material_response import install_vsgl
    t0 = time.perf_counter()
    res = {"command": command, "args": vars(args), "date": time.strftime("%Y-%m-%d %H:%M"),
           "machine": f"{os.cpu_count()} cores {platform.machine()}, Python {platform.python_version()}, "
                      f"bpy {bpy.app.version_string}, numpy {np.__version__}",
           "sky_suns": [{"elevation_deg": e, "azimuth_deg": a, "solid_angle_sr": o} for e, a, o in sky_directions()],
           "scenes": {}}
    with tempfile.TemporaryDirectory() as tmp:
        res["extension"] = install_vsgl(tmp)
        try:
            from run import gl_renderer
            res["gl_renderer"] = gl_renderer()
        except Exception as exc:     # no GPU context: the engine falls back to NumPy anyway
            res["gl_renderer"] = f"unavailable ({type(exc).__name__})"
        print(f"VSGL extension built from the {res['extension']}", flush=True)
        for name in ("interior", "exterior"):
            scene, *parts = build(name, args.width, args.height)
            if bpy.context.window is not None:
                bpy.context.window.scene = scene
            r = cycles_scene(name, scene, parts, args, tmp)
            res["scenes"][name] = r
            print(f"{name}: indirect a {r['mean_indirect']['a']:.4g} b {r['mean_indirect']['b']:.4g} "
                  f"c {r['mean_indirect']['c']:.4g} | world share {100 * r['world_share_of_indirect']:.1f} % | "
                  f"relMSE(b,a) {r['relmse_b_vs_a']:.4f} | {sum(r['seconds'].values()):.1f} s", flush=True)
            if name == "interior":
                res["vsgl_cost"] = vsgl_cost(scene, parts, args, tmp)
                for size, v in res["vsgl_cost"].items():
                    print(f"VSGL cost {size}: " + ", ".join(f"{k} {c['render_seconds']:.2f} s ({c['vsgls']} VSGLs)"
                                                            for k, c in v.items()), flush=True)
    res["seconds"] = time.perf_counter() - t0
    res["conclusion"] = conclusion(res)
    os.makedirs(args.out, exist_ok=True)
    stem = os.path.join(args.out, "world_bounce")
    with open(stem + ".json", "w") as fh:
        json.dump(res, fh, indent=1)
    md = markdown(res)
    with open(stem + ".md", "w") as fh:
        fh.write(md)
    print(md)
    print(f"wrote {stem}.md, {stem}.json ({res['seconds']:.0f} s)")


if __name__ == "__main__":
    main()
