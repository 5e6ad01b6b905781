"""Hard and broken scenes (issue 6): each renders, with finite passes and a stated expectation."""
import math
import os

import numpy as np
import pytest

bpy = pytest.importorskip("bpy")

from test_engine import read_exr, render_exr, rgb  # noqa: E402


def indirect(scene, path, **settings):
    scene.vsgl.direct_source = "NONE"
    for k, v in settings.items():
        setattr(scene.vsgl, k, v)
    render_exr(scene, path)
    exr = read_exr(path)
    out = {layer: rgb(exr, f"ViewLayer.{layer}") for layer in ("VSGL Indirect", "VSGL Diffuse", "VSGL Glossy")}
    out["Depth"] = exr["ViewLayer.Depth.Z"]
    for name, px in out.items():
        assert np.all(np.isfinite(px)), name
    return out["VSGL Indirect"]


def rel_l2(a, b):
    return np.linalg.norm(a - b) / max(np.linalg.norm(b), 1e-30)


def snap_locations(scene):
    """Object locations on a 2^-10 grid, so that adding 10240 is exact in Blender's float32
    transforms (the ulp there is 2^-10); otherwise Blender itself moves every object by up to
    5e-4 units and the 'same' scene is not the same."""
    for ob in scene.objects:
        ob.location = [round(c * 1024.0) / 1024.0 for c in ob.location]


def transform_scene(scene, offset=(0.0, 0.0, 0.0), scale=1.0):
    """Move/scale every object about the origin; light power × scale² keeps the irradiance."""
    for ob in scene.objects:
        ob.location = [scale * c + o for c, o in zip(ob.location, offset)]
        if ob.type == "LIGHT":
            ob.data.energy *= scale ** 2
        elif ob.type == "CAMERA":
            ob.data.clip_start *= scale
            ob.data.clip_end *= scale
        else:
            ob.scale = [scale * c for c in ob.scale]


@pytest.mark.parametrize("backend", ["GLSL", "NUMPY"])
@pytest.mark.parametrize("clustering", ["tiles", "importance"])
@pytest.mark.parametrize("offset,scale", [((10240.0, -10240.0, 10240.0), 1.0), ((0, 0, 0), 1e-3), ((0, 0, 0), 1e3)])
def test_far_tiny_and_huge_scenes_give_the_canonical_image(demo_scene, tmp_path, backend, clustering, offset,
                                                           scale):
    """1e4 units from the origin, mm and km scale: the canonical image to 1e-3 (relative L2).
    (Without :func:`snap_locations` the far scene differs by 8.6e-3 — from Blender's float32
    object transforms, not from VSGL: error ∝ offset, 3e-5 at 1e2, 5e-4 at 1e3.)
    With indirect shadows the visibility maps' nearest-texel taps are step functions of the
    direction, and Blender's float32 transforms move every surface by ~1e-7 of the scene: of
    ~10⁶ taps a few land in the neighbouring texel, so a few pixels change by a tap's share, and
    at the default Half resolution the upsampling spreads it to its neighbours (measured at mm
    scale: 2.4e-3 relative L2, 5 % of the pixels moving by over 1e-3 of the image's peak; 4 of
    576 pixels at Full); shadows on are held to 5e-3 and at most 10 % of the pixels."""
    snap_locations(demo_scene)
    images = {}
    for shadows in (False, True):
        kw = {"backend": backend, "clustering": clustering, "level": 2, "indirect_shadows": shadows}
        images[shadows] = [indirect(demo_scene, tmp_path / f"ref{shadows}.exr", **kw)]
    transform_scene(demo_scene, offset, scale)
    for shadows in (False, True):
        kw = {"backend": backend, "clustering": clustering, "level": 2, "indirect_shadows": shadows}
        images[shadows].append(indirect(demo_scene, tmp_path / f"moved{shadows}.exr", **kw))
    ref, got = images[False]
    assert ref.max() > 0 and rel_l2(got, ref) < 1e-3, rel_l2(got, ref)
    ref, got = images[True]
    moved = np.abs(got - ref).reshape(-1, 3).sum(1) > 1e-3 * ref.max()
    assert rel_l2(got, ref) < 5e-3 and moved.mean() <= 0.1, (rel_l2(got, ref), moved.mean())


