"""The camera and the world as VSGL reads them (issue 26): a scaled camera renders as Blender and
Cycles render it (the object's scale is dropped); an 8-bit sRGB environment image is scene-linear
radiance, its Mapping node's Z rotation turns it as in Cycles; the world's suns are kept by
content between exports. Oracles: Cycles' Depth and background, the IEC 61966-2-1 sRGB decode,
the same image saved as a float EXR, and a fresh computation of the suns."""
import math

import numpy as np
import pytest

bpy = pytest.importorskip("bpy")

from test_render_settings import NO_HIT, depth_normal, render_layer, vsgl_only  # noqa: E402


# ------------------------------------------------------------------ scaled camera

@pytest.mark.parametrize("case", ["perspective", "orthographic", "non-uniform"])
def test_scaled_camera_renders_as_unscaled(demo_scene, tmp_path, case):
    """Blender and Cycles place the camera by its rotation and location only (Cycles
    blender/camera.cpp: transform_clear_scale): a scale of 2 (or 0.5, 2, 3) changes no pass, and
    the Depth pass is Cycles' Depth of the scaled camera."""
    scene = vsgl_only(demo_scene)
    cam = scene.camera
    if case == "orthographic":
        cam.data.type, cam.data.ortho_scale = "ORTHO", 9.0
    plain = render_layer(scene, tmp_path / "plain.exr")
    cam.scale = (0.5, 2.0, 3.0) if case == "non-uniform" else (2.0, 2.0, 2.0)
    scaled = render_layer(scene, tmp_path / "scaled.exr")
    assert plain["VSGL Indirect"].max() > 0
    for name in ("Depth", "Normal", "VSGL Indirect", "VSGL Diffuse", "VSGL Glossy"):
        assert np.allclose(scaled[name], plain[name], rtol=1e-3, atol=1e-5), name
    cz, _ = depth_normal(scene, "CYCLES", tmp_path)
    vz = scaled["Depth"][..., 0]
    hit_v, hit_c = vz < NO_HIT, cz < NO_HIT
    assert 0 < hit_c.sum() < hit_c.size
    assert np.sum(hit_v != hit_c) <= 1           # a silhouette pixel centre may graze an edge
    both = hit_v & hit_c
    assert np.all(np.abs(vz[both] - cz[both]) <= 1e-3 * cz[both])


# ------------------------------------------------------------------ environment images

def _vsgl():
    from bl_ext.user_default.vsgl.vsgl_addon.scene import cache, export, world
    return cache, export, world


def srgb_decode(v):
    """IEC 61966-2-1's sRGB → linear, float64 (the independent truth of the decode)."""
    return np.where(v <= 0.04045, v / 12.92, ((v + 0.055) / 1.055) ** 2.4)


def saved_image(tmp_path, name, rgb, fmt):
    """``rgb`` (h, w, 3; rows bottom-up) written to ``name`` as an 8-bit PNG or a float EXR and
    loaded back as Blender loads a file (PNG: colour space sRGB; EXR: scene linear)."""
    h, w = rgb.shape[:2]
    img = bpy.data.images.new(name, w, h, alpha=False, float_buffer=fmt == "OPEN_EXR")
    img.pixels.foreach_set(np.concatenate([rgb, np.ones((h, w, 1))], -1).astype(np.float32).ravel())
    path = str(tmp_path / (name + (".exr" if fmt == "OPEN_EXR" else ".png")))
    img.filepath_raw, img.file_format = path, fmt
    img.save()
    bpy.data.images.remove(img)
    return bpy.data.images.load(path)


def env_world(scene, image, strength=1.0):
    """The scene's world: an Environment Texture of ``image`` × ``strength``; its node tree."""
    world = bpy.data.worlds.new("Env World")
    tree = world.node_tree
    env = tree.nodes.new("ShaderNodeTexEnvironment")
    env.image = image
    bg = tree.nodes["Background"]
    tree.links.new(env.outputs["Color"], bg.inputs["Color"])
    bg.inputs["Strength"].default_value = strength
    scene.world = world
    return tree


