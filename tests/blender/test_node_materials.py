"""Compiled node materials against Cycles (Blender as the oracle): the camera G-buffer's diffuse
albedo, glossy albedo and shading normal against Cycles' Diffuse Color, Glossy Color and Normal
passes of the same view (one sample at each pixel's centre), and raw node values shown through a
Diffuse BSDF against Diffuse Color (tests/blender/node_suite.py; the table of every cell's error
is docs/node_materials.md, ``python bench/node_materials.py``).

Measured (max abs error over each cell's inner pixels): every exact cell ≤ 5e-4 in albedo and
value, ≤ 2e-3 in glossy albedo (the Principled tables' interpolation), normals ≤ 0.02°; the
tangent-space normal map 0.53° (interpolated mikktspace tangents), Bump 0.02° on a smooth height
(in a group too) and 0.63° on noise 1–3 px wide (the sample positions' 7e-5 shift times its
slope); before Bump took Cycles' differentials it was 1.7° and 5.4°; the Mix Shader of a
diffuse and a metal 0.12 (one Principled BSDF cannot hold two base colours: the stated
approximation, measured so a change shows).
"""
import importlib

import numpy as np
import pytest

bpy = pytest.importorskip("bpy")

import node_suite  # noqa: E402
from test_operators import exported  # noqa: E402

#: per shader cell: (albedo, glossy albedo, normal °) max abs error allowed; default EXACT
EXACT = (2e-3, 4e-3, 0.1)
SHADER_TOL = {"Mix Shader diffuse+metal 0.3": (0.15, 0.15, 0.1), "Bump (noise, pixel-scale detail)": (2e-3, 4e-3, 1.5),
              "Normal Map tangent": (2e-3, 5e-3, 1.0)}
VALUE_TOL = 2e-3
#: outputs with edges (mortar, checker squares): a pixel whose centre the raster and Cycles see on
#: either side of an edge (their sample positions differ by ~7e-5 in object space,
#: tests/blender/test_node_textures.py) is off by the step (scales chosen so that no edge runs
#: along pixel centres); at most 3 % of pixels may be
EDGES = {"Brick": 0.03, "Checker": 0.03}


@pytest.fixture(scope="module")
def shader_errors(vsgl_module, tmp_path_factory):
    return node_suite.measure("shaders", tmp_path_factory.mktemp("shaders"))


@pytest.fixture(scope="module")
def value_errors(vsgl_module, tmp_path_factory):
    return node_suite.measure("values", tmp_path_factory.mktemp("values"))


def test_shader_nodes_match_cycles_passes(shader_errors):
    bad = []
    for name, e in shader_errors:
        tol = SHADER_TOL.get(name, EXACT)
        print(f"{name:36s} albedo {e['albedo'][0]:.2e} gloss {e['gloss'][0]:.2e} normal {e['normal'][0]:.3f}° (mean {e['normal'][1]:.3f}°)")
        assert e["pixels"] > 50, name
        if not (e["albedo"][0] <= tol[0] and e["gloss"][0] <= tol[1] and e["normal"][0] <= tol[2]):
            bad.append((name, e))
    assert not bad, bad


def test_input_and_image_nodes_match_cycles(value_errors):
    bad = []
    for name, e in value_errors:
        print(f"{name:44s} {e['value'][0]:.2e} ({100 * e['over_1e-3']:.1f} % over 1e-3)")
        assert e["pixels"] > 50, name
        if name in EDGES:
            if not e["over_1e-3"] <= EDGES[name]:
                bad.append((name, e))
        elif not e["value"][0] <= VALUE_TOL:
            bad.append((name, e))
    assert not bad, bad


def _raster():
    return importlib.import_module("bl_ext.user_default.vsgl.vsgl_addon.gpu.raster")


def test_shaders_compile_once_and_again_when_the_tree_changes(vsgl_module, tmp_path):
    scene = node_suite.build("shaders")
    exported(scene, tmp_path)
    n = len(_raster()._SHADERS)
    exported(scene, tmp_path)                # a second frame: nothing compiles
    assert len(_raster()._SHADERS) == n
    mat = bpy.data.materials["Shader00"]
    mat.node_tree.nodes["Principled BSDF"].inputs["Roughness"].default_value = 0.77
    _, gbuf, _ = exported(scene, tmp_path)   # the edited tree compiles, once: its two variants
    assert len(_raster()._SHADERS) == n + 2  # (the shading factors and the raw inputs export reads)
    assert np.isclose(gbuf.material.roughness[gbuf.valid], 0.77, atol=1e-6).any()


