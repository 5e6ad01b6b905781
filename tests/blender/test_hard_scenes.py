"""Hard and broken scenes (issue 6): each renders, with finite passes and a stated expectation."""
import math
import os
import sys

import numpy as np
import pytest

bpy = pytest.importorskip("bpy")

from test_engine import read_exr, render_exr, rgb  # noqa: E402


LIGHT_PASSES = ("VSGL Indirect", "VSGL Diffuse", "VSGL Glossy")
ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def passes(scene, path, **settings):
    """The passes of one render without direct light, as (pixels, channels) arrays: the light
    passes finite and ≥ 0, Depth and Normal finite."""
    scene.vsgl.direct_source = "NONE"
    for k, v in settings.items():
        setattr(scene.vsgl, k, v)
    render_exr(scene, path)
    exr = read_exr(path)
    out = {layer: rgb(exr, f"ViewLayer.{layer}").reshape(-1, 3) for layer in LIGHT_PASSES}
    for name, px in out.items():
        assert np.all(np.isfinite(px)) and np.all(px >= 0), name
    out["Depth"] = exr["ViewLayer.Depth.Z"].reshape(-1)
    out["Normal"] = np.stack([exr[f"ViewLayer.Normal.{c}"] for c in "XYZ"], -1).reshape(-1, 3)
    assert np.all(np.isfinite(out["Depth"])) and np.all(np.isfinite(out["Normal"]))
    return out


def indirect(scene, path, **settings):
    return passes(scene, path, **settings)["VSGL Indirect"]


def cycles(scene, path, samples=64):
    """(diffuse, glossy) indirect of Cycles one bounce at seed 1 (bench/run.cycles_one_bounce:
    the project's Cycles truth), as (pixels, 3) arrays; the scene's engine is restored."""
    sys.path.insert(0, os.path.join(ROOT, "bench"))
    from run import cycles_one_bounce
    engine = scene.render.engine
    cycles_one_bounce(scene, samples).seed = 1
    render_exr(scene, path)
    scene.render.engine = engine
    exr = read_exr(path)
    return tuple((rgb(exr, f"ViewLayer.{k} Indirect") * rgb(exr, f"ViewLayer.{k} Color")).reshape(-1, 3)
                 for k in ("Diffuse", "Glossy"))


