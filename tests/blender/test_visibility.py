"""Indirect visibility (core/visibility.py, gpu/visibility.py) against what must hold: no light
through a closed wall of any thickness, the brute force's ray-cast shadows on a real scene, a
wide cluster's penumbra seen from its shadow points against the ray cast, no self-shadowing on open geometry, and the GLSL
kernels in parity with the numpy reference; a sunlit house does not light its own inside."""
import importlib
import math
import os
import sys

import numpy as np
import pytest

bpy = pytest.importorskip("bpy")
pytest.importorskip("embreex")

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(ROOT, "bench"))
sys.path.insert(0, os.path.join(ROOT, "tests", "core"))
import scenes  # noqa: E402
import visibility as bench_vis  # noqa: E402

W, H = 64, 36


@pytest.fixture(scope="module")
def pkg(vsgl_module):
    return importlib.import_module("bl_ext.user_default.vsgl.vsgl_addon")


def core_modules(pkg, *names):
    """The installed extension's ``core.<name>`` modules, in order."""
    return tuple(importlib.import_module(f"{pkg.__name__}.core.{n}") for n in names)


def gpu_call(fn):
    from bl_ext.user_default.vsgl.vsgl_addon.gpu.context import call_with_gpu_context
    return call_with_gpu_context(fn)


def snapshot_of(pkg, name, wall=0.1):
    bpy.ops.wm.read_homefile(use_empty=True)
    scene = scenes.build(name, W, H, wall=wall)
    export = importlib.import_module(f"{pkg.__name__}.scene.export")
    with bpy.context.temp_override(scene=scene, view_layer=scene.view_layers[0]):
        return export.export_scene(bpy.context.evaluated_depsgraph_get(), W, H)


def frame(pkg, snap, **kw):
    from bl_ext.user_default.vsgl.vsgl_addon.gpu.raster import rasterize
    st = pkg.frame.FrameSettings(rsm_resolution=64, clustering="importance", vsgl_count=64, **kw)
    img = gpu_call(lambda: pkg.frame.run_frame(snap, rasterize, st)).passes["VSGL Indirect"]
    assert np.isfinite(img).all() and (img >= 0).all()
    return np.asarray(img, np.float64).reshape(H, W, 3)[::-1].reshape(-1, 3)


@pytest.mark.parametrize("backend", ["glsl", "numpy"])
def test_closed_wall_does_not_leak(pkg, backend):
    """Room B behind a closed 10 cm wall: ≤ 2 % of room A's bounce light with shadows (Cycles:
    0), and well over that without them — the test can fail."""
    snap = snapshot_of(pkg, "two_rooms")
    on = bench_vis.leak(frame(pkg, snap, backend=backend), W, H)
    off = bench_vis.leak(frame(pkg, snap, backend=backend, visibility="off"), W, H)
    assert off > 0.1
    assert on <= 0.02


@pytest.mark.parametrize("wall", [0.01, 0.2])
def test_thin_and_thick_walls(pkg, wall):
    snap = snapshot_of(pkg, "two_rooms", wall=wall)
    assert bench_vis.leak(frame(pkg, snap, backend="glsl"), W, H) <= 0.02


def test_shadows_follow_the_ray_cast_brute_force(pkg):
    """The bench's ``occluded`` room: against the brute force with every pair ray cast, VSGL with
    shadows is far closer than without, and its mean within 10 %."""
    from bl_ext.user_default.vsgl.vsgl_addon.gpu.raster import rasterize
    metrics = importlib.import_module(f"{pkg.__name__}.core.metrics")
    snap = snapshot_of(pkg, "occluded")
    st = pkg.frame.FrameSettings(rsm_resolution=32, indirect="reference")
    ref = gpu_call(lambda: pkg.frame.run_frame(snap, rasterize, st)).passes["VSGL Indirect"]
    ref = np.asarray(ref, np.float64).reshape(H, W, 3)[::-1].reshape(-1, 3)
    on = frame(pkg, snap, backend="glsl")
    off = frame(pkg, snap, backend="glsl", visibility="off")
    assert metrics.relmse(on, ref) < 0.25 * metrics.relmse(off, ref)
    assert abs(on.mean() / ref.mean() - 1.0) < 0.1


def _synthetic(pkg, quads, light, cam, w=40, h=24):
    syn = importlib.import_module(f"{pkg.__name__}.core.synthetic")
    vsgl = importlib.import_module(f"{pkg.__name__}.core.vsgl")
    rsm = syn.spot_rsm(quads, light[0], light[1], light[2], 32, light[3])
    gb = syn.camera_gbuffer(quads, cam[0], cam[1], cam[2], w, h)
    vs = vsgl.generate(rsm, "importance", count=32)
    tris = syn.quad_triangles(quads)
    geom = {"pos": tris.reshape(-1, 3).astype(np.float32),      # world = the maps' frame + origin
            "nor": np.repeat([q.normal for q in quads], 6, 0).astype(np.float32)}
    return rsm, gb, vs, geom


