"""Principled BSDF, light units and light ray visibility against Cycles one bounce (real renders).

Scene: bench/material_scene.py — a spot lights a back wall whose bounce is all the floor gets;
nothing is occluded, so the only errors are the material's and the lights'. Cycles with one
bounce (bench/material_response.py's settings) is the oracle; its noise is measured from two
seeds as material_response does (relative standard error of the two-seed mean, ``rse``, from the
per-pixel seed difference) and every tolerance against Cycles is ``tol + 3·rse``.

1. Material cells of bench/material_response (floor swept, 64×36, Cycles 2 × 256 spp): the image
   mean of each component (diffuse, glossy) of the brute-force VPL sum (exact Principled BSDF,
   RSM 32² — within 0.5 % of 64² on these cells) within 5 % of Cycles, VSGL (default settings)
   within 10 %. A metallic floor has no diffuse part: Cycles' is exactly 0 and ours must be ≈ 0.
2. Light exposure and temperature: exposure e ≡ energy × 2^e (to 1e-5), use_temperature scales
   the indirect by ``temperature_color`` per channel (on top of a non-white light colour), and
   Cycles' per-channel ratio (exposure 1, 3000 K) / (exposure 0, no temperature) agrees.
3. Light ray visibility (Cycles applies it at the sender: a light invisible to glossy rays lights
   no glossy closure, so the wall's glossy reflection of the spot is gone): with a half-metallic
   wall, visible_glossy = False and visible_diffuse = False each drop both of the floor's
   components; the ratio (flag off)/(flag on) of each component's mean must match Cycles' ratio
   — brute force within 5 %, VSGL within 10 %.

Measured (2 cores; ratio = mean / Cycles mean, Cycles rse in brackets):

    cell                  Cycles d / g                         brute force d / g   VSGL d / g
    m0 r0.2 ior1.5 e30°   0.0599 (0.33 %) / 0.0263 (0.32 %)    1.001 / 0.995       1.003 / 1.020
    m0 r0.5 ior2   e10°   0.0210 (0.62 %) / 0.0304 (0.40 %)    0.970 / 0.961       0.972 / 0.964
    m1 r0.5 ior1.5 e30°   0 / 0.1549 (0.13 %)                  0 / 0.998           2e-15 / 1.001
    m0 r0.2 ior1.3 e60°   0.0917 (0.22 %) / 0.00474 (0.83 %)   0.999 / 1.010       1.001 / 1.017

Before the diffuse clusters' clamped-cosine emission (core/sg.lambert_cluster_emission) VSGL's
diffuse was 0.87–0.91 in every cell and the e60° glossy 0.79; before the rough shortcut from
roughness 0.45 the r 0.5 glossy cells were at 0.78 (e10°) and 1.12 (metal).
Exposure: 0 difference (GLSL), 1e-7 (numpy); temperature: 4e-5 of the maximum (GLSL), 2e-7
(numpy); Cycles' per-channel ratio equals VSGL's to < 1e-5. Visibility ratios off/on (Cycles /
brute force / VSGL): no glossy — diffuse 0.380 / 0.381 / 0.368, glossy 0.307 / 0.306 / 0.277; no
diffuse — diffuse 0.620 / 0.619 / 0.631, glossy 0.693 / 0.694 / 0.726.
"""
import math
import os
import sys

import numpy as np
import pytest

bpy = pytest.importorskip("bpy")

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(ROOT, "bench"))
import material_response as mr  # noqa: E402

W, H = 64, 36
CYCLES_SPP = 256          # per seed (2 seeds) for the material cells
LIGHT_SPP = 128           # per seed for the light tests (ratios of renders of one scene)
BRUTE_RSM = 32
SIGMAS = 3.0
COMPONENTS = mr.COMPONENTS

# (metallic, roughness, IOR, camera elevation °) — cells of bench/material_response's sweep
CELLS = [(0.0, 0.2, 1.5, 30.0), (0.0, 0.5, 2.0, 10.0), (1.0, 0.5, 1.5, 30.0), (0.0, 0.2, 1.3, 60.0)]


def cell_id(c):
    return f"m{c[0]:g}-r{c[1]:g}-ior{c[2]:g}-e{c[3]:g}"


def fresh_scene(metallic, roughness, ior, elevation):
    """A new file holding only the material scene (object names exactly Floor, Wall, Spot)."""
    bpy.ops.wm.read_homefile(use_empty=True)
    scene = mr.build_scene(metallic, roughness, ior, elevation, W, H)
    if bpy.context.window is not None:
        bpy.context.window.scene = scene
    return scene


