"""The scene cache (scene/cache.py) and the light views it keeps (reuse.py), through real renders:
instanced meshes land where Blender's own geometry is, every kind of update between animation
frames gives the image a cold render gives, and instances are never expanded."""
import os
import sys

import numpy as np
import pytest

bpy = pytest.importorskip("bpy")

from test_engine import read_exr, render_exr, rgb  # noqa: E402

sys.path.insert(0, os.path.join(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))), "bench"))

LAYER = "ViewLayer"


def _engine():
    from bl_ext.user_default.vsgl.vsgl_addon import engine
    return engine


def _frames(scene, path):
    """Render the scene's frame range as one job; (per-frame engine records, EXR paths)."""
    rec = []

    def post(*_):
        rec.append({k: (dict(v) if isinstance(v, dict) else v) for k, v in _engine().LAST_FRAME.items()})
    bpy.app.handlers.render_post.append(post)
    try:
        render_exr(scene, path, animation=True)
    finally:
        bpy.app.handlers.render_post.remove(post)
    return rec, [scene.render.frame_path(frame=f) for f in range(scene.frame_start, scene.frame_end + 1)]


def _ico(name, location, rotation, scale, me, scene):
    ob = bpy.data.objects.new(name, me)
    ob.location, ob.rotation_euler, ob.scale = location, rotation, scale
    scene.collection.objects.link(ob)
    return ob


def test_instances_land_on_blenders_geometry(demo_scene, tmp_path):
    """Three linked duplicates of one flat-shaded mesh (rotated, non-uniformly and negatively
    scaled): the cache holds the mesh once, and every covered pixel's Depth-pass point lies on
    Blender's own world geometry (a float64 BVH of ``matrix_world @ co``), with the Normal pass
    the hit face's normal; coverage matches the BVH's camera rays."""
    from mathutils import Matrix, Vector
    from mathutils.bvhtree import BVHTree
    scene = demo_scene
    scene.vsgl.direct_source = "NONE"
    import bmesh
    me = bpy.data.meshes.new("Ico")
    bm = bmesh.new()
    bmesh.ops.create_icosphere(bm, subdivisions=1, radius=0.45)
    bm.to_mesh(me)
    bm.free()
    _ico("Ico A", (-0.4, -0.2, 1.4), (0.3, 0.5, 0.9), (1.0, 1.0, 1.0), me, scene)
    _ico("Ico B", (-1.5, 1.2, 0.8), (0.0, 0.2, 0.0), (1.6, 0.6, 1.0), me, scene)
    _ico("Ico C", (-0.8, -1.6, 0.5), (1.1, 0.0, 0.4), (-0.8, 0.9, 0.7), me, scene)
    render_exr(scene, tmp_path / "f.exr")
    rec = dict(_engine().LAST_FRAME)
    assert rec["sync"]["mesh_names"].count("Ico") == 1                 # one mesh, three instances
    assert rec["sync"]["instances"] == 7
    exr = read_exr(tmp_path / "f.exr")
    w, h = 32, 18
    depth = exr[f"{LAYER}.Depth.Z"].reshape(h, w)[::-1]                 # rows bottom-to-top
    normal = np.stack([exr[f"{LAYER}.Normal.{c}"] for c in "XYZ"], -1).reshape(h, w, 3)[::-1]
    deps = bpy.context.evaluated_depsgraph_get()
    verts, polys = [], []
    for ob in scene.objects:
        if ob.type != "MESH":
            continue
        m = ob.matrix_world
        base = len(verts)
        verts += [m @ v.co for v in ob.data.vertices]
        polys += [[base + i for i in p.vertices] for p in ob.data.polygons]
    bvh = BVHTree.FromPolygons(verts, polys, all_triangles=False, epsilon=0.0)
    cam = scene.camera
    proj = np.array(cam.calc_matrix_camera(deps, x=w, y=h), np.float64)
    inv = np.linalg.inv(proj @ np.array(cam.matrix_world.inverted(), np.float64))
    eye = np.array(cam.matrix_world.translation)
    forward = -np.array(cam.matrix_world.to_3x3().col[2])
    hits = misses = 0
    extent = 8.0
    for y in range(h):
        for x in range(w):
            ndc = np.array([(x + 0.5) / w * 2 - 1, (y + 0.5) / h * 2 - 1, 1.0, 1.0])
            far = inv @ ndc
            d = far[:3] / far[3] - eye
            d /= np.linalg.norm(d)
            loc, nrm, _, _ = bvh.ray_cast(Vector(eye), Vector(d))
            covered = depth[y, x] < 1e9
            if (loc is not None) != covered:
                misses += 1
                continue
            if not covered:
                continue
            hits += 1
            p = eye + d * depth[y, x] / float(d @ forward)
            near = bvh.find_nearest(Vector(p))
            assert near[3] < 1e-4 * extent, (x, y, near[3])
            n_true = np.array(nrm) * (1 if np.dot(nrm, d) < 0 else -1)      # two-sided: towards the eye
            if any(o.name.startswith("Ico") and (Matrix(o.matrix_world).inverted() @ Vector(p)).length < 0.5
                   for o in scene.objects):
                assert float(normal[y, x] @ n_true) > 0.999, (x, y)       # flat faces: the face normal
    assert hits > 0.5 * w * h and misses <= 0.03 * w * h