def _maps(pkg, vs, geom):
    cvis = importlib.import_module(f"{pkg.__name__}.core.visibility")
    gvis = importlib.import_module(f"{pkg.__name__}.gpu.visibility")
    maps = cvis.build_maps(vs, resolution=32)
    maps.atlas = gpu_call(lambda: gvis.download_atlas(gvis.render_maps(geom, maps, far=100.0)))
    return maps


def test_a_wide_clusters_shadow_is_seen_from_its_points(pkg):
    """A spot-lit floor 4 m wide, a 0.8 m wall across it, a receiver wall 2.7 m behind that: how
    much of the floor a receiver sees over the low wall grows with its height — a penumbra from
    0.12 to 0.51 of the light. Against the ray-cast brute force over the same RSM, the ratio of 8
    clusters each seen from its own centre is wrong by a step per cluster; seen from 4 points of
    each (the visibility clusters, core/vsgl.generate_levels) it follows the penumbra (measured:
    mean |error| 0.200 from one point, 0.028 from four)."""
    syn, cvis, shading, reference, raycast, vsgl = core_modules(pkg, "synthetic", "visibility", "shading",
                                                                 "reference", "raycast", "vsgl")
    Q = syn.Quad
    quads = [Q((-3, -3, 0), (6, 0, 0), (0, 6, 0), albedo=(0.5, 0.5, 0.5)),
             Q((0.3, -3, 0), (0, 0, 0.8), (0, 6, 0)),             # the low wall, facing the light
             Q((3, -3, 0), (0, 0, 2.5), (0, 6, 0))]               # the receivers, facing −x
    rsm = syn.spot_rsm(quads, (-1.0, 0.0, 3.0), (0.0, 0.0, -1.0), math.radians(70), 32, np.array([30.0] * 3))
    fwd = np.array([4.0, 0.0, -1.0]) / np.linalg.norm([4.0, 0.0, -1.0])
    gb = syn.camera_gbuffer(quads, (-1.0, 0.0, 2.0), fwd, math.radians(60), 40, 24)
    tris = syn.quad_triangles(quads)
    geom = {"pos": tris.reshape(-1, 3).astype(np.float32),
            "nor": np.repeat([q.normal for q in quads], 6, 0).astype(np.float32)}
    occ = raycast.Occluders(tris, engine="embree")
    free = reference.vpl_brute_force(gb, rsm).total.sum(1)
    shad = reference.vpl_brute_force(gb, rsm, occluders=occ).total.sum(1)
    wall = gb.valid & (gb.position[:, 0] > 2.99) & (free > 0)
    expect = shad[wall] / free[wall]
    assert expect.max() - expect.min() > 0.3                 # a penumbra across the wall
    errors = []
    for points in (1, 4):
        _, vis = vsgl.generate_levels(rsm, "importance", counts=(8, 8 * points))
        maps = _maps(pkg, vis, geom)
        r = cvis.frame_ratio(gb, vis, maps, shading.variance_floor(vis, np.float64), 40, 24, 1)[:, 0]
        errors.append(float(np.abs(r[wall] - expect).mean()))
    assert errors[1] < 0.5 * errors[0] and errors[1] < 0.05, errors


