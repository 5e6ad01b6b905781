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


def _blender_triangles(scene):
    """Blender's own evaluated world geometry, every instance expanded in float64 (mathutils):
    ``(vertices, polygons, flat-shaded objects' world → object matrices)``."""
    from mathutils import Matrix
    verts, polys, flat = [], [], []
    deps = bpy.context.evaluated_depsgraph_get()
    for inst in deps.object_instances:
        ob = inst.object
        if ob.type != "MESH" or not len(ob.data.polygons):
            continue
        m = Matrix(inst.matrix_world)
        base = len(verts)
        verts += [m @ v.co for v in ob.data.vertices]
        polys += [[base + i for i in p.vertices] for p in ob.data.polygons]
        if not ob.data.polygons[0].use_smooth:
            flat.append(m.inverted())
    return verts, polys, flat


def _check_depth_and_normals(scene, exr_path, w, h, flat_radius):
    """Every covered pixel's Depth-pass point lies on Blender's world geometry (a float64 BVH of
    :func:`_blender_triangles`), coverage matches the BVH's camera rays through pixel centres,
    and on flat-shaded objects (points within ``flat_radius`` of their origin) the Normal pass
    is the hit face's normal."""
    from mathutils import Vector
    from mathutils.bvhtree import BVHTree
    exr = read_exr(exr_path)
    depth = exr[f"{LAYER}.Depth.Z"].reshape(h, w)[::-1]                 # rows bottom-to-top
    normal = np.stack([exr[f"{LAYER}.Normal.{c}"] for c in "XYZ"], -1).reshape(h, w, 3)[::-1]
    verts, polys, flat = _blender_triangles(scene)
    bvh = BVHTree.FromPolygons(verts, polys, all_triangles=False, epsilon=0.0)
    cam = scene.camera
    proj = np.array(cam.calc_matrix_camera(bpy.context.evaluated_depsgraph_get(), x=w, y=h), np.float64)
    inv = np.linalg.inv(proj @ np.array(cam.matrix_world.inverted(), np.float64))
    eye = np.array(cam.matrix_world.translation)
    forward = -np.array(cam.matrix_world.to_3x3().col[2])
    hits = misses = normals = 0
    for y in range(h):
        for x in range(w):
            far = inv @ np.array([(x + 0.5) / w * 2 - 1, (y + 0.5) / h * 2 - 1, 1.0, 1.0])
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
            assert near[3] < 1e-3, (x, y, near[3])
            n_true = np.array(nrm) * (1 if np.dot(nrm, d) < 0 else -1)      # two-sided: towards the eye
            if any((m @ Vector(p)).length < flat_radius for m in flat):
                assert float(normal[y, x] @ n_true) > 0.999, (x, y)       # flat faces: the face normal
                normals += 1
    return hits, misses, normals


def test_instances_land_on_blenders_geometry(demo_scene, tmp_path):
    """Three linked duplicates of one flat-shaded mesh (rotated, non-uniformly and negatively
    scaled): the cache holds the mesh once, every covered pixel's Depth-pass point lies on
    Blender's own world geometry, with the Normal pass the hit face's normal, and coverage
    matches Blender's camera rays."""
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
    hits, misses, normals = _check_depth_and_normals(scene, tmp_path / "f.exr", 32, 18, 0.5)
    assert hits > 0.5 * 32 * 18 and misses <= 0.03 * 32 * 18 and normals > 0


def test_geometry_nodes_instances_text_and_curves(demo_scene, tmp_path):
    """Geometry Nodes instances (16 cubes on a grid's points), a text and a bevelled curve: the
    16 instances share one mesh, the text and the curve are read once each (Blender lists them
    and, again, the mesh they generate: they were drawn twice before) and all of it lands on
    Blender's own evaluated geometry."""
    scene = demo_scene
    scene.vsgl.direct_source = "NONE"
    src = bpy.data.objects.new("Scatter Source", bpy.data.meshes.new("Scatter Cube"))
    import bmesh
    bm = bmesh.new()
    bmesh.ops.create_cube(bm, size=1.0)
    bm.to_mesh(src.data)
    bm.free()
    src.location = (0.0, 0.0, -30.0)                    # out of view: only its instances are seen
    scene.collection.objects.link(src)
    ng = bpy.data.node_groups.new("Scatter", "GeometryNodeTree")
    ng.interface.new_socket("Geometry", in_out="INPUT", socket_type="NodeSocketGeometry")
    ng.interface.new_socket("Geometry", in_out="OUTPUT", socket_type="NodeSocketGeometry")
    out = ng.nodes.new("NodeGroupOutput")
    grid = ng.nodes.new("GeometryNodeMeshGrid")
    grid.inputs["Vertices X"].default_value = grid.inputs["Vertices Y"].default_value = 4
    grid.inputs["Size X"].default_value = grid.inputs["Size Y"].default_value = 2.0
    scatter = ng.nodes.new("GeometryNodeInstanceOnPoints")
    scatter.inputs["Scale"].default_value = (0.25, 0.25, 0.25)
    info = ng.nodes.new("GeometryNodeObjectInfo")
    info.inputs["Object"].default_value = src
    ng.links.new(grid.outputs["Mesh"], scatter.inputs["Points"])
    ng.links.new(info.outputs["Geometry"], scatter.inputs["Instance"])
    ng.links.new(scatter.outputs["Instances"], out.inputs["Geometry"])
    host = bpy.data.objects.new("Scatter Host", bpy.data.meshes.new("Scatter Host"))
    host.location = (-0.5, 0.0, 0.3)
    host.modifiers.new("Scatter", "NODES").node_group = ng
    scene.collection.objects.link(host)
    text = bpy.data.objects.new("Label", bpy.data.curves.new("Label", "FONT"))
    text.data.body, text.data.extrude, text.data.size = "VSGL", 0.05, 0.6
    text.location, text.rotation_euler = (-1.0, -1.5, 0.8), (1.4, 0.0, -0.9)
    scene.collection.objects.link(text)
    curve = bpy.data.curves.new("Ring", "CURVE")
    curve.dimensions, curve.bevel_depth = "3D", 0.08
    spline = curve.splines.new("POLY")
    spline.points.add(7)
    for i, pt in enumerate(spline.points):
        a = 2 * np.pi * i / 8
        pt.co = (0.6 * np.cos(a), 0.6 * np.sin(a), 0.0, 1.0)
    spline.use_cyclic_u = True
    ring = bpy.data.objects.new("Ring", curve)
    ring.location = (-2.0, 1.0, 1.0)
    scene.collection.objects.link(ring)
    render_exr(scene, tmp_path / "f.exr")
    rec = dict(_engine().LAST_FRAME)
    names = rec["sync"]["mesh_names"]
    assert names.count("Scatter Cube") == 2            # the source object's mesh, the instances' mesh
    assert rec["sync"]["read"].count("Label") == 1 and rec["sync"]["read"].count("Ring") == 1
    assert rec["sync"]["instances"] == 4 + 1 + 16 + 2     # demo, source, scattered cubes, text, ring
    hits, misses, _ = _check_depth_and_normals(scene, tmp_path / "f.exr", 32, 18, 0.0)
    assert hits > 0.5 * 32 * 18 and misses <= 0.03 * 32 * 18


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
