"""The "new user" room (bench/room_scene.py) against Cycles one bounce (real renders).

A spot lights the yellow back wall of a three-walled room with a grey glossy floor and a blue metal
block — every material a Principled BSDF, the settings a new user would pick. Unlike the
material-response scene (tests/blender/test_principled_cycles.py) the bounce light here crosses
the room between several senders and receivers and the block occludes some of it, so this is
the end-to-end check that the engine's defaults land near Cycles on an ordinary scene.

64×36 px. Cycles one bounce (bench/material_response.cycles_components: max bounces 1, clamps 0,
no denoising), 2 seeds × 256 spp; its noise is the relative standard error ``rse`` of the two-seed
mean (material_response.cycles_noise). Per component (diffuse, glossy), image means:

* the brute-force VPL sum (``scene.vsgl.indirect = "REFERENCE"``, RSM 64²) within ±5 % + 3·rse,
* VSGL at the default settings within ±10 % + 3·rse.

relMSE (core.metrics.relmse, ε = 1e-2) of each method's total indirect (diffuse + glossy) against
Cycles' two-seed mean is printed, next to Cycles' own noise floor (relMSE(seed 1, seed 2)/4).

Measured (2 cores; ratio = mean / Cycles mean), with indirect shadows (the default; the brute
force ray casts every pair):

    component  Cycles (rse)        brute force RSM 64²   VSGL defaults
    diffuse    0.03719 (0.21 %)    0.03747  1.008        0.03632  0.977
    glossy     0.008549 (0.24 %)   0.008783 1.027        0.008151 0.953
    relMSE of the total: brute force 5.0e-3, VSGL 8.1e-3 (Cycles noise floor 8.6e-4); ~17 s in all.

Without them (issue 11's state) the brute force was at 1.036 / 1.033 and VSGL at 1.020 / 0.962,
relMSE 8.0e-3 and 1.08e-2: 2.7 % of the brute force's excess was the block's indirect shadow.
The glossy excess left is the floor's reflection of the lit spot, not converged in RSM size at
64² (on 128² the unshadowed brute force's glossy was 0.00861, Cycles' without the block 0.008611).
"""
import os
import sys
import time

import numpy as np
import pytest

bpy = pytest.importorskip("bpy")

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(ROOT, "bench"))
import material_response as mr  # noqa: E402
import room_scene  # noqa: E402

W, H = 64, 36
CYCLES_SPP = 256          # per seed, 2 seeds
BRUTE_RSM = 64
SIGMAS = 3.0
COMPONENTS = mr.COMPONENTS
TOLERANCE = {"brute": 0.05, "vsgl": 0.10}


@pytest.fixture(scope="module")
def room(vsgl_module, tmp_path_factory):
    """Cycles, brute force and VSGL renders of the room, shared by the tests."""
    from bl_ext.user_default.vsgl.vsgl_addon.core.metrics import relmse
    tmp = str(tmp_path_factory.mktemp("room"))
    bpy.ops.wm.read_homefile(use_empty=True)
    scene = room_scene.build_room(W, H)
    if bpy.context.window is not None:
        bpy.context.window.scene = scene
    secs = {}
    halves, secs["cycles"] = mr.cycles_components(scene, tmp, CYCLES_SPP)
    cyc = {k: mr.cycles_noise(*halves[k])[:2] for k in COMPONENTS}
    t = time.perf_counter()
    brute = mr.vsgl_components(scene, tmp, "REFERENCE", BRUTE_RSM)[0]
    secs["brute"] = time.perf_counter() - t
    t = time.perf_counter()
    vs, _, backend, timings = mr.vsgl_components(scene, tmp, "VSGL")
    secs["vsgl"] = time.perf_counter() - t
    for imgs in (brute, vs):
        assert all(np.isfinite(imgs[k]).all() and (imgs[k] >= 0).all() for k in COMPONENTS)
    ref_total = [halves["diffuse"][i] + halves["glossy"][i] for i in (0, 1)]
    ref = 0.5 * (ref_total[0] + ref_total[1])
    res = {"cycles": cyc, "seconds": secs, "backend": backend,
           "brute": {k: mr.image_mean(brute[k]) for k in COMPONENTS},
           "vsgl": {k: mr.image_mean(vs[k]) for k in COMPONENTS},
           "relmse": {"brute": relmse(brute["diffuse"] + brute["glossy"], ref),
                      "vsgl": relmse(vs["diffuse"] + vs["glossy"], ref),
                      "cycles_noise": relmse(*ref_total) / 4.0}}
    print(f"\nroom {W}×{H}: Cycles " + ", ".join(f"{k} {cyc[k][0]:.5g} (rse {100 * cyc[k][1]:.2f} %)"
                                             for k in COMPONENTS)
          + f"; seconds Cycles {secs['cycles']:.1f}, brute force {secs['brute']:.1f}, VSGL {secs['vsgl']:.1f} "
            f"({backend}: {timings})")
    print(f"relMSE of the total indirect vs Cycles: brute force {res['relmse']['brute']:.3e}, "
          f"VSGL {res['relmse']['vsgl']:.3e} (Cycles noise floor {res['relmse']['cycles_noise']:.3e})")
    yield res
    bpy.data.scenes.remove(scene)