def set_roughness(value):
    for m in bpy.data.materials:
        m.node_tree.nodes["Principled BSDF"].inputs["Roughness"].default_value = value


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
    With indirect shadows the visibility maps' nearest-texel lookups are step functions of the
    direction, and Blender's float32 transforms move every surface by ~1e-7 of the scene: of
    ~10⁵ lookups a few land in the neighbouring texel, so a few pixels change by that cluster's
    share, and at the default Half resolution the upsampling spreads it to its neighbours
    (measured at mm scale with tiles, 2048 clusters sharing 256 maps, one lookup each: 7.0e-3
    relative L2, 5.6 % of the pixels moving by over 1e-3 of the image's peak; 2.4e-3 while a
    12-tap kernel averaged each flip); shadows on are held to 1e-2 and at most 10 % of the
    pixels."""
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
    assert rel_l2(got, ref) < 1e-2 and moved.mean() <= 0.1, (rel_l2(got, ref), moved.mean())


@pytest.mark.parametrize("roughness,near", [(0.0, (0.005, 0.02)), (1.0, (0.99, 0.95))])
def test_roughness_extremes(demo_scene, tmp_path, roughness, near):
    """Roughness 0 (α = 2^-31) and 1 (α = 1, zero ASG bandwidths) on every material: both terms
    lit, the GLSL and numpy backends (two implementations of the clamps) agree, and the extreme
    is the limit of its neighbours — the step from the nearest roughness to the extreme is at
    most half the step between the two neighbours (measured: 0.002 and 0.24 of it; a clamp that
    misfires at the end point jumps)."""
    def render(value, backend="GLSL"):
        set_roughness(value)
        return passes(demo_scene, tmp_path / f"r{value}{backend}.exr", backend=backend)
    glsl, numpy_ = render(roughness), render(roughness, "NUMPY")
    a, b = (render(r) for r in near)
    for layer in ("VSGL Diffuse", "VSGL Glossy"):
        assert glsl[layer].max() > 0, layer
        assert rel_l2(numpy_[layer], glsl[layer]) < 1e-4, layer
        assert rel_l2(glsl[layer], a[layer]) <= 0.5 * rel_l2(a[layer], b[layer]), layer


def covered(p):
    return p["Depth"] < 1e9


def test_grazing_camera(demo_scene, tmp_path):
    """The eye 2 cm above the floor looking 0.5° down: the floor is seen up to ~89.5° from its
    normal, where the Principled Fresnel makes its glossy reflection of the lit wall ~5× what the
    default camera sees and the receiver's ASG is at its most anisotropic (vsgl-math.md §4.6).
    Both terms on the floor are Cycles' one bounce within a factor 1.6 (measured: diffuse 1.00,
    glossy 1.32)."""
    cam = demo_scene.camera
    cam.location = (-3.9, 0.0, 0.02)
    cam.rotation_euler = (math.radians(89.5), 0.0, math.radians(-90))
    got = passes(demo_scene, tmp_path / "g.exr")
    want = cycles(demo_scene, tmp_path / "c.exr", samples=128)
    floor = np.all(got["Normal"] == (0.0, 0.0, 1.0), axis=1)     # the box's top is above the eye
    assert floor.sum() > 100
    for layer, truth in zip(("VSGL Diffuse", "VSGL Glossy"), want):
        ratio = got[layer][floor].mean() / truth[floor].mean()
        assert 1 / 1.6 < ratio < 1.6, (layer, ratio)


def test_light_inside_geometry(demo_scene, tmp_path):
    light = bpy.data.objects["Spot"]
    light.location = bpy.data.objects["Diffuse Box"].location
    img = indirect(demo_scene, tmp_path / "in.exr")
    # the RSM sees only the box's inside (normals turned to the light): finite, non-negative and
    # deterministic (what it lights outside: the next test)
    assert np.array_equal(img, indirect(demo_scene, tmp_path / "in2.exr"))


@pytest.mark.xfail(strict=True, reason="light leaks out of a closed box through its walls: the mean 0.64 of the "
                   "light-outside render's (0.76 with one PCSS lookup per VSGL, 1.07 without indirect shadows): "
                   "behind a cluster's own plane its visibility map holds nothing that blocks (core/visibility.py), "
                   "the leak README's limitations name for a closed room on sunlit ground (docs/visibility.md)")
def test_light_inside_a_closed_box_lights_nothing_outside(demo_scene, tmp_path):
    """A spot inside the closed Diffuse Box, lifted 5 cm off the floor (no face shared with it):
    no one-bounce path leaves the box and the camera sees only its outside, so Cycles' indirect
    is 0 everywhere. Held to 1 % of the mean of the same scene with the spot where it was (the
    bench's closed-room leak with indirect shadows: 0.05 %)."""
    base = indirect(demo_scene, tmp_path / "out.exr")
    box = bpy.data.objects["Diffuse Box"]
    box.location.z += 0.05
    bpy.data.objects["Spot"].location = box.location
    img = indirect(demo_scene, tmp_path / "in.exr")
    assert img.mean() <= 0.01 * base.mean(), img.mean() / base.mean()


def test_black_albedo_gives_black_indirect(demo_scene, tmp_path, capfd):
    for m in bpy.data.materials:
        bsdf = m.node_tree.nodes["Principled BSDF"]
        bsdf.inputs["Base Color"].default_value = (0, 0, 0, 1)
        bsdf.inputs["Specular IOR Level"].default_value = 0.0
        # a black *metal* still reflects at grazing angles (F82: F → 1 as cos → 0), as in Cycles
        bsdf.inputs["Metallic"].default_value = 0.0
    assert np.all(indirect(demo_scene, tmp_path / "b.exr") == 0.0)


BACK_NORMAL = np.array([0.3, 0.2, -1.0]) / np.linalg.norm([0.3, 0.2, -1.0])


def back_facing_floor(scene, path):
    """(default render, render with the floor's custom normals facing away from its front and
    from the light — a "normal map" pointing down —, the floor's pixels)."""
    base = passes(scene, path / "base.exr")
    me = bpy.data.objects["Floor"].data
    me.normals_split_custom_set([tuple(BACK_NORMAL)] * len(me.loops))
    got = passes(scene, path / "n.exr")
    return base, got, np.abs(got["Normal"] @ BACK_NORMAL) > 0.999


def test_back_facing_custom_normals(demo_scene, tmp_path):
    """Back-facing custom normals: finite, and they reach the G-buffer — the floor's Normal pass is
    ± the custom normal (the sign: next test), the floor's pixels are the up-facing pixels of the
    default render less the box's top, and nothing else changes its Depth or Normal."""
    base, got, floor = back_facing_floor(demo_scene, tmp_path)
    up = lambda p: np.all(p["Normal"] == (0.0, 0.0, 1.0), axis=1)   # noqa: E731
    assert floor.sum() > 100 and np.array_equal(up(base), floor | up(got))
    assert np.array_equal(got["Depth"], base["Depth"])
    assert np.array_equal(got["Normal"][~floor], base["Normal"][~floor])


@pytest.mark.xfail(strict=True, reason="gpu/raster.py:83-85 turns the shading normal to the eye's side by the "
                   "interpolated normal, not the face's side: a front face's custom normal facing away is "
                   "flipped (Normal pass −n; EEVEE and Cycles keep n), so the floor is lit and bounces light "
                   "as if it faced up (floor 0.18 of its default indirect, Cycles 0.019; the rest 0.83, Cycles 0.35)")
def test_back_facing_custom_normals_shade_as_in_cycles(demo_scene, tmp_path):
    """Blender keeps a front face's custom normal as given when it faces away (EEVEE's and Cycles'
    Normal pass), so in Cycles the floor, lit and seen from the side its normals turn from, is
    near black (1.9 % of its indirect with the default normals) and bounces little (the rest
    keeps 0.35 of its indirect). VSGL: the Normal pass is n, the floor under 10 % and the rest's
    share Cycles' ± 0.15."""
    c_base = sum(cycles(demo_scene, tmp_path / "c0.exr"))
    base, got, floor = back_facing_floor(demo_scene, tmp_path)
    c_got = sum(cycles(demo_scene, tmp_path / "c.exr"))
    assert np.all(got["Normal"][floor] @ BACK_NORMAL > 0.999)
    rest = covered(got) & ~floor
    share = lambda img, ref, m: img[m].mean() / ref[m].mean()   # noqa: E731
    assert share(got["VSGL Indirect"], base["VSGL Indirect"], floor) < 0.1
    assert abs(share(got["VSGL Indirect"], base["VSGL Indirect"], rest) - share(c_got, c_base, rest)) < 0.15


def test_thousand_instances(demo_scene, tmp_path, capfd):
    """1000 boxes as 10 collection instances of a 100-box array: every pass is the render of the
    same boxes joined into one mesh from Blender's own evaluated instances (measured: relative L2
    ~1e-7, float32 rounding of the instance matrices)."""
    box = bpy.data.objects["Diffuse Box"]
    box.scale = (0.05, 0.05, 0.05)
    mod = box.modifiers.new("grid", "ARRAY")
    mod.count = 10
    mod2 = box.modifiers.new("grid2", "ARRAY")
    mod2.count = 10
    mod2.relative_offset_displace = (0, 1.5, 0)
    col = bpy.data.collections.new("Boxes")
    col.objects.link(box)
    demo_scene.collection.objects.unlink(box)          # drawn only by the instances
    for i in range(10):
        inst = bpy.data.objects.new(f"Inst{i}", None)
        inst.instance_type = "COLLECTION"
        inst.instance_collection = col
        inst.location = (0.0, 0.0, 0.2 * i)
        demo_scene.collection.objects.link(inst)
    got = passes(demo_scene, tmp_path / "i.exr")
    assert "VSGL timings" in capfd.readouterr().out
    verts, polys = [], []
    for inst in bpy.context.evaluated_depsgraph_get().object_instances:
        if inst.is_instance and inst.object.name == box.name:
            m = np.array(inst.matrix_world, np.float64)
            co = np.array([v.co for v in inst.object.data.vertices], np.float64)
            polys += [[len(verts) + i for i in p.vertices] for p in inst.object.data.polygons]
            verts += (co @ m[:3, :3].T + m[:3, 3]).tolist()
    assert len(polys) == 1000 * 6
    for i in range(10):
        bpy.data.objects.remove(bpy.data.objects[f"Inst{i}"])
    me = bpy.data.meshes.new("Joined")
    me.from_pydata(verts, [], polys)
    me.materials.append(box.data.materials[0])
    demo_scene.collection.objects.link(bpy.data.objects.new("Joined", me))
    want = passes(demo_scene, tmp_path / "j.exr")
    assert got["VSGL Indirect"].max() > 0
    for name in want:
        assert rel_l2(got[name], want[name]) < 1e-5, (name, rel_l2(got[name], want[name]))


def test_degenerate_and_nan_triangles(demo_scene, tmp_path):
    """A mesh of a zero-area, a collinear and a NaN-vertex triangle adds nothing: every pass is
    the render without it (measured bit for bit on both backends)."""
    want = passes(demo_scene, tmp_path / "clean.exr")
    me = bpy.data.meshes.new("Broken")
    nan = float("nan")
    me.from_pydata([(0, 0, 1), (0, 0, 1), (0, 0, 1), (1, 0, 1), (2, 0, 1), (nan, 0, 1), (0, 1, 1), (1, 1, 1)],
                   [], [(0, 1, 2), (0, 3, 4), (5, 6, 7)])      # zero-area, collinear, NaN vertex
    demo_scene.collection.objects.link(bpy.data.objects.new("Broken", me))
    got = passes(demo_scene, tmp_path / "d.exr")
    assert want["VSGL Indirect"].max() > 0
    for name in want:
        assert np.allclose(got[name], want[name], rtol=1e-6, atol=1e-7), name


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


@pytest.mark.slow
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


def test_cancel_in_every_stage(demo_scene):
    """should_stop turns True at each of a frame's polls in turn — before raster, between RSM
    faces, between faces of generation, after generation and the visibility maps, between shading
    chunks: every one raises Cancelled and leaves no state. A cold job's scene cache keeps no light
    views, a warm one exactly its last finished frame's, and the next frame of either is bit for
    bit a fresh job's (the warm one reusing every face)."""
    import importlib
    import itertools
    base = "bl_ext.user_default.vsgl.vsgl_addon"
    frame_pkg = importlib.import_module(f"{base}.frame")
    shading = importlib.import_module(f"{base}.core.shading")
    from bl_ext.user_default.vsgl.vsgl_addon.gpu.context import call_with_gpu_context
    from bl_ext.user_default.vsgl.vsgl_addon.gpu.raster import rasterize
    from bl_ext.user_default.vsgl.vsgl_addon.scene.cache import SceneCache
    from bl_ext.user_default.vsgl.vsgl_addon.scene.export import export_scene
    with bpy.context.temp_override(scene=demo_scene):
        depsgraph = bpy.context.evaluated_depsgraph_get()

    def frame(cache, settings, stop_after=None):
        polls = []

        def should_stop():
            polls.append(1)
            return stop_after is not None and len(polls) > stop_after
        snap = export_scene(depsgraph, 16, 9, cache=cache)
        res = call_with_gpu_context(lambda: frame_pkg.run_frame(snap, rasterize, settings, should_stop=should_stop))
        return res, len(polls)

    def cancel_at_every_poll(cache, settings, check):
        """Cancel at the first poll, the second, … (``check`` after each) until a frame has no
        poll left to cancel at: (that finished frame, the polls it made)."""
        for stop_after in itertools.count():
            try:
                res, n_polls = frame(cache, settings, stop_after)
            except shading.Cancelled:
                check()
                continue
            return res, n_polls

    def same(a, b):
        assert a.passes.keys() == b.passes.keys()
        for name in a.passes:
            assert np.array_equal(a.passes[name], b.passes[name]), name
    for backend in ("glsl", "numpy"):
        settings = frame_pkg.FrameSettings(rsm_resolution=16, vsgl_count=8, backend=backend,
                                              visibility_resolution=8, visibility_maps=4)
        fresh, n_polls = frame(SceneCache(), settings)
        cache = SceneCache()

        def nothing_kept():
            assert cache.views == {}
        after, n = cancel_at_every_poll(cache, settings, nothing_kept)
        assert n == n_polls >= 6 and "visibility maps" in fresh.timings
        assert after.stats["rsm_faces_reused"] == 0
        same(after, fresh)
        kept = dict(cache.views)

        def last_frame_kept():
            assert cache.views.keys() == kept.keys() and all(cache.views[k] is v for k, v in kept.items())
        again, n = cancel_at_every_poll(cache, settings, last_frame_kept)
        assert n >= 4 and again.stats["rsm_faces_reused"] == again.stats["rsm_faces"] > 0
        same(again, fresh)
