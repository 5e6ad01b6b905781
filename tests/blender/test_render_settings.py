"""Render settings users rely on: border, transparent film, resolution %, pixel aspect, shift,
orthographic and panoramic cameras. Every oracle is independent of the path under test: the
full-frame render of the same scene, a render at the scaled resolution, EEVEE's alpha, or
Cycles' Depth and Normal passes (exact ray-traced geometry, sampled at pixel centres)."""
import numpy as np
import pytest

bpy = pytest.importorskip("bpy")

from test_engine import read_exr, render_exr, rgb  # noqa: E402

VSGL_PASSES = ("Combined", "VSGL Indirect", "VSGL Diffuse", "VSGL Glossy", "Depth", "Normal")
NO_HIT = 1e9          # Depth above this: background (VSGL writes 1e10, Cycles 1e10)


def vsgl_only(scene):
    scene.vsgl.direct_source = "NONE"
    scene.vsgl.tile_culling = False   # border tiles differ from the full frame's (culling is within ε)
    scene.vsgl.shadow_scale = "1"     # and so do visibility blocks of 2 or 4 at the border's edge
    return scene


def layer_passes(exr, layer="ViewLayer"):
    """Every channel of the VSGL passes as (h, w, c) arrays (EXR rows top-to-bottom)."""
    out = {}
    for name in VSGL_PASSES:
        chans = sorted(k for k in exr if k.startswith(f"{layer}.{name}."))
        order = {c: i for i, c in enumerate("RGBAXYZ")}
        chans.sort(key=lambda k: order.get(k.rsplit(".", 1)[1], 9))
        out[name] = np.stack([exr[k] for k in chans], -1)
    return out


def render_layer(scene, path):
    render_exr(scene, path)
    return layer_passes(read_exr(path))


def blender_border(scene, w, h):
    """The border's pixel rectangle as Blender crops it (float32 product, truncated)."""
    r, f = scene.render, np.float32
    x0, x1 = (int(f(v) * f(w)) for v in (r.border_min_x, r.border_max_x))
    y0, y1 = (int(f(v) * f(h)) for v in (r.border_min_y, r.border_max_y))
    return x0, x1, y0, y1


def rows_cols(box, h):
    """numpy slices of a bottom-left-origin box in a top-to-bottom (EXR) array of height h."""
    x0, x1, y0, y1 = box
    return slice(h - y1, h - y0), slice(x0, x1)


# ---------------------------------------------------------------- render border

@pytest.mark.parametrize("crop,percentage", [(False, 100), (True, 100), (True, 50)])
def test_border_shows_the_full_frames_pixels(demo_scene, tmp_path, crop, percentage):
    scene = vsgl_only(demo_scene)
    if percentage != 100:
        scene.render.resolution_x, scene.render.resolution_y = 64, 36
        scene.render.resolution_percentage = percentage
    w, h = 32, 18
    full = render_layer(scene, tmp_path / "full.exr")
    r = scene.render
    r.use_border, r.use_crop_to_border = True, crop
    # off the pixel grid on purpose: Blender truncates, the engine must crop the same pixels
    r.border_min_x, r.border_max_x, r.border_min_y, r.border_max_y = 0.13, 0.71, 0.27, 0.93
    border = render_layer(scene, tmp_path / "border.exr")
    box = blender_border(scene, w, h)
    sel = rows_cols(box, h)
    want_shape = (box[3] - box[2], box[1] - box[0]) if crop else (h, w)
    assert full["VSGL Indirect"][sel].max() > 0 and (full["Depth"][sel] > NO_HIT).any()
    for name in VSGL_PASSES:
        got = border[name]
        assert got.shape[:2] == want_shape, name
        inside = got if crop else got[sel]
        ref = full[name][sel]
        scale = np.abs(np.where(ref > NO_HIT, 0, ref)).max()
        assert np.allclose(inside, ref, rtol=1e-4, atol=1e-5 * max(scale, 1.0)), name
        if not crop:   # Blender pads the uncropped border: black, alpha 0, no depth
            outside = np.ones((h, w), bool)
            outside[sel] = False
            if name == "Depth":
                assert np.all(got[outside] > NO_HIT)
            else:
                assert np.all(got[outside] == 0), name