def check(res, method):
    lines, bad = [], []
    for k in COMPONENTS:
        ref, rse = res["cycles"][k]
        assert ref > 0, f"Cycles' {k} is empty: the room no longer exercises it"
        got = res[method][k]
        ratio = got / ref
        lim = TOLERANCE[method] + SIGMAS * rse
        lines.append(f"{k}: Cycles {ref:.5g} (rse {100 * rse:.2f} %), {method} {got:.5g}, ratio {ratio:.4f} "
                     f"(allowed ±{100 * lim:.1f} %)")
        if not abs(ratio - 1.0) <= lim:
            bad.append(k)
    msg = "; ".join(lines) + f"; relMSE total {res['relmse'][method]:.3e}"
    print(msg)
    assert not bad, f"{method} misses Cycles on {bad} in the room: {msg}"


def test_brute_force_room_matches_cycles(room):
    check(room, "brute")


def test_vsgl_room_matches_cycles(room):
    check(room, "vsgl")


def test_metal_floor_reflects_the_wall_without_streaks(vsgl_module, tmp_path):
    """The room with its floor made metal (roughness 0.25; issue 15): the floor's reflection of the
    lit wall. With planar VSGLs (the default) the glossy mean is within ±10 % + 3·rse of Cycles and
    the glossy relMSE at most 0.7× that of the paper's balls (pg2015), whose reflection is a row
    of streaks fading before the wall's foot. Measured at 64×36: relMSE 6.6e-3 (planar) against
    1.09e-2 (pg2015), 0.60× (at the bench's 160×90: 0.0038 against 0.0082)."""
    from bl_ext.user_default.vsgl.vsgl_addon.core.metrics import relmse
    scene = room_scene.build_room(W, H, "metal room", floor_metallic=1.0)
    if bpy.context.window is not None:
        bpy.context.window.scene = scene
    tmp = str(tmp_path)
    halves, _ = mr.cycles_components(scene, tmp, CYCLES_SPP)
    ref = 0.5 * (halves["glossy"][0] + halves["glossy"][1])
    ref_mean, rse = mr.cycles_noise(*halves["glossy"])[:2]
    out = {}
    for model in ("planar", "pg2015"):
        scene.vsgl.model = model
        out[model] = mr.vsgl_components(scene, tmp, "VSGL")[0]["glossy"]
        assert np.isfinite(out[model]).all() and (out[model] >= 0).all()
    scene.vsgl.property_unset("model")
    assert scene.vsgl.model == "planar"
    err = {m: relmse(img, ref) for m, img in out.items()}
    ratio = mr.image_mean(out["planar"]) / ref_mean
    print(f"metal floor glossy: planar {ratio:.3f} of Cycles (rse {100 * rse:.2f} %), relMSE planar "
          f"{err['planar']:.3e}, pg2015 {err['pg2015']:.3e}")
    bpy.data.scenes.remove(scene)
    assert abs(ratio - 1.0) <= TOLERANCE["vsgl"] + SIGMAS * rse
    assert err["planar"] <= 0.7 * err["pg2015"]