def test_rsm_texels_see_the_compiled_material(vsgl_module, tmp_path):
    """The light's RSM evaluates the same node tree: a textured base colour shows in its albedo."""
    scene = node_suite.build("values")
    _, _, rsms = exported(scene, tmp_path)
    alb = np.concatenate([r.albedo[r.valid] for r in rsms])
    # image and coordinate cells give the RSM texels many different colours (one per texel class)
    assert len(np.unique(np.round(alb, 3), axis=0)) > 100


def _mods(name):
    return importlib.import_module(f"bl_ext.user_default.vsgl.vsgl_addon.{name}")


def _snapshot(scene):
    w, h = scene.render.resolution_x, scene.render.resolution_y
    with bpy.context.temp_override(scene=scene):
        return _mods("scene.export").export_scene(bpy.context.evaluated_depsgraph_get(), w, h)


def test_unknown_nodes_are_named_once_with_their_material(vsgl_module):
    """A Toon BSDF (no form: a diffuse surface of its colour) and a Wireframe (its default 0),
    each used twice: one warning naming the material and both node types, once each."""
    def build(t):
        lp = t.nodes.new("ShaderNodeWireframe")
        toon = _new_toon(t, lp)
        mix = t.nodes.new("ShaderNodeMixShader")
        t.links.new(lp.outputs["Fac"], mix.inputs["Fac"])
        t.links.new(toon.outputs[0], mix.inputs[1])
        t.links.new(toon.outputs[0], mix.inputs[2])
        return mix.outputs[0]
    scene = node_suite.nh.shader_scene([build])
    warnings = [w for w in _snapshot(scene).warnings if "do not evaluate" in w or "does not evaluate" in w]
    assert len(warnings) == 1, warnings
    w = warnings[0]
    assert "Shader00" in w and w.count("ShaderNodeBsdfToon") == 1 and w.count("ShaderNodeWireframe") == 1


def _new_toon(t, lp):
    toon = t.nodes.new("ShaderNodeBsdfToon")
    toon.inputs["Color"].default_value = (0.2, 0.4, 0.6, 1.0)
    return toon


def test_unknown_shader_is_a_diffuse_surface_of_its_colour(vsgl_module, tmp_path):
    scene = node_suite.nh.shader_scene([lambda t: _new_toon(t, None).outputs[0]])
    _, gbuf, _ = exported(scene, tmp_path)
    np.testing.assert_allclose(gbuf.material.base[gbuf.valid], np.tile([0.2, 0.4, 0.6], (gbuf.valid.sum(), 1)),
                               atol=1e-6)
    assert np.all(gbuf.material.metallic[gbuf.valid] == 0)


def test_principled_alpha_scales_what_the_surface_reflects(vsgl_module, tmp_path):
    def build(t):
        b = t.nodes.new("ShaderNodeBsdfPrincipled")
        b.inputs["Alpha"].default_value = 0.25
        return b.outputs[0]
    scene = node_suite.nh.shader_scene([build])
    _, gbuf, _ = exported(scene, tmp_path)
    v = gbuf.valid
    np.testing.assert_allclose(gbuf.material.weight[v], 0.25, atol=1e-7)
    full = _mods("core.principled").receiver_weights(
        _mods("core.principled").Principled(gbuf.material.base[v], 0.0, 0.5, 1.5, 1.0, 0.0, 0.03, 1.5, 1.0),
        np.clip(np.sum(gbuf.normal[v] * gbuf.view[v], -1), 0, 1))[0]
    np.testing.assert_allclose(gbuf.albedo[v], 0.25 * full, rtol=2e-3, atol=1e-5)


def test_a_shader_that_does_not_compile_falls_back_to_the_socket_values(vsgl_module, caplog):
    raster, compiler = _mods("gpu.raster"), _mods("scene.nodes.compiler")
    bad = compiler.compile_material(None, "this_is_not_glsl()")
    bad.fallback = "bsdf_principled(vec3(0.3), 0.0, 0.5, 1.5, 0.5, vec3(1.0), 0.0, 0.03, 1.5, vec3(1.0), vec3(0.0))"
    shader = _mods("gpu.context").call_with_gpu_context(lambda: raster._shader(bad, False))
    assert shader is not None and raster._SHADERS[(bad.key, False, False)] is shader
    assert "did not compile" in shader.warning            # the frame's warning (tests/blender/test_raster_shaders.py)
    assert any(r.exc_info is not None for r in caplog.records)        # the compiler's error in the log