def mapped(tree, vector_type="POINT", rotation=(0.0, 0.0, 0.0), source="Generated", **inputs):
    """A Texture Coordinate → Mapping chain into the Environment Texture's Vector; the Mapping node."""
    env = tree.nodes["Environment Texture"]
    coord = tree.nodes.new("ShaderNodeTexCoord")
    m = tree.nodes.new("ShaderNodeMapping")
    m.vector_type = vector_type
    m.inputs["Rotation"].default_value = rotation
    for k, v in inputs.items():
        m.inputs[k].default_value = v
    tree.links.new(coord.outputs[source], m.inputs["Vector"])
    tree.links.new(m.outputs["Vector"], env.inputs["Vector"])
    return m


def snapshot(scene, cache=None, world_samples=0):
    _, export, _ = _vsgl()
    return export.export_scene(bpy.context.evaluated_depsgraph_get(), 32, 18, None, world_samples,
                               cache=cache, world=True)


def byte_ramp(w=64, h=32):
    """Every 8-bit level across a 64×32 map: level (4·col + 3·row) mod 256 per channel, offset."""
    col, row = np.meshgrid(np.arange(w), np.arange(h))
    levels = np.stack([(4 * col + 3 * row + k * 85) % 256 for k in range(3)], -1)
    return levels / 255.0


def test_srgb_environment_is_scene_linear(demo_scene, tmp_path):
    """An 8-bit sRGB PNG environment is the radiance Cycles reads: its levels decoded (0.5 grey →
    0.214), equal to the same radiance saved as a float EXR, × Strength."""
    levels = byte_ramp()
    env_world(demo_scene, saved_image(tmp_path, "ramp", levels, "PNG"), strength=1.5)
    got = snapshot(demo_scene).world
    assert got.shape == (32, 64, 3)
    assert np.allclose(got, 1.5 * srgb_decode(levels), rtol=1e-5, atol=1e-7)
    env_world(demo_scene, saved_image(tmp_path, "ramp_linear", srgb_decode(levels), "OPEN_EXR"), strength=1.5)
    # Blender's EXR save and load pass through OCIO: ~4e-5 of rounding
    assert np.allclose(got, snapshot(demo_scene).world, rtol=2e-4, atol=1e-6)


def background_scene(tmp_path, rotation, vector_type):
    """An empty scene whose camera sees the sky: an 8-bit sRGB environment of smooth colour
    bands (128×64), turned by a Mapping node's Z rotation."""
    bpy.ops.wm.read_homefile(use_empty=True)
    scene = bpy.data.scenes.new("sky")
    scene.render.resolution_x, scene.render.resolution_y = 32, 18
    scene.render.resolution_percentage = 100
    u, v = np.meshgrid((np.arange(128) + 0.5) / 128, (np.arange(64) + 0.5) / 64)
    bands = np.stack([0.5 + 0.4 * np.cos(2 * np.pi * u), 0.5 + 0.4 * np.sin(2 * np.pi * u),
                      0.3 + 0.5 * v], -1)
    tree = env_world(scene, saved_image(tmp_path, "bands", bands, "PNG"))
    mapped(tree, vector_type, (0.0, 0.0, math.radians(rotation)))
    cam = bpy.data.objects.new("Cam", bpy.data.cameras.new("Cam"))
    cam.rotation_euler = (math.radians(80), 0.0, math.radians(-30))
    cam.data.lens = 20
    scene.collection.objects.link(cam)
    scene.camera = cam
    if bpy.context.window is not None:
        bpy.context.window.scene = scene
    return scene