def test_border_rasterizes_only_the_border(demo_scene):
    from bl_ext.user_default.vsgl.vsgl_addon.engine import border_region
    from bl_ext.user_default.vsgl.vsgl_addon.scene.export import export_scene
    r = demo_scene.render
    r.use_border = True
    r.border_min_x, r.border_max_x, r.border_min_y, r.border_max_y = 0.13, 0.71, 0.27, 0.93
    x0, x1, y0, y1 = blender_border(demo_scene, 32, 18)
    region = border_region(r, 32, 18)
    assert region == (x0, y0, x1 - x0, y1 - y0)
    snap = export_scene(bpy.context.evaluated_depsgraph_get(), 32, 18, region)
    assert (snap.width, snap.height) == region[2:]
    # the cropped projection maps the border's corner pixel centres to the full frame's rays
    full = export_scene(bpy.context.evaluated_depsgraph_get(), 32, 18)
    p = np.array([0.3, -0.4, 1.1, 1.0])
    a, b = full.camera["projection"] @ p, snap.camera["projection"] @ p
    px_full = (a[:2] / a[3] + 1) / 2 * (32, 18)
    px_crop = (b[:2] / b[3] + 1) / 2 * region[2:]
    assert np.allclose(px_crop + region[:2], px_full)
    r.border_min_x, r.border_max_x, r.border_min_y, r.border_max_y = 0.0, 1.0, 0.0, 1.0
    assert border_region(r, 32, 18) is None          # a whole-frame border is no border
    r.use_border = False
    assert border_region(r, 32, 18) is None


def test_border_composite_with_eevee_direct(demo_scene, tmp_path):
    demo_scene.vsgl.tile_culling = False
    demo_scene.vsgl.shadow_scale = "1"      # blocks of 2 or 4 straddle the border (README)
    with bpy.context.temp_override(scene=demo_scene):
        bpy.ops.vsgl.setup_direct()
    render_exr(demo_scene, tmp_path / "full.exr")
    full = rgb(read_exr(tmp_path / "full.exr"), "Composite.Combined")
    r = demo_scene.render
    r.use_border, r.use_crop_to_border = True, False
    r.border_min_x, r.border_max_x, r.border_min_y, r.border_max_y = 0.13, 0.71, 0.27, 0.93
    render_exr(demo_scene, tmp_path / "border.exr")
    comp = rgb(read_exr(tmp_path / "border.exr"), "Composite.Combined")
    sel = rows_cols(blender_border(demo_scene, 32, 18), 18)
    outside = np.ones((18, 32), bool)
    outside[sel] = False
    assert comp.shape == full.shape and full[sel].max() > 0
    # EEVEE renders the twin with the main scene's border: same pixels up to its half-float noise
    assert np.allclose(comp[sel], full[sel], rtol=1e-2, atol=2e-3)
    assert np.all(comp[outside] == 0)


# ---------------------------------------------------------------- transparent film

def test_transparent_film_alpha_is_coverage_in_pass_and_composite(demo_scene, tmp_path):
    with bpy.context.temp_override(scene=demo_scene):
        bpy.ops.vsgl.setup_direct()
    twin = bpy.data.scenes[demo_scene.name + " EEVEE Direct"]
    for transparent in (True, False):
        demo_scene.render.film_transparent = transparent
        render_exr(demo_scene, tmp_path / f"vsgl{transparent}.exr")
        render_exr(twin, tmp_path / f"eevee{transparent}.exr")
        a, e = read_exr(tmp_path / f"vsgl{transparent}.exr"), read_exr(tmp_path / f"eevee{transparent}.exr")
        assert twin.render.film_transparent == transparent       # the twin follows the scene
        eevee_alpha = e["ViewLayer.Combined.A"]
        vsgl_alpha, comp_alpha = a["ViewLayer.Combined.A"], a["Composite.Combined.A"]
        if not transparent:
            assert np.all(vsgl_alpha == 1) and np.all(comp_alpha == 1) and np.all(eevee_alpha == 1)
            continue
        background = a["ViewLayer.Depth.Z"] > NO_HIT
        assert 0 < background.sum() < background.size              # the demo shows both
        assert np.array_equal(vsgl_alpha, np.where(background, 0.0, 1.0))
        # EEVEE (1 sample: hard edges) is the oracle for which pixels are geometry; a pixel
        # centre grazing a silhouette may go either way
        assert set(np.unique(eevee_alpha)) <= {0.0, 1.0}
        assert np.sum(vsgl_alpha != eevee_alpha) <= 1
        assert np.sum(comp_alpha != eevee_alpha) <= 1
        assert np.all(comp_alpha[background] == 0)
        assert np.all(rgb(a, "Composite.Combined")[background] == 0)   # premultiplied: nothing there


# ---------------------------------------------------------------- resolution percentage

def test_resolution_percentage_equals_the_scaled_resolution(demo_scene, tmp_path):
    scene = vsgl_only(demo_scene)
    want = render_layer(scene, tmp_path / "direct.exr")                       # 32 × 18 at 100 %
    scene.render.resolution_x, scene.render.resolution_y = 64, 36
    scene.render.resolution_percentage = 50
    got = render_layer(scene, tmp_path / "half.exr")
    assert want["VSGL Indirect"].max() > 0
    for name in VSGL_PASSES:
        assert got[name].shape == want[name].shape == (18, 32, want[name].shape[2]), name
        assert np.allclose(got[name], want[name], rtol=1e-5, atol=1e-6), name