def rse_per_channel(h1, h2):
    """Relative standard error of the two-seed mean per RGB channel (as mr.cycles_noise, per channel)."""
    avg = 0.5 * (h1 + h2)
    d = h1 - h2
    se = np.sqrt(np.sum(d * d, axis=0)) / (2.0 * d.shape[0])
    return se / np.maximum(avg.mean(axis=0), 1e-30)


# ---------------------------------------------------------------------------------------------
# 1. material cells

@pytest.fixture(scope="module")
def cell_renders(vsgl_module, tmp_path_factory):
    """cell → {"cycles": {comp: (mean, rse)}, "brute": {comp: mean}, "vsgl": {comp: mean}},
    rendered once per cell and shared by the brute-force and the VSGL test."""
    cache = {}

    def get(cell):
        if cell not in cache:
            tmp = str(tmp_path_factory.mktemp(cell_id(cell)))
            scene = fresh_scene(*cell)
            halves, _ = mr.cycles_components(scene, tmp, CYCLES_SPP)
            cyc = {k: mr.cycles_noise(*halves[k])[:2] for k in COMPONENTS}
            brute = mr.vsgl_components(scene, tmp, "REFERENCE", BRUTE_RSM)[0]
            vs = mr.vsgl_components(scene, tmp, "VSGL")[0]
            for imgs in (brute, vs):
                assert all(np.isfinite(imgs[k]).all() and (imgs[k] >= 0).all() for k in COMPONENTS)
            cache[cell] = {"cycles": cyc, "brute": {k: mr.image_mean(brute[k]) for k in COMPONENTS},
                           "vsgl": {k: mr.image_mean(vs[k]) for k in COMPONENTS}}
        return cache[cell]
    return get


def check_cell(res, method, tol):
    lines, bad = [], []
    glossy_ref = res["cycles"]["glossy"][0]
    assert glossy_ref > 0
    for k in COMPONENTS:
        ref, rse = res["cycles"][k]
        got = res[method][k]
        if ref == 0.0:      # metallic floor: Cycles' diffuse colour is 0, so is its diffuse term
            lines.append(f"{k}: Cycles 0, {method} {got:.3g} ({got / glossy_ref:.1e} of Cycles glossy)")
            if got > 1e-4 * glossy_ref:
                bad.append(k)
            continue
        ratio = got / ref
        lim = tol + SIGMAS * rse
        lines.append(f"{k}: Cycles {ref:.5g} (rse {100 * rse:.2f} %), {method} {got:.5g}, ratio {ratio:.4f} "
                     f"(allowed ±{100 * lim:.1f} %)")
        if not abs(ratio - 1.0) <= lim:
            bad.append(k)
    msg = "; ".join(lines)
    print(msg)
    assert not bad, f"{method} misses Cycles on {bad}: {msg}"


@pytest.mark.parametrize("cell", CELLS, ids=cell_id)
def test_brute_force_principled_matches_cycles(cell_renders, cell):
    check_cell(cell_renders(cell), "brute", 0.05)


@pytest.mark.parametrize("cell", CELLS, ids=cell_id)
def test_vsgl_principled_matches_cycles(cell_renders, cell):
    check_cell(cell_renders(cell), "vsgl", 0.10)


# ---------------------------------------------------------------------------------------------
# 2. light exposure and temperature

def vsgl_total(scene, tmp):
    imgs = mr.vsgl_components(scene, tmp, "VSGL")[0]
    out = imgs["diffuse"] + imgs["glossy"]
    assert np.isfinite(out).all() and out.max() > 0
    return out


def cycles_total(scene, tmp, spp):
    """[seed-1, seed-2] images of Cycles' one-bounce diffuse + glossy."""
    halves, _ = mr.cycles_components(scene, tmp, spp)
    return [halves["diffuse"][i] + halves["glossy"][i] for i in (0, 1)]


