"""The installed extension end to end: registration, passes, EEVEE composite, bad input."""
import os

import numpy as np
import OpenEXR
import pytest

bpy = pytest.importorskip("bpy")
import addon_utils  # noqa: E402

from conftest import MODULE  # noqa: E402


def render_exr(scene, path, animation=False):
    im = scene.render.image_settings
    im.media_type = "MULTI_LAYER_IMAGE"
    im.color_depth = "32"
    scene.render.filepath = str(path)
    if animation:
        bpy.ops.render.render(animation=True, scene=scene.name)
    else:
        bpy.ops.render.render(write_still=True, scene=scene.name)


def read_exr(path):
    out = {}
    for part in OpenEXR.File(str(path), separate_channels=True).parts:
        for name, ch in part.channels.items():
            out[name] = np.asarray(ch.pixels, np.float64)
    return out


def rgb(exr, layer):
    return np.stack([exr[f"{layer}.{c}"] for c in "RGB"], -1)


def engine_available():
    """The engine dropdown is a dynamic enum: assigning the id is the real check."""
    scene = bpy.context.scene
    old = scene.render.engine
    try:
        scene.render.engine = "VSGL"
    except TypeError:
        return False
    scene.render.engine = old
    return True


def test_engine_is_in_the_dropdown(vsgl_module):
    assert engine_available()
    assert addon_utils.check(MODULE)[1]


def test_disable_enable_leaves_nothing_stale(vsgl_module):
    addon_utils.disable(MODULE, default_set=True)
    assert not hasattr(bpy.types.Scene, "vsgl")
    assert not engine_available()
    from bpy.types import EEVEE_MATERIAL_PT_surface
    assert "VSGL" not in EEVEE_MATERIAL_PT_surface.COMPAT_ENGINES
    assert not any("vsgl" in getattr(h, "__module__", "") for h in bpy.app.handlers.depsgraph_update_post)
    addon_utils.enable(MODULE, default_set=True)
    assert hasattr(bpy.types.Scene, "vsgl") and "VSGL" in EEVEE_MATERIAL_PT_surface.COMPAT_ENGINES


def test_render_writes_finite_passes(demo_scene, tmp_path):
    demo_scene.vsgl.direct_source = "NONE"
    render_exr(demo_scene, tmp_path / "f.exr")
    exr = read_exr(tmp_path / "f.exr")
    for layer in ("ViewLayer.VSGL Indirect", "ViewLayer.VSGL Diffuse", "ViewLayer.VSGL Glossy"):
        px = rgb(exr, layer)
        assert px.shape == (18, 32, 3) and np.all(np.isfinite(px)) and np.all(px >= 0)
    ind = rgb(exr, "ViewLayer.VSGL Indirect")
    assert ind.max() > 0
    assert np.allclose(ind, rgb(exr, "ViewLayer.VSGL Diffuse") + rgb(exr, "ViewLayer.VSGL Glossy"), atol=1e-6)
    assert np.isfinite(exr["ViewLayer.Depth.Z"]).all()


def test_composite_is_eevee_plus_indirect(demo_scene, tmp_path):
    with bpy.context.temp_override(scene=demo_scene):
        bpy.ops.vsgl.setup_direct()
    render_exr(demo_scene, tmp_path / "vsgl.exr")
    twin = bpy.data.scenes[demo_scene.name + " EEVEE Direct"]
    render_exr(twin, tmp_path / "eevee.exr")
    a = read_exr(tmp_path / "vsgl.exr")
    e = read_exr(tmp_path / "eevee.exr")
    comp = rgb(a, "Composite.Combined")
    want = rgb(a, "ViewLayer.VSGL Indirect") + rgb(e, "ViewLayer.Combined")
    assert np.abs(rgb(e, "ViewLayer.Combined")).max() > 0
    assert np.allclose(comp, want, atol=2e-3)


def test_user_compositor_group_is_kept(demo_scene):
    user = bpy.data.node_groups.new("My Grade", "CompositorNodeTree")
    user.interface.new_socket("Image", in_out="OUTPUT", socket_type="NodeSocketColor")
    demo_scene.compositing_node_group = user
    with bpy.context.temp_override(scene=demo_scene):
        bpy.ops.vsgl.setup_direct()
    tree = demo_scene.compositing_node_group
    assert tree is not user and any(getattr(n, "node_tree", None) == user for n in tree.nodes)
    with bpy.context.temp_override(scene=demo_scene):
        bpy.ops.vsgl.remove_direct()
    assert demo_scene.compositing_node_group == user
    assert demo_scene.name + " EEVEE Direct" not in bpy.data.scenes