@pytest.mark.parametrize("backend", ["GLSL", "NUMPY"])
@pytest.mark.parametrize("roughness", [0.0, 1.0])
def test_roughness_extremes(demo_scene, tmp_path, roughness, backend):
    """Roughness 0 (α = 2^-31) and 1 (α = 1, zero ASG bandwidths): both terms finite and lit."""
    for m in bpy.data.materials:
        m.node_tree.nodes["Principled BSDF"].inputs["Roughness"].default_value = roughness
    assert indirect(demo_scene, tmp_path / "r.exr", backend=backend).max() > 0
    glossy = rgb(read_exr(tmp_path / "r.exr"), "ViewLayer.VSGL Glossy")
    assert glossy.max() > 0


def test_grazing_camera(demo_scene, tmp_path):
    cam = demo_scene.camera
    cam.location = (-3.9, 0.0, 0.02)
    cam.rotation_euler = (math.radians(89.5), 0.0, math.radians(-90))
    assert indirect(demo_scene, tmp_path / "g.exr").max() > 0


def test_light_inside_geometry(demo_scene, tmp_path):
    light = bpy.data.objects["Spot"]
    light.location = bpy.data.objects["Diffuse Box"].location
    img = indirect(demo_scene, tmp_path / "in.exr")
    # the RSM sees only the box's inside (normals turned to the light): light leaks (no indirect
    # visibility) but stays finite and deterministic
    assert np.array_equal(img, indirect(demo_scene, tmp_path / "in2.exr"))


def test_black_albedo_gives_black_indirect(demo_scene, tmp_path, capfd):
    for m in bpy.data.materials:
        bsdf = m.node_tree.nodes["Principled BSDF"]
        bsdf.inputs["Base Color"].default_value = (0, 0, 0, 1)
        bsdf.inputs["Specular IOR Level"].default_value = 0.0
        # a black *metal* still reflects at grazing angles (F82: F → 1 as cos → 0), as in Cycles
        bsdf.inputs["Metallic"].default_value = 0.0
    assert np.all(indirect(demo_scene, tmp_path / "b.exr") == 0.0)


def test_back_facing_custom_normals(demo_scene, tmp_path):
    me = bpy.data.objects["Floor"].data
    me.normals_split_custom_set([(0.3, 0.2, -1.0)] * len(me.loops))   # "normal map" facing away
    assert np.isfinite(indirect(demo_scene, tmp_path / "n.exr")).all()


def test_thousand_instances(demo_scene, tmp_path, capfd):
    box = bpy.data.objects["Diffuse Box"]
    box.scale = (0.05, 0.05, 0.05)
    mod = box.modifiers.new("grid", "ARRAY")
    mod.count = 10
    mod2 = box.modifiers.new("grid2", "ARRAY")
    mod2.count = 10
    mod2.relative_offset_displace = (0, 1.5, 0)
    col = bpy.data.collections.new("Boxes")
    col.objects.link(box)
    for i in range(10):
        inst = bpy.data.objects.new(f"Inst{i}", None)
        inst.instance_type = "COLLECTION"
        inst.instance_collection = col
        inst.location = (0.0, 0.0, 0.2 * i)
        demo_scene.collection.objects.link(inst)
    img = indirect(demo_scene, tmp_path / "i.exr")
    assert img.max() > 0
    assert "VSGL timings" in capfd.readouterr().out


def test_degenerate_and_nan_triangles(demo_scene, tmp_path):
    me = bpy.data.meshes.new("Broken")
    nan = float("nan")
    me.from_pydata([(0, 0, 1), (0, 0, 1), (0, 0, 1), (1, 0, 1), (2, 0, 1), (nan, 0, 1), (0, 1, 1), (1, 1, 1)],
                   [], [(0, 1, 2), (0, 3, 4), (5, 6, 7)])      # zero-area, collinear, NaN vertex
    demo_scene.collection.objects.link(bpy.data.objects.new("Broken", me))
    assert indirect(demo_scene, tmp_path / "d.exr").max() > 0


def test_objects_without_materials_and_other_node_trees(demo_scene, tmp_path, capfd):
    bpy.data.objects["Diffuse Box"].data.materials.clear()
    mat = bpy.data.materials["Red Wall"]
    tree = mat.node_tree
    diffuse = tree.nodes.new("ShaderNodeBsdfDiffuse")
    tree.nodes.remove(tree.nodes["Principled BSDF"])
    tree.links.new(diffuse.outputs[0], tree.nodes["Material Output"].inputs["Surface"])
    # a node VSGL does not evaluate: its output is the socket default, named in one warning
    wire = tree.nodes.new("ShaderNodeWireframe")
    tree.links.new(wire.outputs["Fac"], diffuse.inputs["Color"])
    assert indirect(demo_scene, tmp_path / "m.exr").max() > 0
    out = capfd.readouterr().out
    assert "Red Wall (ShaderNodeWireframe)" in out


