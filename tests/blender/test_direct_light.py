"""The VSGL direct path (Direct Light: VSGL, and the Rendered viewport's image): against Cycles'
direct light, the numpy twin, EEVEE's direct pass, and as a new user's first F12."""
import math

import numpy as np
import pytest

bpy = pytest.importorskip("bpy")

from test_engine import read_exr, render_exr, rgb  # noqa: E402
from test_light_units import add_camera, plane, principled  # noqa: E402

W, H = 64, 40


def lit_scene(occluder=False, world_strength=0.0):
    """A floor and a wall lit by a point, a spot, a sun and an area light; optionally a box
    casting shadows; a black (or grey) world."""
    bpy.ops.wm.read_homefile(use_empty=True)
    scene = bpy.data.scenes.new("direct")
    scene.render.resolution_x, scene.render.resolution_y = W, H
    scene.render.resolution_percentage = 100
    world = bpy.data.worlds.new("world")
    bg = world.node_tree.nodes["Background"]
    bg.inputs["Color"].default_value = (0.4, 0.5, 0.7, 1.0)
    bg.inputs["Strength"].default_value = world_strength
    scene.world = world
    glossy = principled("glossy", (0.7, 0.7, 0.7))
    bsdf = glossy.node_tree.nodes["Principled BSDF"]
    bsdf.inputs["Roughness"].default_value = 0.35
    bsdf.inputs["Specular IOR Level"].default_value = 0.5
    plane("Floor", 6.0, (0, 0, 0), (0, 0, 0), glossy, scene)
    plane("Wall", 6.0, (2.5, 0, 3.0), (0, math.radians(-90), 0), principled("red", (0.8, 0.2, 0.1)), scene)
    if occluder:
        plane("Roof", 1.2, (0.3, 0.2, 1.2), (0, 0, 0), principled("grey", (0.5, 0.5, 0.5)), scene)

    def light(kind, location, rotation, energy, **attrs):
        data = bpy.data.lights.new(kind, kind)
        data.energy = energy
        for k, v in attrs.items():
            setattr(data, k, v)
        if hasattr(data, "shadow_soft_size"):
            data.shadow_soft_size = 0.0
        obj = bpy.data.objects.new(kind, data)
        obj.location, obj.rotation_euler = location, rotation
        scene.collection.objects.link(obj)
    light("POINT", (-0.5, -1.0, 2.0), (0, 0, 0), 300.0)
    light("SPOT", (0.0, 1.2, 2.6), (math.radians(20), 0, 0), 500.0, spot_size=math.radians(60), spot_blend=0.2)
    light("SUN", (0, 0, 5), (math.radians(40), 0, math.radians(30)), 1.5, angle=0.0)
    light("AREA", (-1.5, 1.0, 1.8), (math.radians(-30), 0, 0), 150.0, size=0.8)
    return add_camera(scene, (-3.2, -3.6, 3.0), (math.radians(60), 0, math.radians(-42)))


def vsgl_direct(scene, tmp_path, backend="GLSL", name="vsgl"):
    scene.render.engine = "VSGL"
    s = scene.vsgl
    s.direct_source, s.backend, s.rsm_resolution, s.vsgl_count = "VSGL", backend, 128, 32
    render_exr(scene, tmp_path / f"{name}.exr")
    return read_exr(tmp_path / f"{name}.exr")


def test_demo_direct_path_renders_on_both_backends(demo_scene, tmp_path):
    out = {b: vsgl_direct(demo_scene, tmp_path, b, b) for b in ("GLSL", "NUMPY")}
    for exr in out.values():
        d = rgb(exr, "ViewLayer.VSGL Direct")
        c = rgb(exr, "ViewLayer.Combined")
        assert np.all(np.isfinite(c)) and d.max() > 0
        assert np.all(c >= rgb(exr, "ViewLayer.VSGL Indirect") - 1e-4)
    g, n = (rgb(out[b], "ViewLayer.Combined") for b in ("GLSL", "NUMPY"))
    assert np.abs(g - n).mean() < 0.02 * n.mean()


# ---- the Rendered viewport's frame function (viewport.py), headless -----------------------

def camera_view(scene):
    """The View of the scene camera at the render size (what a camera-view viewport sees)."""
    from bl_ext.user_default.vsgl.vsgl_addon.viewport import View
    dg = bpy.context.evaluated_depsgraph_get()
    cam = scene.camera
    r = scene.render
    proj = cam.calc_matrix_camera(dg, x=r.resolution_x, y=r.resolution_y)
    return View(tuple(tuple(row) for row in cam.matrix_world.inverted()), tuple(tuple(row) for row in proj),
                r.resolution_x, r.resolution_y)