def test_missing_twin_falls_back_to_vsgl_direct_light(demo_scene, tmp_path, capfd):
    render_exr(demo_scene, tmp_path / "f.exr")
    out = capfd.readouterr().out
    assert "VSGL drew the direct light itself" in out
    exr = read_exr(tmp_path / "f.exr")
    ind, direct = rgb(exr, "ViewLayer.VSGL Indirect"), rgb(exr, "ViewLayer.VSGL Direct")
    assert ind.max() > 0 and direct.max() > 0
    # the image is the whole light: direct + indirect (+ emission and the world behind)
    assert np.all(rgb(exr, "ViewLayer.Combined") >= ind + direct - 1e-4)


def test_two_frame_animation(demo_scene, tmp_path):
    """The spot's energy halves from frame 1 to frame 2: frame 2 is half of frame 1 (indirect
    light is linear in the light's power, so a light view kept from frame 1 or a threshold on
    absolute power shows), and each frame is bit for bit the single-frame job of that frame (the
    farm rule: frame 2 follows a warm frame 1 in the job, reuse.py). The world's bounce is off: it
    does not scale with the spot."""
    demo_scene.vsgl.direct_source = "NONE"
    demo_scene.vsgl.world_bounce = False
    demo_scene.frame_start, demo_scene.frame_end = 1, 2
    spot = bpy.data.lights["Spot"]
    for frame, energy in ((1, 2000.0), (2, 1000.0)):
        spot.energy = energy
        spot.keyframe_insert("energy", frame=frame)
    render_exr(demo_scene, tmp_path / "anim_", animation=True)
    frames = sorted(p for p in os.listdir(tmp_path) if p.startswith("anim_"))
    assert len(frames) == 2
    layers = ("VSGL Indirect", "VSGL Diffuse", "VSGL Glossy")

    def images(name):
        exr = read_exr(tmp_path / name)
        return {layer: rgb(exr, f"ViewLayer.{layer}") for layer in layers}
    first, second = (images(f) for f in frames)
    peak = first["VSGL Indirect"].max()
    assert peak > 0
    for layer in layers:
        assert np.allclose(second[layer], 0.5 * first[layer], rtol=1e-5, atol=1e-7 * peak), layer
    for frame, got in ((1, first), (2, second)):
        demo_scene.frame_set(frame)
        render_exr(demo_scene, tmp_path / f"still{frame}.exr")
        want = images(f"still{frame}.exr")
        for layer in layers:
            assert np.array_equal(got[layer], want[layer]), (frame, layer)


@pytest.mark.parametrize("case", ["no_camera", "no_light", "dark_area_light", "empty"])
def test_bad_input_gives_a_message_and_a_valid_image(demo_scene, tmp_path, capfd, case):
    demo_scene.vsgl.direct_source = "NONE"
    expect = {"no_camera": None, "no_light": "No light or emissive surface casts",
              "dark_area_light": "No light or emissive surface casts",
              "empty": "No light or emissive surface casts"}[case]
    if case == "no_camera":
        demo_scene.camera = None
    elif case == "no_light":
        bpy.data.objects.remove(bpy.data.objects["Spot"])
        demo_scene.world = None           # the demo's dim world would light the bounce
    elif case == "dark_area_light":       # an area light of zero size emits nothing
        bpy.data.objects["Spot"].data.type = "AREA"
        bpy.data.objects["Spot"].data.size = 0.0
        demo_scene.world = None
    else:
        for ob in list(demo_scene.collection.objects):
            if ob.type != "CAMERA":
                bpy.data.objects.remove(ob)
    if case == "no_camera":
        with pytest.raises(RuntimeError, match="camera"):
            render_exr(demo_scene, tmp_path / "f.exr")   # Blender itself refuses, with a message
        return
    render_exr(demo_scene, tmp_path / "f.exr")
    assert expect in capfd.readouterr().out
    exr = read_exr(tmp_path / "f.exr")
    ind = rgb(exr, "ViewLayer.VSGL Indirect")
    assert np.all(np.isfinite(ind)) and np.all(ind == 0)
