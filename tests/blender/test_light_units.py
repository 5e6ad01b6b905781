"""Light units and RSM flux against Cycles one-bounce indirect on an unoccluded scene.

A spot light (radius 0, no soft falloff) lights a red Lambert wall; a white Lambert floor sees it
with nothing in between. Cycles with ``max_bounces = 1``, indirect clamp 0, filter glossy 0, world
black gives the floor's one-bounce diffuse term ``DiffInd·DiffCol``. The brute-force VPL render
(every RSM texel, same RSM) must match it — that checks the spot's intensity P/(4π) W/sr, its cone,
the texel solid angles and the Lambert VPLs together — and the VSGL render is compared the same way.

Measured (48×32 px, Cycles 2 × 128 samples, RSM 64²; relMSE ε = 1e-2, top 0.01 % dropped, pixels
below 2 % of the 99th-percentile Cycles value excluded): brute force 0.0056 — the level of Cycles'
own noise, 0.0058 (a quarter of the relMSE between its two 128-sample halves) — and VSGL
(importance, 64) 0.0148. Asserted: brute force < 0.02, VSGL < 0.04; a wrong unit (e.g. a 4π or a
missing cos³ texel factor) gives relMSE ≫ 1.
"""
import math

import numpy as np
import pytest

bpy = pytest.importorskip("bpy")

from test_engine import read_exr, render_exr, rgb  # noqa: E402

W, H = 48, 32


def principled(name, color):
    mat = bpy.data.materials.new(name)
    bsdf = mat.node_tree.nodes["Principled BSDF"]
    bsdf.inputs["Base Color"].default_value = (*color, 1.0)
    bsdf.inputs["Roughness"].default_value = 1.0
    bsdf.inputs["Specular IOR Level"].default_value = 0.0
    return mat


def plane(name, size, location, rotation, mat, scene):
    mesh = bpy.data.meshes.new(name)
    s = size / 2
    mesh.from_pydata([(-s, -s, 0), (s, -s, 0), (s, s, 0), (-s, s, 0)], [], [(0, 1, 2, 3)])
    mesh.materials.append(mat)
    obj = bpy.data.objects.new(name, mesh)
    obj.location, obj.rotation_euler = location, rotation
    scene.collection.objects.link(obj)


def black_scene(name, width=W, height=H):
    """A new empty scene ``width × height`` under a black world, in a fresh empty file."""
    bpy.ops.wm.read_homefile(use_empty=True)
    scene = bpy.data.scenes.new(name)
    scene.render.resolution_x, scene.render.resolution_y = width, height
    scene.render.resolution_percentage = 100
    world = bpy.data.worlds.new("black")
    world.node_tree.nodes["Background"].inputs["Strength"].default_value = 0.0
    scene.world = world
    return scene


def unoccluded_scene():
    scene = black_scene("units")
    plane("Floor", 4.0, (0, 0, 0), (0, 0, 0), principled("white", (0.8, 0.8, 0.8)), scene)
    plane("Wall", 4.0, (2.0, 0, 2.0), (0, math.radians(-90), 0), principled("red", (0.8, 0.2, 0.1)), scene)
    light = bpy.data.lights.new("Spot", "SPOT")
    light.energy = 1000.0
    light.spot_size = math.radians(50)
    light.spot_blend = 0.0
    light.shadow_soft_size = 0.0
    light.use_soft_falloff = False
    lo = bpy.data.objects.new("Spot", light)
    lo.location = (0.0, 0.0, 2.2)
    lo.rotation_euler = (0.0, math.radians(-90), 0.0)   # −Z turned to +X: at the wall
    scene.collection.objects.link(lo)
    return add_camera(scene, (-1.6, -2.6, 2.6), (math.radians(58), 0, math.radians(-32)))


def add_camera(scene, location, rotation):
    """The scene's camera at ``location``/``rotation``, the scene made the window's; the scene."""
    cam = bpy.data.objects.new("Cam", bpy.data.cameras.new("Cam"))
    cam.location, cam.rotation_euler = location, rotation
    scene.collection.objects.link(cam)
    scene.camera = cam
    if bpy.context.window is not None:
        bpy.context.window.scene = scene
    return scene


def relmse_masked(img, ref, mask):
    from bl_ext.user_default.vsgl.vsgl_addon.core.metrics import relmse
    return relmse(img[mask], ref[mask])


def cycles_indirect(scene, tmp_path, seed, samples):
    scene.render.engine = "CYCLES"
    c = scene.cycles
    c.device = "CPU"
    c.samples = samples
    c.seed = seed
    c.use_denoising = False
    c.max_bounces = c.diffuse_bounces = c.glossy_bounces = 1
    c.transmission_bounces = c.volume_bounces = c.transparent_max_bounces = 0
    c.sample_clamp_direct = c.sample_clamp_indirect = 0.0
    c.blur_glossy = 0.0
    c.caustics_reflective = c.caustics_refractive = False
    vl = scene.view_layers[0]
    vl.use_pass_diffuse_indirect = vl.use_pass_diffuse_color = True
    render_exr(scene, tmp_path / f"cycles{seed}.exr")
    exr = read_exr(tmp_path / f"cycles{seed}.exr")
    # Blender 5 names the passes in full in a multilayer EXR
    return rgb(exr, "ViewLayer.Diffuse Indirect") * rgb(exr, "ViewLayer.Diffuse Color")


def vsgl_indirect(scene, tmp_path, indirect):
    scene.render.engine = "VSGL"
    s = scene.vsgl
    s.direct_source, s.indirect, s.rsm_resolution, s.vsgl_count = "NONE", indirect, 64, 64
    render_exr(scene, tmp_path / f"{indirect}.exr")
    return rgb(read_exr(tmp_path / f"{indirect}.exr"), "ViewLayer.VSGL Indirect")


def test_brute_force_and_vsgl_match_cycles_one_bounce(vsgl_module, tmp_path):
    scene = unoccluded_scene()
    ref_a = cycles_indirect(scene, tmp_path, 1, 128)
    ref_b = cycles_indirect(scene, tmp_path, 2, 128)
    ref = 0.5 * (ref_a + ref_b)
    lum = ref.mean(-1)
    mask = lum > 0.02 * np.percentile(lum, 99)
    assert mask.sum() > 0.3 * mask.size
    brute = vsgl_indirect(scene, tmp_path, "REFERENCE")
    vs = vsgl_indirect(scene, tmp_path, "VSGL")
    noise = relmse_masked(ref_a, ref_b, mask) / 4   # noise of the 256-sample mean
    e_brute = relmse_masked(brute, ref, mask)
    e_vsgl = relmse_masked(vs, ref, mask)
    print(f"relMSE vs Cycles: brute force {e_brute:.4f}, VSGL {e_vsgl:.4f}, Cycles noise {noise:.4f}")
    assert np.isfinite(brute).all() and np.isfinite(vs).all()
    assert e_brute < 0.02
    assert e_vsgl < 0.04
