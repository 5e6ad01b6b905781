"""Export operator, brute-force reference, and the engine against the core on exported arrays."""
import numpy as np
import pytest

bpy = pytest.importorskip("bpy")

from test_engine import read_exr, render_exr, rgb  # noqa: E402


def core_mods():
    import importlib
    base = "bl_ext.user_default.vsgl.vsgl_addon"
    return {n: importlib.import_module(f"{base}.{n}") for n in
            ("buffers_exr", "core.shading", "core.vsgl", "core.reference", "frame", "scene.export")}


def exported(scene, tmp_path):
    path = tmp_path / "buffers.exr"
    with bpy.context.temp_override(scene=scene):
        assert bpy.ops.vsgl.export_buffers(filepath=str(path)) == {"FINISHED"}
    return core_mods()["buffers_exr"].read(path)


def rendered_indirect(scene, path):
    render_exr(scene, path)
    exr = read_exr(path)
    w, h = scene.render.resolution_x, scene.render.resolution_y
    # EXR rows are top-to-bottom, the core's bottom-to-top
    return rgb(exr, "ViewLayer.VSGL Indirect").reshape(h, w, 3)[::-1].reshape(-1, 3)


def test_export_holds_the_frame_inputs(demo_scene, tmp_path):
    demo_scene.vsgl.world_bounce = False      # the spot's face alone (the world's suns: test_area_lights.py)
    origin, gbuf, rsms = exported(demo_scene, tmp_path)
    assert gbuf is not None and len(gbuf) == 32 * 18 and gbuf.valid.any()
    assert len(rsms) == 1 and rsms[0].shape == (32, 32)
    assert np.all(np.isfinite(rsms[0].flux)) and rsms[0].flux[rsms[0].valid].sum() > 0


@pytest.mark.parametrize("backend", ["NUMPY", "GLSL"])
def test_vsgl_indirect_equals_core_shading_of_exported_arrays(demo_scene, tmp_path, backend):
    m = core_mods()
    s = demo_scene.vsgl
    s.direct_source, s.backend, s.clustering, s.level = "NONE", backend, "tiles", 3
    s.tile_culling = False          # exact equality; culling's own bound: test_savings.py
    s.indirect_shadows = False      # the unshadowed terms; visibility's own tests: test_visibility.py
    _, gbuf, rsms = exported(demo_scene, tmp_path)
    sets = [m["core.vsgl"].generate(r, "tiles", level=3, extent=None) for r in rsms]
    # the engine's σ² floor uses the scene extent; it binds only for receivers on a cluster mean
    want = m["core.shading"].shade(gbuf, m["core.vsgl"].VSGLSet.concatenate(sets), s.model, dtype=np.float64,
                                   rough_cutoff=None if s.rough_shortcut >= 1.0 else s.rough_shortcut ** 2).total
    got = rendered_indirect(demo_scene, tmp_path / "r.exr")
    assert np.abs(want).max() > 0
    assert np.linalg.norm(got - want) / np.linalg.norm(want) < 1e-4


def test_reference_render_is_the_brute_force_sum(demo_scene, tmp_path):
    m = core_mods()
    s = demo_scene.vsgl
    s.direct_source = "NONE"
    origin, gbuf, rsms = exported(demo_scene, tmp_path)
    # with indirect shadows on (the default) the reference ray casts every pair against the scene
    with bpy.context.temp_override(scene=demo_scene, view_layer=demo_scene.view_layers[0]):
        snap = m["scene.export"].export_scene(bpy.context.evaluated_depsgraph_get(), 32, 18)
    occ = m["frame"].occluders(snap, origin)
    want = sum(m["core.reference"].vpl_brute_force(gbuf, r, occluders=occ).total for r in rsms)
    s.indirect = "REFERENCE"
    got = rendered_indirect(demo_scene, tmp_path / "ref.exr")
    assert np.abs(want).max() > 0
    assert np.linalg.norm(got - want) / np.linalg.norm(want) < 1e-5


def test_reference_operator_restores_the_setting(demo_scene):
    demo_scene.vsgl.direct_source = "NONE"
    with bpy.context.temp_override(scene=demo_scene):
        assert bpy.ops.vsgl.render_reference() == {"FINISHED"}
    assert demo_scene.vsgl.indirect == "VSGL"