@pytest.mark.parametrize("rotation,vector_type", [(37.0, "POINT"), (-115.0, "TEXTURE")])
def test_turned_srgb_environment_matches_cycles_background(vsgl_module, tmp_path, rotation, vector_type):
    """The background VSGL draws (Direct Light: VSGL) is Cycles' at the pixel centres: the 8-bit
    sRGB map decoded, turned as Cycles turns it (a Z rotation of a Point or Texture mapping)."""
    from test_engine import read_exr, render_exr, rgb
    scene = background_scene(tmp_path, rotation, vector_type)
    c = scene.cycles
    scene.render.engine = "CYCLES"
    c.device, c.samples, c.use_denoising = "CPU", 1, False
    c.pixel_filter_type, c.filter_width = "BOX", 0.01
    render_exr(scene, tmp_path / "cycles.exr")
    want = rgb(read_exr(tmp_path / "cycles.exr"), "ViewLayer.Combined")
    scene.render.engine = "VSGL"
    scene.vsgl.direct_source = "VSGL"
    render_exr(scene, tmp_path / "vsgl.exr")
    got = rgb(read_exr(tmp_path / "vsgl.exr"), "ViewLayer.Combined")
    # VSGL's background takes the nearest texel, Cycles interpolates: the bands change ≤ 2 % a texel
    err = np.abs(got - want).mean() / want.mean()
    assert err < 0.02, err


@pytest.mark.parametrize("edit,part", [
    (lambda t: mapped(t, rotation=(0.3, 0.0, 1.0)), "X/Y rotation"),
    (lambda t: mapped(t, Location=(0.0, 0.0, 1.0)), "location"),
    (lambda t: mapped(t, Scale=(1.0, 2.0, 1.0)), "scale"),
    (lambda t: mapped(t, source="Normal"), "Normal"),
    (lambda t: t.links.new(t.nodes.new("ShaderNodeVectorMath").outputs["Vector"],
                           t.nodes["Environment Texture"].inputs["Vector"]), "Vector Math"),
])
def test_unread_environment_vector_warns(demo_scene, tmp_path, edit, part):
    """What VSGL does not apply of the Environment Texture's Vector input is said once, naming the
    world and the node."""
    tree = env_world(demo_scene, saved_image(tmp_path, "ramp", byte_ramp(), "PNG"))
    edit(tree)
    notes = [w for w in snapshot(demo_scene).warnings if "Env World" in w]
    assert len(notes) == 1 and part in notes[0], notes
    assert ("Mapping" if part != "Vector Math" else "Vector Math") in notes[0]


# ------------------------------------------------------------------ the world kept between exports

def test_world_suns_are_made_once_per_world(demo_scene, tmp_path, monkeypatch):
    """A second export of the same world makes neither its suns nor its map again (an F12
    animation's frames, a viewport's redraws share the scene cache); what it returns equals a
    fresh export's; a changed strength makes them again."""
    cache_mod, _, world = _vsgl()
    tree = env_world(demo_scene, saved_image(tmp_path, "ramp", byte_ramp(), "PNG"), strength=2.0)
    calls = []
    fresh_suns = world.world_suns
    monkeypatch.setattr(world, "world_suns", lambda *a: calls.append(a) or fresh_suns(*a))
    cache = cache_mod.SceneCache()
    first, second = snapshot(demo_scene, cache, 8), snapshot(demo_scene, cache, 8)
    assert len(calls) == 1
    assert second.world is first.world and second.world_key == first.world_key
    fresh = snapshot(demo_scene, None, 8)
    assert len(calls) == 2
    suns = [[s for s in snap.lights if s.get("world")] for snap in (second, fresh)]
    assert len(suns[0]) == len(suns[1]) == 8
    for a, b in zip(*suns):
        assert a.keys() == b.keys() and all(np.array_equal(a[k], b[k]) for k in a)
    assert np.array_equal(second.world, fresh.world)
    tree.nodes["Background"].inputs["Strength"].default_value = 3.0
    third = snapshot(demo_scene, cache, 8)
    assert len(calls) == 3 and np.allclose(third.world, 1.5 * first.world)