def test_a_sunlit_houses_walls_do_not_light_its_inside(pkg):
    """A closed 4 × 4 × 3 m house (10 cm walls and roof, each face one-sided) on a 20 m ground, a
    spot on the ground and two of its walls from outside, receivers inside: the ray cast gives
    them nothing. Its outer walls' clusters, and those folded over the walls' corners, see the
    inside past their own culled surface (core/visibility.py); with the visibility levels cut
    at folds and no light behind a cluster (visibility.behind_planes) the light-weighted ratio
    inside is ≤ 0.01 (measured 0.0016 / 0.0008 at 8 / 16 VSGLs; before, 0.063 / 0.046)."""
    syn, cvis, shading, reference, raycast, vsgl = core_modules(pkg, "synthetic", "visibility", "shading",
                                                                 "reference", "raycast", "vsgl")
    Q = syn.Quad
    o, i = 2.1, 2.0
    quads = [Q((-10, -10, 0), (20, 0, 0), (0, 20, 0), albedo=(0.5, 0.5, 0.5)),
             Q((-o, -o, 0), (0, 0, 3.1), (0, 2 * o, 0)), Q((o, -o, 0), (0, 2 * o, 0), (0, 0, 3.1)),
             Q((-o, -o, 0), (2 * o, 0, 0), (0, 0, 3.1)), Q((-o, o, 0), (0, 0, 3.1), (2 * o, 0, 0)),
             Q((-o, -o, 3.1), (2 * o, 0, 0), (0, 2 * o, 0)),                       # outside, facing out
             Q((-i, -i, 0), (0, 2 * i, 0), (0, 0, 3)), Q((i, -i, 0), (0, 0, 3), (0, 2 * i, 0)),
             Q((-i, -i, 0), (0, 0, 3), (2 * i, 0, 0)), Q((-i, i, 0), (2 * i, 0, 0), (0, 0, 3)),
             Q((-i, -i, 3), (0, 2 * i, 0), (2 * i, 0, 0))]                         # inside, facing in
    axis = np.array([7.0, 5.0, -5.5]) / np.linalg.norm([7.0, 5.0, -5.5])
    rsm = syn.spot_rsm(quads, (-7.0, -5.0, 6.0), axis, math.radians(60), 32, np.array([300.0] * 3))
    fwd = np.array([0.3, 1.0, -0.5]) / np.linalg.norm([0.3, 1.0, -0.5])
    gb = syn.camera_gbuffer(quads, (0.0, -1.6, 1.5), fwd, math.radians(70), 40, 24)
    tris = syn.quad_triangles(quads)
    geom = {"pos": tris.reshape(-1, 3).astype(np.float32),
            "nor": np.repeat([q.normal for q in quads], 6, 0).astype(np.float32)}
    free = reference.vpl_brute_force(gb, rsm).total.sum(1)
    shad = reference.vpl_brute_force(gb, rsm, occluders=raycast.Occluders(tris, engine="embree")).total.sum(1)
    inside = gb.valid & (free > 0)
    assert inside.sum() > 400 and shad[inside].max() == 0.0
    for count in (8, 16):
        _, vis = vsgl.generate_levels(rsm, "importance", counts=(count, 4 * count))
        maps = cvis.build_maps(vis, resolution=32, max_maps=256)
        gvis = importlib.import_module(f"{pkg.__name__}.gpu.visibility")
        maps.atlas = gpu_call(lambda: gvis.download_atlas(gvis.render_maps(geom, maps, far=100.0)))
        r = cvis.frame_ratio(gb, vis, maps, shading.variance_floor(vis, np.float64), 40, 24, 1)[:, 0]
        assert (r[inside] * free[inside]).sum() / free[inside].sum() <= 0.01, count


def test_open_room_is_not_shadowed(pkg):
    """Wall and floor meeting at a corner, nothing between them (the ray-cast oracle: V ≡ 1): the
    ratio stays near 1, also at the wall's foot where every VSGL's own surface and the receiver's
    meet (the self-shadowing and contact traps). Measured: mean 0.99999 / 0.99996
    (diffuse/glossy), minimum 0.992 (0.98 and 0.84 while the receiver-plane depth was clamped to
    half the receiver's, core/visibility._tap)."""
    syn = importlib.import_module(f"{pkg.__name__}.core.synthetic")
    cvis = importlib.import_module(f"{pkg.__name__}.core.visibility")
    shading = importlib.import_module(f"{pkg.__name__}.core.shading")
    quads, light, cam = syn.wall_and_floor()
    rsm, gb, vs, geom = _synthetic(pkg, quads, light, cam)
    maps = _maps(pkg, vs, geom)
    r = cvis.frame_ratio(gb, vs, maps, shading.variance_floor(vs, np.float64), 40, 24, 1)[gb.valid]
    assert r.mean() >= 0.999 and r.min() >= 0.98