def test_viewport_frame_matches_f12_and_refines(vsgl_module, tmp_path):
    from bl_ext.user_default.vsgl.vsgl_addon.gpu.context import call_with_gpu_context
    from bl_ext.user_default.vsgl.vsgl_addon.gpu.textures import download
    from bl_ext.user_default.vsgl.vsgl_addon.properties import frame_settings
    from bl_ext.user_default.vsgl.vsgl_addon.viewport import ViewportSession
    scene = lit_scene(occluder=True, world_strength=0.3)
    f12 = rgb(vsgl_direct(scene, tmp_path), "ViewLayer.Combined")[::-1].reshape(-1, 3)   # rows bottom-up
    session = ViewportSession()
    session.update(bpy.context.evaluated_depsgraph_get(), scene.vsgl.world_samples)
    view = camera_view(scene)
    settings = frame_settings(scene)

    def frames():
        coarse, more0 = session.draw(view, settings, coarse=2)
        size0, step0 = (coarse.width, coarse.height), session.last["step"]
        slices, more1 = 0, True
        while more1 and slices < 100:                              # the refined step, in slices
            fine, more1 = session.draw(view, settings, coarse=2)
            slices += 1
        again, more2 = session.draw(view, settings, coarse=2)       # idle: nothing left to render
        return size0, step0, more0, more1, more2, again is fine, download(fine)
    size0, step0, more0, more1, more2, same, img = call_with_gpu_context(frames)
    assert (size0, step0, more0, more1, more2, same) == ((W // 2, H // 2), 0, True, False, False, True)
    vp = img[:, :3].astype(np.float64)
    assert np.all(np.isfinite(vp)) and vp.mean() > 0.01
    # the viewport's refined image is the F12 render of the same view through the same path
    assert np.abs(vp - f12).mean() < 1e-3 * f12.mean(), np.abs(vp - f12).max()


def test_viewport_reuses_what_did_not_change(vsgl_module):
    from bl_ext.user_default.vsgl.vsgl_addon.gpu.context import call_with_gpu_context
    from bl_ext.user_default.vsgl.vsgl_addon.properties import frame_settings
    from bl_ext.user_default.vsgl.vsgl_addon.viewport import View, ViewportSession, feed_updates
    scene = lit_scene(occluder=True)
    session = ViewportSession()
    session.update(bpy.context.evaluated_depsgraph_get(), scene.vsgl.world_samples)
    view = camera_view(scene)
    settings = frame_settings(scene)
    log = []

    def draw(v):
        call_with_gpu_context(lambda: session.draw(v, settings, coarse=1))
        st = session.last["stats"]
        log.append((st["rsm_faces"], st["rsm_faces_reused"], session.last["sync"]))
    draw(view)
    version = session.version
    m = np.array(view.view_matrix)
    m[0, 3] += 0.3                                     # navigate: the view moves sideways
    draw(View(tuple(map(tuple, m)), view.window_matrix, W, H))
    assert session.version == version                 # navigation re-exported nothing

    def move():
        bpy.data.objects["SPOT"].location.x += 0.2     # one light moves
    feed_updates(session, scene, move)
    draw(view)

    def edit():
        bpy.data.materials["red"].node_tree.nodes["Principled BSDF"].inputs["Base Color"].default_value = \
            (0.1, 0.8, 0.1, 1.0)
    feed_updates(session, scene, edit)
    draw(view)
    (faces, cold, _), (_, nav, _), (_, moved, sync_l), (_, edited, sync_m) = log
    assert cold == 0 and nav == faces                      # navigation: every light view reused
    assert moved == faces - 1 and sync_l["meshes_read"] == 0   # the spot's one face re-rendered
    assert sync_m["materials_recompiled"] == ["red"] and sync_m["meshes_read"] == 0
    assert edited == 0                                     # a bounce colour changed: every view again


def cycles_direct(scene, tmp_path, samples=64):
    """Cycles' direct light at camera receivers: DiffDir·DiffCol + GlossDir·GlossCol."""
    scene.render.engine = "CYCLES"
    c = scene.cycles
    c.device, c.samples, c.seed, c.use_denoising = "CPU", samples, 1, False
    c.max_bounces = c.diffuse_bounces = c.glossy_bounces = 1
    c.sample_clamp_direct = c.sample_clamp_indirect = 0.0
    c.blur_glossy = 0.0
    vl = scene.view_layers[0]
    for p in ("diffuse_direct", "diffuse_color", "glossy_direct", "glossy_color"):
        setattr(vl, f"use_pass_{p}", True)
    render_exr(scene, tmp_path / "cycles.exr")
    exr = read_exr(tmp_path / "cycles.exr")
    return (rgb(exr, "ViewLayer.Diffuse Direct") * rgb(exr, "ViewLayer.Diffuse Color")
            + rgb(exr, "ViewLayer.Glossy Direct") * rgb(exr, "ViewLayer.Glossy Color"))


def relative_error(img, ref):
    """(mean |img − ref| / mean ref, mean img / mean ref) over the frame's pixels."""
    return float(np.abs(img - ref).mean() / ref.mean()), float(img.mean() / ref.mean())


@pytest.mark.parametrize("occluder", [False, True])
def test_direct_matches_cycles_direct(vsgl_module, tmp_path, occluder):
    """Point, spot, sun and area light on a glossy floor and a red wall, with and without a
    shadow caster: the VSGL direct pass against Cycles' direct light (64 spp)."""
    scene = lit_scene(occluder=occluder)
    ref = cycles_direct(scene, tmp_path)
    ours = rgb(vsgl_direct(scene, tmp_path), "ViewLayer.VSGL Direct")
    err, ratio = relative_error(ours, ref)
    print(f"VSGL direct vs Cycles direct (occluder {occluder}): mean |error| {100 * err:.1f} %, "
          f"mean ratio {ratio:.3f}")
    assert abs(ratio - 1.0) < 0.03 and err < 0.06


def eevee_image(scene, tmp_path):
    """EEVEE's image with ray tracing off — what the EEVEE twin adds: direct light, world and
    emission, no indirect light of its own."""
    scene.render.engine = "BLENDER_EEVEE"
    scene.eevee.use_raytracing = False
    scene.eevee.taa_render_samples = 16
    render_exr(scene, tmp_path / "eevee.exr")
    return rgb(read_exr(tmp_path / "eevee.exr"), "ViewLayer.Combined")


def direct_part(exr):
    """VSGL's own counterpart of the twin's image: Combined less the VSGL indirect term."""
    return rgb(exr, "ViewLayer.Combined") - rgb(exr, "ViewLayer.VSGL Indirect")


def default_cube():
    bpy.ops.wm.read_homefile(use_factory_startup=True)
    scene = bpy.context.scene
    scene.render.resolution_x, scene.render.resolution_y, scene.render.resolution_percentage = 64, 36, 100
    return scene


def test_default_cube_first_f12_is_a_whole_image(vsgl_module, tmp_path, capfd):
    """A new user: the default cube, VSGL picked from the dropdown, F12 — no twin set up."""
    scene = default_cube()
    scene.render.engine = "VSGL"
    render_exr(scene, tmp_path / "first.exr")
    out = capfd.readouterr().out
    ours = rgb(read_exr(tmp_path / "first.exr"), "ViewLayer.Combined")
    ref = eevee_image(scene, tmp_path)
    err, ratio = relative_error(ours, ref)
    print(f"default cube, first F12: mean {ours.mean():.4f} (EEVEE {ref.mean():.4f}), "
          f"mean |VSGL − EEVEE| {100 * err:.1f} %")
    assert "VSGL drew the direct light itself" in out
    assert abs(ratio - 1.0) < 0.05 and err < 0.10


@pytest.mark.slow
@pytest.mark.parametrize("which", ["default cube", "lit scene"])
def test_direct_path_against_eevee_direct(vsgl_module, tmp_path, which):
    """The VSGL direct path against what the EEVEE twin would add (EEVEE, ray tracing off): the
    difference measured, and bounded."""
    scene = default_cube() if which == "default cube" else lit_scene(occluder=True, world_strength=0.3)
    ours = direct_part(vsgl_direct(scene, tmp_path))
    ref = eevee_image(scene, tmp_path)
    err, ratio = relative_error(ours, ref)
    print(f"VSGL direct path vs EEVEE ({which}): mean |error| {100 * err:.1f} %, mean ratio {ratio:.3f}")
    assert abs(ratio - 1.0) < 0.05 and err < 0.10
