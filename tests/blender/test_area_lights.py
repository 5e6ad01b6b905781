"""Area lights, emissive surfaces and the world as bounce sources, against Cycles one bounce.

Scenes: bench/area_scenes.py (``wall_floor``: a white floor and a red wall lit by an area emitter
facing the wall, nothing occluding; ``near_field``: a 2 m light 0.4 m over the floor next to a
wall; ``cornell``: the box lit by its emissive ceiling quad, and by a spot for the baseline) and
bench/world_bounce.py (``exterior``: ground and buildings under a constant sky, no sun).
Cycles: bench/material_response.cycles_components (max bounces 1, clamps 0), 2 seeds; its
noise is the relative standard error ``rse`` of the two-seed mean. Asserted per scene: the
image means of the brute-force VPL sum (``indirect = REFERENCE``, RSM 32², ray-cast shadows) within
±3 % + 3·rse of Cycles, VSGL at the defaults within ±5 % + 3·rse — a wrong unit, area formula,
spread normalisation or side gives ≫ 10 %. Measured numbers: docs/area_lights.md
(``python bench/area_lights.py``).
"""
import math
import os
import sys

import numpy as np
import pytest

bpy = pytest.importorskip("bpy")

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(ROOT, "bench"))
import area_scenes  # noqa: E402
import material_response as mr  # noqa: E402
import world_bounce  # noqa: E402

W, H = 48, 27
SPP = 128
BRUTE_RSM = 32
SIGMAS = 3.0

CASES = {
    "square": ("wall_floor", "area", {}),
    "rectangle": ("wall_floor", "area", {"shape": "RECTANGLE", "size": 1.2, "size_y": 0.5}),
    "disk": ("wall_floor", "area", {"shape": "DISK"}),
    "ellipse": ("wall_floor", "area", {"shape": "ELLIPSE", "size": 1.2, "size_y": 0.5}),
    "not_normalized": ("wall_floor", "area", {"normalize": False, "energy": 100.0}),
    "spread": ("wall_floor", "area", {"shape": "DISK", "spread": 1.2}),
    "facing_away": ("wall_floor", "area", {"rotation": (0.0, math.radians(90.0), 0.0)}),
    "near_field": ("near_field", "area", {}),
    "emission": ("wall_floor", "emissive", {}),
    "emission_one_sided": ("wall_floor", "emissive", {"one_sided": True}),
    "principled_emission": ("wall_floor", "principled", {}),
    "textured_emission": ("wall_floor", "textured", {}),
}


def build(case):
    kind, source, kw = CASES[case]
    bpy.ops.wm.read_homefile(use_empty=True)
    scene = getattr(area_scenes, kind)(W, H, source, **kw)
    if bpy.context.window is not None:
        bpy.context.window.scene = scene
    return scene


def means(tmp, scene, brute=True):
    halves, _ = mr.cycles_components(scene, tmp, SPP)
    cyc = {k: mr.cycles_noise(*halves[k])[:2] for k in mr.COMPONENTS}
    out = {"cycles": cyc}
    if brute:
        out["brute"] = mr.vsgl_components(scene, tmp, "REFERENCE", BRUTE_RSM)[0]
    out["vsgl"] = mr.vsgl_components(scene, tmp, "VSGL")[0]
    return out


def check(res, method, tolerance):
    img = res[method]
    assert all(np.isfinite(img[k]).all() and (img[k] >= 0).all() for k in mr.COMPONENTS)
    ref, rse = res["cycles"]["diffuse"]
    assert ref > 0, "Cycles' diffuse indirect is empty: the scene no longer exercises the source"
    ratio = mr.image_mean(img["diffuse"]) / ref
    print(f"{method}: diffuse mean / Cycles {ratio:.4f} (rse {100 * rse:.2f} %)")
    assert abs(ratio - 1.0) <= tolerance + SIGMAS * rse


@pytest.mark.parametrize("case", list(CASES))
def test_area_emitter_matches_cycles(vsgl_module, tmp_path, case):
    res = means(str(tmp_path), build(case))
    check(res, "brute", 0.03)
    check(res, "vsgl", 0.05)


def test_emissive_patch_message_and_weak_rule(vsgl_module, tmp_path, capfd):
    """A faint emissive quad beside a strong area light carries < 1 % of the power: skipped, said."""
    scene = build("square")
    area_scenes.emissive_plane(scene.collection, "Faint", (0.0, 1.5, 1.0), 0.2, 0.05)
    scene.render.engine = "VSGL"
    scene.vsgl.direct_source = "NONE"
    from run import render_to_exr
    render_to_exr(scene, str(tmp_path / "f.exr"))
    out = capfd.readouterr().out
    assert "skipped 2 weak emissive patch(es)" in out, out     # its front and back