def test_light_exposure_and_temperature(vsgl_module, tmp_path):
    tmp = str(tmp_path)
    scene = fresh_scene(0.0, 0.5, 1.5, 30.0)
    light = scene.objects["Spot"].data
    energy = light.energy
    light.color = (0.9, 0.75, 1.0)             # non-white: the temperature multiplies the colour
    base = vsgl_total(scene, tmp)

    # exposure e ≡ energy × 2^e
    e = 1.5
    light.exposure = e
    exposed = vsgl_total(scene, tmp)
    light.exposure = 0.0
    light.energy = energy * 2.0 ** e
    scaled = vsgl_total(scene, tmp)
    light.energy = energy
    err = float(np.max(np.abs(exposed - scaled)) / np.max(scaled))
    gain = float(exposed.mean() / base.mean())
    print(f"exposure {e}: max |exposed − energy·2^e| / max = {err:.2e}; mean gain {gain:.6f} (2^e = {2 ** e:.6f})")
    assert err <= 1e-5
    assert abs(gain / 2.0 ** e - 1.0) < 1e-4

    # temperature: × temperature_color per channel
    light.use_temperature = True
    light.temperature = 3000.0
    tc = np.array(light.temperature_color[:3], float)
    assert tc[0] > 1.5 * tc[2]                 # 3000 K is strongly red: a per-channel check
    warm = vsgl_total(scene, tmp)
    want = base * tc
    err_t = float(np.max(np.abs(warm - want)) / np.max(want))
    print(f"temperature 3000 K: temperature_color {np.round(tc, 5)}, VSGL mean ratio per channel "
          f"{np.round(warm.mean(0) / base.mean(0), 5)}, max |T − base·tc| / max = {err_t:.2e}")
    assert err_t <= 2e-4

    # against Cycles: (exposure 1, 3000 K) / (exposure 0, no temperature), per channel
    light.exposure = 1.0
    vs_lit = vsgl_total(scene, tmp)
    cy_lit = cycles_total(scene, tmp, LIGHT_SPP)
    light.exposure = 0.0
    light.use_temperature = False
    cy_base = cycles_total(scene, tmp, LIGHT_SPP)
    r_vsgl = vs_lit.mean(0) / base.mean(0)
    r_cyc = (0.5 * (cy_lit[0] + cy_lit[1])).mean(0) / (0.5 * (cy_base[0] + cy_base[1])).mean(0)
    noise = np.hypot(rse_per_channel(*cy_lit), rse_per_channel(*cy_base))   # uncorrelated bound
    dev = r_vsgl / r_cyc - 1.0
    print(f"exposure 1 + 3000 K over base, per channel: VSGL {np.round(r_vsgl, 4)}, Cycles {np.round(r_cyc, 4)} "
          f"(ratio rse {np.round(100 * noise, 2)} %), expected 2·tc {np.round(2 * tc, 4)}; deviation "
          f"{np.round(100 * dev, 3)} %")
    assert np.all(np.abs(dev) <= 0.05 + SIGMAS * noise)


# ---------------------------------------------------------------------------------------------
# 3. light ray visibility

WALL_METALLIC, WALL_ROUGHNESS = 0.5, 0.5     # half the wall's bounce is glossy, half diffuse


def test_light_visibility_matches_cycles(vsgl_module, tmp_path):
    tmp = str(tmp_path)
    scene = fresh_scene(0.0, 0.5, 1.5, 30.0)   # floor: diffuse and glossy receiver
    wall = scene.objects["Wall"].active_material
    bsdf = next(n for n in wall.node_tree.nodes if n.type == "BSDF_PRINCIPLED")
    bsdf.inputs["Metallic"].default_value = WALL_METALLIC
    bsdf.inputs["Roughness"].default_value = WALL_ROUGHNESS
    bsdf.inputs["Specular IOR Level"].default_value = 0.5
    spot = scene.objects["Spot"]
    res = {}
    for state in ("base", "no glossy", "no diffuse"):
        spot.visible_glossy = state != "no glossy"
        spot.visible_diffuse = state != "no diffuse"
        halves, _ = mr.cycles_components(scene, tmp, LIGHT_SPP)
        brute = mr.vsgl_components(scene, tmp, "REFERENCE", BRUTE_RSM)[0]
        vs = mr.vsgl_components(scene, tmp, "VSGL")[0]
        res[state] = {k: (*mr.cycles_noise(*halves[k])[:2], mr.image_mean(brute[k]), mr.image_mean(vs[k]))
                      for k in COMPONENTS}
    bad = []
    for state in ("no glossy", "no diffuse"):
        for k in COMPONENTS:
            c1, rse1, b1, v1 = res[state][k]
            c0, rse0, b0, v0 = res["base"][k]
            rc, rb, rv = c1 / c0, b1 / b0, v1 / v0
            noise = math.hypot(rse1, rse0)
            dev_b, dev_v = rb / rc - 1.0, rv / rc - 1.0
            print(f"{state:10s} {k:7s}: mean ratio off/on — Cycles {rc:.4f} (rse {100 * noise:.2f} %), "
                  f"brute force {rb:.4f} ({100 * dev_b:+.1f} %), VSGL {rv:.4f} ({100 * dev_v:+.1f} %)")
            # the flag must really matter here, or the comparison could not fail
            assert rc < 0.8, (state, k, rc)
            if abs(dev_b) > 0.05 + SIGMAS * noise:
                bad.append(f"brute force {state} {k}: {rb:.4f} vs Cycles {rc:.4f}")
            if abs(dev_v) > 0.10 + SIGMAS * noise:
                bad.append(f"VSGL {state} {k}: {rv:.4f} vs Cycles {rc:.4f}")
    assert not bad, "; ".join(bad)