def test_normal_maps_reach_the_rsm(vsgl_module, tmp_path):
    """The lit surfaces' normals come from the node tree too: a normal-mapped plane's RSM texels
    tilt as the camera's G-buffer does (flat plane: every geometric normal is the same)."""
    scene = node_suite.nh.shader_scene([node_suite._normal_map("TANGENT")])
    _, gbuf, rsms = exported(scene, tmp_path)
    n = np.concatenate([r.normal[r.valid] for r in rsms])
    assert len(n) > 50
    spread = np.degrees(np.arccos(np.clip(n @ np.mean(n, 0) / np.linalg.norm(np.mean(n, 0)), -1, 1)))
    cam = gbuf.normal[gbuf.valid]
    cam_spread = np.degrees(np.arccos(np.clip(cam @ np.mean(cam, 0) / np.linalg.norm(np.mean(cam, 0)), -1, 1)))
    assert spread.max() > 5.0 and abs(spread.max() - cam_spread.max()) < 3.0


def test_udim_image_reads_tile_1001_and_says_so(vsgl_module, tmp_path):
    def build(t):                  # made in the scene's fresh file (node_scene starts one)
        img = bpy.data.images.new("udim", 4, 4, tiled=True)
        img.tiles.new(1002)
        img.pixels.foreach_set(np.tile([0.2, 0.5, 0.1, 1.0], 16).astype(np.float32))
        tex = t.nodes.new("ShaderNodeTexImage")
        tex.image = img
        return tex.outputs["Color"]
    scene = node_suite.nh.node_scene([build])
    snap = _snapshot(scene)
    assert any("UDIM image 'udim': only tile 1001" in w for w in snap.warnings), snap.warnings
    _, gbuf, _ = exported(scene, tmp_path)
    srgb = np.array([0.2, 0.5, 0.1])                  # byte sRGB pixels, decoded to linear
    want = np.where(srgb <= 0.04045, srgb / 12.92, ((srgb + 0.055) / 1.055) ** 2.4)
    np.testing.assert_allclose(gbuf.material.base[gbuf.valid], np.tile(want, (gbuf.valid.sum(), 1)), atol=2e-3)


def test_light_path_tells_the_camera_from_the_lit_surfaces(vsgl_module, tmp_path):
    """Mix Shader by Is Camera Ray: white to the camera, black to the rays that reach a lit
    surface — what Cycles does, so such a surface bounces nothing."""
    def build(t):
        lp = t.nodes.new("ShaderNodeLightPath")
        black = t.nodes.new("ShaderNodeBsdfDiffuse")
        black.inputs["Color"].default_value = (0.0, 0.0, 0.0, 1.0)
        white = t.nodes.new("ShaderNodeBsdfDiffuse")
        white.inputs["Color"].default_value = (1.0, 1.0, 1.0, 1.0)
        mix = t.nodes.new("ShaderNodeMixShader")
        t.links.new(lp.outputs["Is Camera Ray"], mix.inputs["Fac"])
        t.links.new(black.outputs[0], mix.inputs[1])
        t.links.new(white.outputs[0], mix.inputs[2])
        return mix.outputs[0]
    scene = node_suite.nh.shader_scene([build])
    _, gbuf, rsms = exported(scene, tmp_path)
    np.testing.assert_allclose(gbuf.material.base[gbuf.valid], 1.0, atol=1e-6)
    assert all(r.valid.any() and np.all(r.albedo[r.valid] == 0) for r in rsms)


def test_the_shader_cache_is_bounded_and_keeps_what_is_in_use(vsgl_module):
    raster, compiler = _mods("gpu.raster"), _mods("scene.nodes.compiler")
    old, kept = raster.SHADER_CACHE_SIZE, dict(raster._SHADERS)
    mats = [compiler.compile_material(None, f"bsdf_principled(vec3({0.1 * i}), 0.0, 0.5, 1.5, 0.5, vec3(1.0), "
                                            "0.0, 0.03, 1.5, vec3(1.0), vec3(0.0))") for i in range(4)]
    try:
        raster._SHADERS.clear()
        raster.SHADER_CACHE_SIZE = 2

        def body():
            raster._shader(mats[0], False)
            raster._shader(mats[1], False)
            raster._shader(mats[0], False)          # in use again: the most recent
            raster._shader(mats[2], False)          # evicts the least recently used
        _mods("gpu.context").call_with_gpu_context(body)
        assert len(raster._SHADERS) <= raster.SHADER_CACHE_SIZE
        assert (mats[0].key, False, False) in raster._SHADERS and (mats[2].key, False, False) in raster._SHADERS
        assert (mats[1].key, False, False) not in raster._SHADERS
    finally:
        raster.SHADER_CACHE_SIZE = old
        raster._SHADERS.clear()
        raster._SHADERS.update(kept)
