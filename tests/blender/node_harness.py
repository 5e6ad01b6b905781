"""Blender as the oracle of the node compiler: a grid of planes, one material each, rendered by
Cycles (its Diffuse Color / Glossy Color / Normal passes at one sample, box filter at the pixel
centre) and by VSGL's raster (the G-buffer as bpy.ops.vsgl.export_buffers writes it).

``node_scene(builds)``: ``builds[i](tree)`` returns the socket whose value cell i shows; it is
plugged into a Diffuse BSDF's Color (a float through Blender's implicit conversion), so Cycles'
Diffuse Color pass is exactly that value (clamped at 0) and VSGL's raw base colour input holds
the same. ``shader_scene(builds)``: ``builds[i](tree)`` returns a shader socket for the output.
Each plane is 2 m wide with UVs 0..1 and its own Generated coordinates; cell i covers pixels
``cells(img)[i]`` (rows bottom-to-top, as the core's arrays).
"""
import math
import os

import numpy as np

import bpy

CELL = 16          # pixels per cell side
GAP = 0.25         # metres between planes


def _plane(name, x, y, subdivide=0):
    me = bpy.data.meshes.new(name)
    n = 2 ** subdivide + 1
    g = np.linspace(-1.0, 1.0, n)
    verts = [(float(u), float(v), 0.0) for v in g for u in g]
    faces = [(j * n + i, j * n + i + 1, (j + 1) * n + i + 1, (j + 1) * n + i) for j in range(n - 1) for i in range(n - 1)]
    me.from_pydata(verts, [], faces)
    uv = me.uv_layers.new(name="UVMap")
    for poly in me.polygons:
        for li in poly.loop_indices:
            co = me.vertices[me.loops[li].vertex_index].co
            uv.data[li].uv = ((co.x + 1) / 2, (co.y + 1) / 2)
    ob = bpy.data.objects.new(name, me)
    ob.location = (x, y, 0.0)
    return ob


def grid_scene(n, cols=None, subdivide=0):
    """A fresh file with n planes in a grid, an orthographic camera seeing exactly the grid at
    CELL pixels a plane, and a sun. Returns (scene, objects)."""
    bpy.ops.wm.read_homefile(use_empty=True)
    scene = bpy.data.scenes.new("nodes")
    cols = cols or int(math.ceil(math.sqrt(n)))
    rows = int(math.ceil(n / cols))
    pitch = 2.0 + GAP
    # cell centres; the camera sees cols·pitch × rows·pitch metres
    obs = []
    for i in range(n):
        r, c = divmod(i, cols)
        ob = _plane(f"Cell{i:02d}", (c - (cols - 1) / 2) * pitch, (r - (rows - 1) / 2) * pitch, subdivide)
        scene.collection.objects.link(ob)
        obs.append(ob)
    scene.render.resolution_x, scene.render.resolution_y = cols * CELL, rows * CELL
    scene.render.resolution_percentage = 100
    cam = bpy.data.objects.new("Cam", bpy.data.cameras.new("Cam"))
    cam.data.type = "ORTHO"
    cam.data.ortho_scale = max(cols, rows) * pitch
    cam.data.sensor_fit = "AUTO"
    cam.location = (0.0, 0.0, 5.0)
    scene.collection.objects.link(cam)
    scene.camera = cam
    sun = bpy.data.objects.new("Sun", bpy.data.lights.new("Sun", "SUN"))
    sun.location = (0, 0, 3)
    sun.rotation_euler = (0.3, 0.2, 0.0)
    scene.collection.objects.link(sun)
    scene.render.engine = "VSGL"
    if bpy.context.window is not None:
        bpy.context.window.scene = scene
    scene["grid"] = (cols, rows)
    return scene, obs


def _assign(ob, mat):
    ob.data.materials.clear()
    ob.data.materials.append(mat)


def new_material(name, diffuse=False):
    """(material, tree, socket to plug into): a material with only its Material Output (the
    Surface socket), or a Diffuse BSDF into it (its Color socket)."""
    mat = bpy.data.materials.new(name)
    tree = mat.node_tree
    for nd in list(tree.nodes):
        if nd.type != "OUTPUT_MATERIAL":
            tree.nodes.remove(nd)
    surface = tree.nodes["Material Output"].inputs["Surface"]
    if not diffuse:
        return mat, tree, surface
    diff = tree.nodes.new("ShaderNodeBsdfDiffuse")
    tree.links.new(diff.outputs["BSDF"], surface)
    return mat, tree, diff.inputs["Color"]