# ------------------------------------------------- camera: pixel aspect, shift, ortho

def render_pass(scene, name, path):
    """One pass through the compositor into a single-layer EXR, as (h, w, 3). Blender 5.0.1
    cannot write a multilayer EXR with pixel aspect ≠ 1 (Cycles neither: conflicting
    ``pixelAspectRatio`` headers), so every engine's pass goes out this way here."""
    tree = bpy.data.node_groups.new("Pass Out", "CompositorNodeTree")
    tree.interface.new_socket("Image", in_out="OUTPUT", socket_type="NodeSocketColor")
    out = tree.nodes.new("NodeGroupOutput")
    rl = tree.nodes.new("CompositorNodeRLayers")
    rl.scene = scene
    tree.links.new(rl.outputs[name], out.inputs[0])
    old = scene.compositing_node_group
    scene.compositing_node_group, scene.render.use_compositing = tree, True
    im = scene.render.image_settings
    im.media_type, im.file_format, im.color_depth, im.color_mode = "IMAGE", "OPEN_EXR", "32", "RGBA"
    scene.render.filepath = str(path)
    try:
        bpy.ops.render.render(write_still=True, scene=scene.name)
    finally:
        scene.compositing_node_group = old
        bpy.data.node_groups.remove(tree)
    exr = read_exr(path)
    return np.stack([exr[c] for c in "RGB"], -1)


def depth_normal(scene, engine, tmp_path):
    scene.render.engine = engine
    vl = scene.view_layers[0]
    vl.use_pass_z = vl.use_pass_normal = True
    if engine == "CYCLES":
        c = scene.cycles
        c.device, c.samples, c.use_denoising = "CPU", 1, False
        c.pixel_filter_type, c.filter_width = "BOX", 0.01   # one ray through each pixel centre
    try:
        return (render_pass(scene, "Depth", tmp_path / f"{engine}_z.exr")[..., 0],
                render_pass(scene, "Normal", tmp_path / f"{engine}_n.exr"))
    finally:
        scene.render.engine = "VSGL"


CAMERAS = {
    "pixel_aspect_x": dict(render={"pixel_aspect_x": 2.0}),
    "pixel_aspect_y_vertical_fit": dict(render={"pixel_aspect_y": 1.7}, camera={"sensor_fit": "VERTICAL"}),
    "shift": dict(camera={"shift_x": 0.3, "shift_y": -0.2}),
    "ortho": dict(camera={"type": "ORTHO", "ortho_scale": 9.0}),
    "ortho_shift_aspect": dict(camera={"type": "ORTHO", "ortho_scale": 9.0, "shift_x": 0.2},
                               render={"pixel_aspect_x": 1.5}),
}


@pytest.mark.parametrize("case", sorted(CAMERAS))
def test_camera_matches_cycles_depth_and_normal(demo_scene, tmp_path, case):
    scene = vsgl_only(demo_scene)
    for target, values in (("render", CAMERAS[case].get("render", {})),
                           ("camera", CAMERAS[case].get("camera", {}))):
        obj = scene.render if target == "render" else scene.camera.data
        for k, v in values.items():
            setattr(obj, k, v)
    vz, vn = depth_normal(scene, "VSGL", tmp_path)
    cz, cn = depth_normal(scene, "CYCLES", tmp_path)
    hit_v, hit_c = vz < NO_HIT, cz < NO_HIT
    assert 0 < hit_c.sum() < hit_c.size
    # a silhouette pixel centre may graze an edge: allow one mismatch in 576
    assert np.sum(hit_v != hit_c) <= 1
    both = hit_v & hit_c
    assert np.all(np.abs(vz[both] - cz[both]) <= 1e-3 * cz[both])
    assert np.all(np.linalg.norm(vn[both] - cn[both], axis=-1) < 1e-2)


# ---------------------------------------------------------------- panoramic camera

def test_panoramic_camera_warns_and_writes_black(demo_scene, tmp_path, capfd):
    scene = vsgl_only(demo_scene)
    scene.camera.data.type = "PANO"
    frames = []
    for i in range(2):
        frames.append(render_layer(scene, tmp_path / f"pano{i}.exr"))
    out = capfd.readouterr().out
    assert out.count("Panoramic cameras cannot be rasterized") == 2
    assert "VSGL render failed" not in out
    for name in VSGL_PASSES:
        px = frames[0][name]
        assert px.shape[:2] == (18, 32) and np.all(np.isfinite(px))
        assert np.array_equal(px, frames[1][name]), name          # deterministic
        if name == "Depth":
            assert np.all(px > NO_HIT)
        elif name == "Combined":
            assert np.all(px[..., :3] == 0) and np.all(px[..., 3] == 1)
        else:
            assert np.all(px == 0), name