@pytest.mark.parametrize("backend", ["GLSL", "NUMPY"])
def test_warm_frames_equal_cold_frames(demo_scene, tmp_path, backend):
    """One animation job whose frames change, in turn, nothing but the camera (2), an object's
    transform (3), an object's geometry (4: a modifier) and a material (5): each frame is bit for
    bit what a fresh render job of that frame alone gives, the camera-only frame reuses every RSM
    face, the transform-only one re-reads no mesh, and the cold frames read everything."""
    scene = demo_scene
    scene.vsgl.direct_source = "NONE"
    scene.vsgl.backend = backend
    scene.frame_start, scene.frame_end = 1, 5
    cam, box, sphere = scene.camera, bpy.data.objects["Diffuse Box"], bpy.data.objects["Metal Sphere"]
    mod = sphere.modifiers.new("Cast", "CAST")
    mat = bpy.data.materials["Blue Diffuse"]
    base = mat.node_tree.nodes["Principled BSDF"].inputs["Base Color"]
    steps = [(cam, "location", 2, (-5.3, -3.2, 2.3)), (box, "location", 3, (0.9, 1.0, 0.5)),
             (mod, "factor", 4, 0.8), (base, "default_value", 5, (0.8, 0.3, 0.1, 1.0))]
    for owner, prop, frame, value in steps:
        owner.keyframe_insert(prop, frame=frame - 1)
        setattr(owner, prop, value)
        owner.keyframe_insert(prop, frame=frame)
    rec, paths = _frames(scene, tmp_path / "anim_")
    assert len(rec) == 5
    total = rec[0]["sync"]["meshes"]
    assert rec[0]["sync"]["meshes_read"] == total and rec[0]["stats"]["rsm_faces_reused"] == 0
    # Blender re-evaluates an object whose modifier is animated on every frame: the sphere is read
    # again each frame, and its unchanged arrays keep the light views (content digests, reuse.py)
    assert rec[1]["sync"]["read"] == ["Metal Sphere"]
    assert rec[1]["stats"]["rsm_faces_reused"] == rec[1]["stats"]["rsm_faces"] > 0
    assert "Diffuse Box" not in rec[2]["sync"]["read"] and rec[2]["stats"]["rsm_faces_reused"] == 0
    assert "Metal Sphere" in rec[3]["sync"]["read"] and rec[3]["stats"]["rsm_faces_reused"] == 0
    assert rec[4]["stats"]["rsm_faces_reused"] == 0
    # likewise an animated material is compiled again every frame, and only it
    assert all(r["sync"]["materials_recompiled"] == ["Blue Diffuse"] for r in rec[1:])
    frames = [read_exr(p) for p in paths]
    assert rgb(frames[0], f"{LAYER}.VSGL Indirect").max() > 0
    for f in range(2, 6):
        scene.frame_set(f)
        render_exr(scene, tmp_path / f"cold_{f}.exr")
        assert _engine().LAST_FRAME["sync"]["meshes_read"] == total
        cold = read_exr(tmp_path / f"cold_{f}.exr")
        for name in (f"{LAYER}.VSGL Indirect", f"{LAYER}.VSGL Glossy"):
            assert np.array_equal(rgb(cold, name), rgb(frames[f - 1], name)), (f, name)
        assert not np.array_equal(rgb(frames[f - 1], f"{LAYER}.VSGL Indirect"),
                                  rgb(frames[f - 2], f"{LAYER}.VSGL Indirect")), f   # every step shows


def test_instances_are_never_expanded(vsgl_module, tmp_path, monkeypatch):
    """300 linked copies of a 4 000-triangle mesh (1.2 M triangles drawn): one mesh in the cache
    for all of them, and the frame's peak Python memory far below what one expanded copy of the
    drawn triangles' positions would take (1.2 M × 3 corners × 12 B = 41 MiB)."""
    from scale_scene import build_scale_scene
    bpy.ops.wm.read_homefile(use_empty=True)
    scene, mesh = build_scale_scene(1_200_000, 300, 32, 18)
    scene.render.engine = "VSGL"
    scene.vsgl.direct_source = "NONE"
    scene.vsgl.rsm_resolution = 32
    scene.vsgl.vsgl_count = 16
    monkeypatch.setenv("VSGL_TRACE_MEMORY", "1")            # memory.py: the peak of Python allocations
    render_exr(scene, tmp_path / "f.exr")
    rec = _engine().LAST_FRAME
    assert rec["sync"]["instances"] == 305 and rec["sync"]["meshes"] == 6     # the room: 5 objects
    assert rec["sync"]["mesh_bytes"] < 2 ** 20                                # one 4 000-triangle copy
    assert rec["peak_mib"] < 20.0, rec["peak_mib"]
    assert rgb(read_exr(tmp_path / "f.exr"), f"{LAYER}.VSGL Indirect").max() > 0