def node_scene(builds, subdivide=0):
    """Planes whose Diffuse BSDF Color is ``builds[i](tree)`` (an output socket)."""
    return _scene(builds, subdivide, "Node", True)


def shader_scene(builds, subdivide=0):
    """Planes whose Material Output Surface is ``builds[i](tree)`` (a shader socket)."""
    return _scene(builds, subdivide, "Shader", False)


def _scene(builds, subdivide, prefix, diffuse):
    scene, obs = grid_scene(len(builds), subdivide=subdivide)
    for i, (ob, build) in enumerate(zip(obs, builds)):
        mat, tree, sock = new_material(f"{prefix}{i:02d}", diffuse)
        tree.links.new(build(tree), sock)
        _assign(ob, mat)
    return scene


def cells(img, scene):
    """Split a (h·w, k) image (rows bottom-to-top) into the grid's (CELL·CELL, k) cells, cell 0
    at the bottom left."""
    cols, rows = scene["grid"]
    a = np.asarray(img).reshape(rows * CELL, cols * CELL, -1)
    return [a[r * CELL:(r + 1) * CELL, c * CELL:(c + 1) * CELL].reshape(CELL * CELL, -1)
            for r in range(rows) for c in range(cols)]


def cycles_passes(scene, tmp_path, passes=("DiffCol", "GlossCol", "Normal")):
    """Cycles' data passes at one sample, the sample at each pixel's centre (box filter 0.01 px):
    name → (h·w, 3) float32, rows bottom-to-top."""
    import OpenEXR
    engine = scene.render.engine
    try:
        scene.render.engine = "CYCLES"
        c = scene.cycles
        c.samples = 1
        c.use_denoising = False
        c.use_adaptive_sampling = False
        c.pixel_filter_type = "BOX"
        c.filter_width = 0.01
        c.max_bounces = 1
        c.device = "CPU"
        vl = scene.view_layers[0]
        vl.use_pass_diffuse_color = True
        vl.use_pass_glossy_color = True
        vl.use_pass_normal = True
        scene.render.image_settings.media_type = "MULTI_LAYER_IMAGE"
        scene.render.image_settings.color_depth = "32"
        path = os.path.join(str(tmp_path), "cycles_passes.exr")
        scene.render.filepath = path
        with bpy.context.temp_override(scene=scene):
            bpy.ops.render.render(write_still=True, scene=scene.name)
    finally:
        scene.render.engine = engine
    ch = {}
    with OpenEXR.File(path, separate_channels=True) as f:
        for part in f.parts:
            ch.update(part.channels)
    w, h = scene.render.resolution_x, scene.render.resolution_y
    out = {}
    for p in passes:
        comps = ("X", "Y", "Z") if p == "Normal" else ("R", "G", "B")
        label = {"DiffCol": "Diffuse Color", "GlossCol": "Glossy Color", "Normal": "Normal"}[p]
        names = [f"ViewLayer.{label}.{c}" for c in comps]
        a = np.stack([np.asarray(ch[k].pixels, np.float32) for k in names], -1)
        out[p] = a.reshape(h, w, 3)[::-1].reshape(-1, 3)
    return out


def vsgl_gbuffer(scene, tmp_path):
    """(origin, GBuffer) of the frame as bpy.ops.vsgl.export_buffers writes them (GLSL raster)."""
    import importlib
    path = os.path.join(str(tmp_path), "buffers.exr")
    with bpy.context.temp_override(scene=scene):
        assert bpy.ops.vsgl.export_buffers(filepath=path) == {"FINISHED"}
    buffers_exr = importlib.import_module("bl_ext.user_default.vsgl.vsgl_addon.buffers_exr")
    origin, gbuf, _ = buffers_exr.read(path)
    return origin, gbuf


def cycles_diffcol(scene, tmp_path):
    return cycles_passes(scene, tmp_path, ("DiffCol",))["DiffCol"]


def vsgl_albedo_input(scene, tmp_path):
    """The raw base colour each pixel's compiled material produced (0 off the planes)."""
    _, gbuf = vsgl_gbuffer(scene, tmp_path)
    base = np.where(gbuf.valid[:, None], gbuf.material.base, 0.0)
    return base