def test_convex_emitter_does_not_shadow_itself(pkg):
    """A lit box on a floor: its VSGLs' means lie inside it; lifted (VSGLSet.lift) they light the
    floor around it as the ray-cast brute force does (ratio of shadowed to unshadowed)."""
    syn, cvis, shading, reference, raycast = core_modules(pkg, "synthetic", "visibility", "shading", "reference",
                                                          "raycast")
    Q = syn.Quad
    box = [Q((-0.5, -0.5, 1.0), (1, 0, 0), (0, 1, 0)), Q((-0.5, -0.5, 0), (0, 0, 1), (0, 1, 0)),
           Q((0.5, -0.5, 0), (0, 1, 0), (0, 0, 1)), Q((-0.5, -0.5, 0), (1, 0, 0), (0, 0, 1)),
           Q((-0.5, 0.5, 0), (0, 0, 1), (1, 0, 0))]          # one-sided quads facing out
    floor = Q((-3, -3, 0), (6, 0, 0), (0, 6, 0), albedo=(0.5, 0.5, 0.5))
    quads = [floor] + box
    light = ((-1.5, -1.2, 2.5), np.array([1.5, 1.2, -1.8]) / np.linalg.norm([1.5, 1.2, -1.8]), math.radians(50),
             np.array([30.0, 30.0, 30.0]))
    cam = ((-3.0, -2.5, 2.5), np.array([3.0, 2.5, -2.3]) / np.linalg.norm([3.0, 2.5, -2.3]), math.radians(60))
    rsm, gb, vs, geom = _synthetic(pkg, quads, light, cam)
    assert vs.lift.max() > 0.05            # some clusters wrap the box's edge
    maps = _maps(pkg, vs, geom)
    occ = raycast.Occluders(syn.quad_triangles(quads), engine="embree")
    free = reference.vpl_brute_force(gb, rsm).total.sum(1)
    shad = reference.vpl_brute_force(gb, rsm, occluders=occ).total.sum(1)
    floor_px = gb.valid & (gb.position[:, 2] < 1e-6) & (free > 0)
    r = cvis.frame_ratio(gb, vs, maps, shading.variance_floor(vs, np.float64), 40, 24, 1)
    ratio_vsgl = r[floor_px].mean(1)
    ratio_ref = shad[floor_px] / free[floor_px]
    assert abs(ratio_vsgl.mean() - ratio_ref.mean()) < 0.1
    # and the answer does not hinge on the lift's ε (a centre on its faceted surface did)
    cvis_maps = cvis.build_maps(vs, resolution=32, eps=4.0 * maps.eps)
    gvis = importlib.import_module(f"{pkg.__name__}.gpu.visibility")
    cvis_maps.atlas = gpu_call(lambda: gvis.download_atlas(gvis.render_maps(geom, cvis_maps, far=100.0)))
    r4 = cvis.frame_ratio(gb, vs, cvis_maps, shading.variance_floor(vs, np.float64), 40, 24, 1)
    assert np.abs(r4 - r)[gb.valid].mean() < 0.01


def test_ratio_parity_numpy_glsl(pkg):
    """The GLSL ratio and upsampling against the numpy reference on the same maps, under the
    paper's receiver model and the planar one (the ratio's weights are Eq. 3's under both)."""
    syn = importlib.import_module(f"{pkg.__name__}.core.synthetic")
    cvis = importlib.import_module(f"{pkg.__name__}.core.visibility")
    shading = importlib.import_module(f"{pkg.__name__}.core.shading")
    gshade = importlib.import_module(f"{pkg.__name__}.gpu.shade")
    quads, light, cam = syn.wall_and_floor()
    quads.append(syn.Quad((0.3, -1.2, 0.0), (0, 0, 1.2), (0, 1.5, 0)))      # a blocker
    rsm, gb, vs, geom = _synthetic(pkg, quads, light, cam)
    maps = _maps(pkg, vs, geom)
    w, h = 40, 24
    for scale, model in ((1, "pg2015"), (2, "pg2015"), (1, "planar"), (2, "planar")):
        ref = shading.shade(gb, vs, model, dtype=np.float64)
        r = cvis.frame_ratio(gb, vs, maps, shading.variance_floor(vs, np.float64), w, h, scale)
        assert r.min() < 0.5                  # the blocker casts a shadow
        ref_d, ref_g = ref.diffuse * r[:, :1], ref.glossy * r[:, 1:]
        out = gpu_call(lambda: gshade.shade(gb, vs, model=model, width=w, visibility=(maps, scale)))
        for a, b in ((out.diffuse, ref_d), (out.glossy, ref_g)):
            err = np.abs(np.asarray(a, np.float64) - b)
            # float32 tap directions may fall in the neighbouring texel: a few pixels differ by a tap
            assert np.mean(err) <= 2e-3 * np.abs(b).max()
            assert np.percentile(err, 95) <= 1e-2 * np.abs(b).max()


def test_convex_room_skips_visibility(pkg):
    """The bench's ``open_room`` (floor and two walls, all facing in): nothing can occlude, so the
    frame pays nothing for shadows and its image is the unshadowed one, bit for bit."""
    from bl_ext.user_default.vsgl.vsgl_addon.gpu.raster import rasterize
    snap = snapshot_of(pkg, "open_room")
    st = pkg.frame.FrameSettings(rsm_resolution=32, clustering="importance", vsgl_count=32, backend="glsl")
    on = gpu_call(lambda: pkg.frame.run_frame(snap, rasterize, st))
    assert on.stats["visibility"].startswith("skipped")
    assert "visibility maps" not in on.timings
    st.visibility = "off"
    off = gpu_call(lambda: pkg.frame.run_frame(snap, rasterize, st))
    np.testing.assert_array_equal(on.passes["VSGL Indirect"], off.passes["VSGL Indirect"])