def test_cornell_box_by_its_emissive_quad(vsgl_module, tmp_path):
    """The box lit by its two-sided emissive quad: within 1.5× the relMSE of the same box under a
    spot (both at the defaults; measured 0.025 against 0.10), and its mean within ±20 % of
    Cycles' (measured 0.84: the visibility maps' over-shadowing, 0.90 under the spot, and the
    thin ring of ceiling the quad's back lights through the 1 cm gap, docs/area_lights.md)."""
    from bl_ext.user_default.vsgl.vsgl_addon.core.metrics import relmse
    err = {}
    for source in ("emissive", "spot"):
        bpy.ops.wm.read_homefile(use_empty=True)
        scene = area_scenes.cornell(48, 48, source)
        if bpy.context.window is not None:
            bpy.context.window.scene = scene
        halves, _ = mr.cycles_components(scene, str(tmp_path), 256)
        ref = 0.5 * (halves["diffuse"][0] + halves["diffuse"][1])
        vs = mr.vsgl_components(scene, str(tmp_path), "VSGL")[0]["diffuse"]
        err[source] = relmse(vs, ref)
        if source == "emissive":
            ratio = vs.mean() / ref.mean()
            print(f"Cornell box, emissive quad: VSGL mean / Cycles {ratio:.4f}")
            assert abs(ratio - 1.0) <= 0.20
    print(f"relMSE vs Cycles: emissive quad {err['emissive']:.4f}, spot {err['spot']:.4f}")
    assert err["emissive"] <= 1.5 * err["spot"]


def exterior(world=None):
    bpy.ops.wm.read_homefile(use_empty=True)
    scene, sun, sky, bg = world_bounce.build("exterior", 64, 36)
    world_bounce.configure(scene, sun, sky, bg, "c")       # the sky alone, no sun
    if world is not None:
        world(scene, bg)
    if bpy.context.window is not None:
        bpy.context.window.scene = scene
    return scene


def hdri(scene, bg):
    """An equirectangular sky: a horizon-to-zenith gradient and a bright patch at 30° elevation."""
    w, h = 64, 32
    img = bpy.data.images.new("vsgl test sky", w, h, float_buffer=True)
    v = (np.arange(h) + 0.5) / h
    px = np.zeros((h, w, 4), np.float32)
    px[..., 0], px[..., 1], px[..., 2], px[..., 3] = 0.3, 0.45, 0.9, 1.0
    px[..., :3] *= np.clip(2.0 * v - 0.6, 0.05, None)[:, None, None]
    px[20:23, 10:14, :3] = 40.0
    img.pixels.foreach_set(px.ravel())
    img.pack()
    tex = scene.world.node_tree.nodes.new("ShaderNodeTexEnvironment")
    tex.image = img
    scene.world.node_tree.links.new(tex.outputs["Color"], bg.inputs["Color"])


@pytest.mark.parametrize("world", ["constant", "hdri"])
def test_world_bounce_matches_cycles(vsgl_module, tmp_path, world):
    """The sky lighting the ground and buildings: the world's 8 suns in the brute force match
    Cycles' world bounce; VSGL is within its sun path's accuracy (docs/area_lights.md, ±25 %)."""
    scene = exterior(hdri if world == "hdri" else None)
    res = means(str(tmp_path), scene)
    check(res, "brute", 0.05)
    check(res, "vsgl", 0.25)
    scene.vsgl.world_bounce = False
    off = mr.vsgl_components(scene, str(tmp_path), "VSGL")[0]["diffuse"]
    assert off.max() == 0.0


@pytest.mark.parametrize("case", ["square", "spread", "textured_emission"])
def test_backends_agree_on_area_emitters(vsgl_module, tmp_path, case):
    """The GLSL VPL kernel's area law (near-field rectangle, spread, contact shadow) against the
    numpy one (core/lights.area_texel_flux), through the whole frame."""
    scene = build(case)
    out = {}
    for backend in ("NUMPY", "GLSL"):
        scene.vsgl.backend = backend
        img = mr.vsgl_components(scene, str(tmp_path), "VSGL")[0]
        out[backend] = img["diffuse"] + img["glossy"]
    diff = np.linalg.norm(out["GLSL"] - out["NUMPY"]) / np.linalg.norm(out["NUMPY"])
    print(f"{case}: GLSL vs numpy relative L2 {diff:.2e}")
    assert np.abs(out["NUMPY"]).max() > 0 and diff < 2e-3