def test_4k_frame_within_3_gb(extension_zip, tmp_path):
    """A 3840×2160 demo frame (GLSL, no EEVEE twin), rendered to a multilayer EXR in a fresh
    process: the whole process — Blender included — peaks below 3 GiB (measured 2.3 GiB; an empty
    scene at 4K alone takes 1.9 GiB, i.e. Blender's render result, EXR writer and the raster targets)."""
    import subprocess
    import sys
    root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    code = ("import resource, runpy, sys; sys.argv = sys.argv[1:]; "
            "runpy.run_path(sys.argv[0], run_name='__main__'); "
            "print('MAXRSS_KIB', resource.getrusage(resource.RUSAGE_SELF).ru_maxrss)")
    res = subprocess.run([sys.executable, "-c", code, os.path.join(root, "tools", "vsgl_render.py"), "--demo",
                          "--resolution", "3840", "2160", "--no-direct", "--backend", "GLSL",
                          "--output", str(tmp_path / "4k.exr"), "--zip", extension_zip],
                         capture_output=True, text=True, timeout=600)
    assert res.returncode == 0, res.stdout[-2000:] + res.stderr[-2000:]
    peak = int(res.stdout.split("MAXRSS_KIB")[-1].split()[0]) / 2 ** 20
    print(f"4K frame: process peak {peak:.2f} GiB")
    img = rgb(read_exr(tmp_path / "4k.exr"), "ViewLayer.VSGL Indirect")
    assert img.shape == (2160, 3840, 3) and np.isfinite(img).all() and img.max() > 0
    assert peak < 3.0


def test_static_animation_is_identical_frame_to_frame(demo_scene, tmp_path):
    demo_scene.vsgl.direct_source = "NONE"
    demo_scene.frame_start, demo_scene.frame_end = 1, 10
    render_exr(demo_scene, tmp_path / "a_", animation=True)
    frames = sorted(p for p in os.listdir(tmp_path) if p.startswith("a_"))
    assert len(frames) == 10
    imgs = [rgb(read_exr(tmp_path / f), "ViewLayer.VSGL Indirect") for f in frames]
    assert all(np.array_equal(imgs[0], im) for im in imgs[1:])


def datablocks():
    """Names of the file's datablocks; Blender's own "Render Result" image (made by any render)
    is not the file's content."""
    out = {}
    for attr in ("objects", "meshes", "materials", "lights", "cameras", "images", "node_groups", "worlds"):
        out[attr] = sorted(d.name for d in getattr(bpy.data, attr) if d.name != "Render Result")
    out["scenes"] = sorted(s.name for s in bpy.data.scenes)
    return out


def test_rendering_changes_nothing_in_the_file(demo_scene, tmp_path):
    with bpy.context.temp_override(scene=demo_scene):
        bpy.ops.vsgl.setup_direct()
    before = datablocks()
    props = {k: getattr(demo_scene.vsgl, k) for k in demo_scene.vsgl.bl_rna.properties.keys() if k != "rna_type"}
    render_exr(demo_scene, tmp_path / "x.exr")
    assert datablocks() == before
    assert {k: getattr(demo_scene.vsgl, k) for k in props} == props


@pytest.mark.parametrize("stop_after", [0, 1, 2, 3, 4])
def test_cancel_in_every_stage(demo_scene, stop_after):
    """should_stop turns True after n polls: before raster, between RSM faces, before generation,
    between faces of generation and in shading — every one raises Cancelled and leaves no state."""
    import importlib
    base = "bl_ext.user_default.vsgl.vsgl_addon"
    pipeline = importlib.import_module(f"{base}.pipeline")
    shading = importlib.import_module(f"{base}.core.shading")
    from bl_ext.user_default.vsgl.vsgl_addon.gpu.context import call_with_gpu_context
    from bl_ext.user_default.vsgl.vsgl_addon.gpu.raster import rasterize
    from bl_ext.user_default.vsgl.vsgl_addon.scene.export import export_scene
    with bpy.context.temp_override(scene=demo_scene):
        snap = export_scene(bpy.context.evaluated_depsgraph_get(), 32, 18)
    polls = []

    def should_stop():
        polls.append(1)
        return len(polls) > stop_after
    for backend in ("glsl", "numpy"):
        polls.clear()
        settings = pipeline.FrameSettings(rsm_resolution=32, vsgl_count=16, backend=backend)
        with pytest.raises(shading.Cancelled):
            call_with_gpu_context(lambda: pipeline.run_frame(snap, rasterize, settings, should_stop=should_stop))
