"""Evaluated depsgraph → :class:`SceneSnapshot` of plain numpy arrays.

The only module that reads ``bpy`` data for a frame. Meshes are taken after modifiers and with
instancing resolved (``depsgraph.object_instances``), triangulated with ``loop_triangles``, and
expanded per corner so custom, smooth and flat normals come through ``corner_normals`` exactly as
Blender shades them.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .materials import material_warnings
from .lights import export_lights
from .world import export_world


#: an object's ray visibility as bits (Cycles ``object_ray_visibility``): hidden from diffuse rays,
#: from glossy rays, from the camera. Shadow visibility is not modelled: an RSM holds one surface
#: per texel, so an object that bounces light but casts no shadow has no place in it.
RAY_BITS = {"visible_diffuse": 1, "visible_glossy": 2, "visible_camera": 4}


def ray_class(obj):
    """The bits of :data:`RAY_BITS` an object has switched off (0: visible to every ray)."""
    return sum(bit for name, bit in RAY_BITS.items() if not getattr(obj, name, True))


@dataclass
class SceneSnapshot:
    #: per-corner world positions (T·3, 3) float64 and normals
    positions: np.ndarray
    normals: np.ndarray
    #: the frame's compiled materials (scene/nodes CompiledMaterial), row 0 = faces without one
    materials: list
    lights: list
    camera: dict | None
    width: int
    height: int
    warnings: list = field(default_factory=list)
    #: per-corner material rows
    material_rows: np.ndarray | None = None
    #: per-corner float32 vertex attributes the materials read (uv0, uv1 (T·3, 2); col0, col1,
    #: tan (T·3, 4)), filled per material from the UV maps / attributes it names
    attributes: dict = field(default_factory=dict)
    #: per-corner row of the object table, and that table: (objects, OBJECT_TEXELS, 4) float32
    object_rows: np.ndarray | None = None
    objects: np.ndarray | None = None
    #: image key → (h, w, 4) float32 scene-linear associated-alpha pixels, rows bottom-to-top
    images: dict = field(default_factory=dict)
    #: per-corner ray visibility bits (:data:`RAY_BITS`) of the object, or None (all visible)
    ray_class: np.ndarray | None = None
    #: the name of each object-table row (messages)
    object_names: list = field(default_factory=list)

    @property
    def n_triangles(self):
        return self.positions.shape[0] // 3

    def bounds(self):
        if self.positions.shape[0] == 0:
            return np.zeros(3), np.zeros(3)
        return self.positions.min(0), self.positions.max(0)


def _attribute_vec4(attr, tri_v, tri_l, tri_f):
    """A mesh attribute (any domain/type) → per-corner (T·3, 4) float32 (x, y, z, 1-padded)."""
    n = len(attr.data)
    dt = attr.data_type
    if dt in ("FLOAT_COLOR", "BYTE_COLOR"):
        a = np.empty(n * 4, np.float32)
        attr.data.foreach_get("color", a)        # scene linear for byte colours too
        a = a.reshape(n, 4)
    elif dt in ("FLOAT_VECTOR", "FLOAT2"):
        k = 3 if dt == "FLOAT_VECTOR" else 2
        a = np.empty(n * k, np.float32)
        attr.data.foreach_get("vector", a)
        a = np.concatenate([a.reshape(n, k), np.zeros((n, 3 - k), np.float32), np.ones((n, 1), np.float32)], 1)
    elif dt in ("FLOAT", "INT", "BOOLEAN", "INT8"):
        a = np.empty(n, np.float32 if dt == "FLOAT" else np.int32)
        attr.data.foreach_get("value", a)
        a = np.concatenate([np.repeat(a.astype(np.float32)[:, None], 3, 1), np.ones((n, 1), np.float32)], 1)
    else:
        return None
    index = {"POINT": tri_v, "CORNER": tri_l, "FACE": tri_f}.get(attr.domain)
    return None if index is None else a[index]


def _tangents(me, uv_name, tri_l):
    """Per-corner mikktspace tangents (xyz, bitangent sign) of a UV map (Mesh.calc_tangents, as
    Cycles uses them); None when Blender cannot compute them (faces of more than 4 corners)."""
    try:
        me.calc_tangents(uvmap=uv_name)
    except RuntimeError:
        return None
    t = np.empty(len(me.loops) * 3, np.float32)
    me.loops.foreach_get("tangent", t)
    sgn = np.empty(len(me.loops), np.float32)
    me.loops.foreach_get("bitangent_sign", sgn)
    return np.concatenate([t.reshape(-1, 3), sgn[:, None]], 1)[tri_l]


def _uv_tangents(p, uv):
    """Per-corner tangents from each triangle's UV gradient (the fallback of :func:`_tangents`)."""
    p = p.reshape(-1, 3, 3)
    uv = uv.reshape(-1, 3, 2)
    e1, e2 = p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]
    d1, d2 = uv[:, 1] - uv[:, 0], uv[:, 2] - uv[:, 0]
    det = d1[:, 0] * d2[:, 1] - d2[:, 0] * d1[:, 1]
    inv = np.where(np.abs(det) > 1e-20, 1.0 / np.where(det == 0, 1.0, det), 0.0)[:, None]
    t = (e1 * d2[:, 1:2] - e2 * d1[:, 1:2]) * inv
    b = (e2 * d1[:, 0:1] - e1 * d2[:, 0:1]) * inv
    sign = np.where(np.sum(np.cross(np.cross(e1, e2), t) * b, -1) < 0, -1.0, 1.0)
    return np.repeat(np.concatenate([t, sign[:, None]], 1), 3, 0)


def _mesh_arrays(obj, matrix, needs):
    """Corner positions/normals (world), per-corner material slot index and the named UV maps,
    attributes and tangents ``needs`` (the union of its materials' Needs) asks for."""
    me = obj.to_mesh()
    try:
        me.calc_loop_triangles()
        nt = len(me.loop_triangles)
        if nt == 0:
            return None
        co = np.empty(len(me.vertices) * 3, np.float32)
        me.vertices.foreach_get("co", co)
        tri_v = np.empty(nt * 3, np.int32)
        me.loop_triangles.foreach_get("vertices", tri_v)
        tri_l = np.empty(nt * 3, np.int32)
        me.loop_triangles.foreach_get("loops", tri_l)
        tri_f = np.empty(nt, np.int32)
        me.loop_triangles.foreach_get("polygon_index", tri_f)
        tri_f = np.repeat(tri_f, 3)
        mat_i = np.empty(nt, np.int32)
        me.loop_triangles.foreach_get("material_index", mat_i)
        cn = np.empty(len(me.loops) * 3, np.float32)
        me.corner_normals.foreach_get("vector", cn)
        uvs = {}
        active_uv = None
        for layer in me.uv_layers:
            if layer.name in needs["uv"] or None in needs["uv"] or layer.name in needs["tangent"] \
                    or None in needs["tangent"] or ("attr:" + layer.name) in needs["color"]:
                a = np.empty(len(me.loops) * 2, np.float32)
                layer.uv.foreach_get("vector", a)
                uvs[layer.name] = a.reshape(-1, 2)[tri_l]
            if layer.active_render:
                active_uv = layer.name
        colors = {}
        default_color = me.attributes.default_color_name or None
        for name in needs["color"]:
            key = default_color if name is None else (name[5:] if name.startswith("attr:") else name)
            attr = me.attributes.get(key) if key else None
            if attr is not None:
                colors[name] = _attribute_vec4(attr, tri_v, tri_l, tri_f)
            elif key in uvs:             # an Attribute node naming a UV map: (u, v, 0, 1)
                colors[name] = np.concatenate([uvs[key], np.zeros((len(tri_l), 1), np.float32),
                                               np.ones((len(tri_l), 1), np.float32)], 1)
        tangents = {}
        for name in needs["tangent"]:
            key = active_uv if name is None else name
            if key in uvs:
                tangents[name] = _tangents(me, key, tri_l)
        texspace = (np.array(me.texspace_location, np.float64), np.array(me.texspace_size, np.float64))
    finally:
        obj.to_mesh_clear()
    m = np.array(matrix, dtype=np.float64)
    p_obj = co.reshape(-1, 3).astype(np.float64)[tri_v]
    p = p_obj @ m[:3, :3].T + m[:3, 3]
    # normals transform with the inverse transpose of the linear part
    lin = m[:3, :3]
    try:
        nmat = np.linalg.inv(lin).T
    except np.linalg.LinAlgError:
        nmat = lin
    n = cn.reshape(-1, 3).astype(np.float64)[tri_l] @ nmat.T
    nl = np.linalg.norm(n, axis=1, keepdims=True)
    n = np.where(nl > 0, n / np.where(nl > 0, nl, 1.0), 0.0)
    if active_uv is not None and active_uv in uvs:
        uvs[None] = uvs[active_uv]
    handed = 1.0 if np.linalg.det(lin) >= 0 else -1.0
    for name, t in list(tangents.items()):
        if t is None:                    # Blender could not: the UV gradients of each triangle
            t = _uv_tangents(p_obj, uvs[active_uv if name is None else name]).astype(np.float32)
        w = t[:, :3].astype(np.float64) @ lin.T
        tangents[name] = np.concatenate([w, t[:, 3:4] * handed], 1).astype(np.float32)
    return {"p": p, "n": n, "mat": np.repeat(mat_i, 3), "uvs": uvs, "colors": colors,
            "tangents": tangents, "texspace": texspace}


#: texels per row of the object table (node_common.glsl node_object_texel)
OBJECT_TEXELS = 10


def object_row(obj, inst, matrix, texspace):
    """One row of the object table (:data:`OBJECT_TEXELS` texels, node_common.glsl): the
    world → object and object → world 3×4 matrices, location + random, colour, texture space
    location + pass index, texture space size. Random is Cycles' object random number: the
    object's random id / (2³² − 1) (scene/object.cpp), the id being an instance's random_id, or
    for an object of its own a hash of its name (blender/object.cpp)."""
    m = np.array(matrix, np.float64)
    try:
        inv = np.linalg.inv(m)
    except np.linalg.LinAlgError:
        inv = np.eye(4)
    row = np.zeros((OBJECT_TEXELS, 4), np.float64)
    row[0:3] = inv[:3]
    row[3:6] = m[:3]
    row[6, :3] = m[:3, 3]
    rid = int(inst.random_id) if inst.is_instance else hash_uint2(hash_string(obj.name), 0)
    row[6, 3] = (rid & 0xFFFFFFFF) / float(0xFFFFFFFF)
    row[7] = tuple(obj.color)
    row[8, :3], row[8, 3] = texspace[0], float(obj.pass_index)
    row[9, :3] = texspace[1]
    return row.astype(np.float32)


def _rot(x, k):
    return ((x << k) | (x >> (32 - k))) & 0xFFFFFFFF


def hash_uint2(kx, ky):
    """Bob Jenkins' lookup3 final mix of two words (Cycles util/hash.h hash_uint2)."""
    a = b = c = (0xDEADBEEF + (2 << 2) + 13) & 0xFFFFFFFF
    a, b = (a + kx) & 0xFFFFFFFF, (b + ky) & 0xFFFFFFFF
    for x, y, z, k in (("c", "b", "c", 14), ("a", "c", "a", 11), ("b", "a", "b", 25), ("c", "b", "c", 16),
                       ("a", "c", "a", 4), ("b", "a", "b", 14), ("c", "b", "c", 24)):
        v = {"a": a, "b": b, "c": c}
        r = ((v[x] ^ v[y]) - _rot(v[y], k)) & 0xFFFFFFFF
        a, b, c = (r if x == "a" else a), (r if x == "b" else b), (r if x == "c" else c)
    return c


def hash_string(text):
    """Cycles' hash of a name (util/hash.h hash_string: i·37 + c over its bytes)."""
    i = 0
    for ch in text.encode():
        i = (i * 37 + ch) & 0xFFFFFFFF
    return i


ATTRIBUTE_WIDTH = {"uv0": 2, "uv1": 2, "col0": 4, "col1": 4, "tan": 4}


def _corner_attributes(rows, mesh, compiled, out, sel_offset):
    """Fill the per-corner attribute slots of one object's corners from each material's Needs."""
    for r in np.unique(rows):
        needs = compiled[r].needs
        sel = np.nonzero(rows == r)[0]
        for kind, layers, slot in (("uv", mesh["uvs"], "uv"), ("color", mesh["colors"], "col")):
            for i, name in enumerate(getattr(needs, kind)):
                src = layers.get(name)
                if src is not None:
                    out[f"{slot}{i}"][sel_offset + sel] = src[sel]
        if needs.tangent is not False and mesh["tangents"].get(needs.tangent) is not None:
            out["tan"][sel_offset + sel] = mesh["tangents"][needs.tangent][sel]


def export_scene(depsgraph, width, height, region=None, world_samples=0) -> SceneSnapshot:
    """Read geometry, materials, VSGL-casting lights and the camera of an evaluated depsgraph;
    with ``world_samples`` the world too, as that many suns (scene/world.py).

    ``width × height`` is the full frame (resolution percentage applied). ``region`` is
    ``(x, y, w, h)``, the render border in pixels of that frame (bottom-left origin), or None:
    the snapshot is then ``w × h`` and its projection covers only those pixels (:func:`camera_view`).
    """
    from .materials import compile_one
    scene = depsgraph.scene_eval
    warnings = []
    uniq, compiled = [None], [compile_one(None)]

    def row_of(m):
        if m not in uniq:
            uniq.append(m)
            compiled.append(compile_one(m))
        return uniq.index(m)

    meshes = []
    for inst in depsgraph.object_instances:
        obj = inst.object
        if obj.type not in {"MESH", "CURVE", "SURFACE", "META", "FONT"}:
            continue
        slot_rows = [row_of(s.material) for s in obj.material_slots] or [0]
        needs = {"uv": set(), "color": set(), "tangent": set()}
        for r in set(slot_rows):
            nd = compiled[r].needs
            needs["uv"].update(nd.uv)
            needs["color"].update(nd.color)
            if nd.tangent is not False:
                needs["tangent"].add(nd.tangent)
        got = _mesh_arrays(obj, inst.matrix_world, needs)
        if got is None:
            continue
        ids = np.array(slot_rows, np.int64)
        got["rows"] = ids[np.clip(got["mat"], 0, len(ids) - 1)]
        got["object"] = object_row(obj, inst, inst.matrix_world, got["texspace"])
        got["class"] = ray_class(obj)
        got["name"] = obj.name
        meshes.append(got)
    warnings += material_warnings(uniq, compiled)
    total = sum(len(m["p"]) for m in meshes)
    attributes = {}
    used = {"uv0": any(len(c.needs.uv) > 0 for c in compiled), "uv1": any(len(c.needs.uv) > 1 for c in compiled),
            "col0": any(len(c.needs.color) > 0 for c in compiled), "col1": any(len(c.needs.color) > 1 for c in compiled),
            "tan": any(c.needs.tangent is not False for c in compiled)}
    for name, k in ATTRIBUTE_WIDTH.items():
        if used[name]:
            attributes[name] = np.zeros((total, k), np.float32)
    off = 0
    for m in meshes:
        _corner_attributes(m["rows"], m, compiled, attributes, off)
        off += len(m["p"])
    if meshes:
        positions = np.concatenate([m["p"] for m in meshes])
        normals = np.concatenate([m["n"] for m in meshes])
        rows = np.concatenate([m["rows"] for m in meshes])
        obj_rows = np.concatenate([np.full(len(m["p"]), i, np.int32) for i, m in enumerate(meshes)])
        corner_class = np.concatenate([np.full(len(m["p"]), m["class"], np.uint8) for m in meshes])
        objects = np.stack([m["object"] for m in meshes])
    else:
        positions, normals = np.zeros((0, 3)), np.zeros((0, 3))
        rows, obj_rows = np.zeros(0, np.int64), np.zeros(0, np.int32)
        corner_class = np.zeros(0, np.uint8)
        objects = np.zeros((0, OBJECT_TEXELS, 4), np.float32)
    # NaN / degenerate triangles never reach the rasterizer (hard scenes, issue 6)
    tri_ok = np.all(np.isfinite(positions.reshape(-1, 3, 3)), axis=(1, 2)) if len(positions) else np.zeros(0, bool)
    keep = np.repeat(tri_ok, 3)
    positions, normals, rows, obj_rows, corner_class = (a[keep] for a in (positions, normals, rows, obj_rows, corner_class))
    attributes = {k: v[keep] for k, v in attributes.items()}
    images = {}
    for c in compiled:
        for ref in c.needs.images:
            if ref.key not in images:
                images[ref.key] = image_pixels(ref.image)
    lights, light_warnings = export_lights(depsgraph)
    suns, world_warnings = export_world(scene, world_samples)
    lights += suns
    warnings += light_warnings + world_warnings
    camera, camera_warning = camera_view(depsgraph, scene.camera, width, height, region)
    if camera_warning:
        warnings.append(camera_warning)
    if region is not None:
        width, height = region[2], region[3]
    return SceneSnapshot(positions, normals, compiled, lights, camera, width, height, warnings,
                         rows, attributes, obj_rows, objects, images,
                         corner_class if np.any(corner_class) else None, [m["name"] for m in meshes])


PANORAMIC_MESSAGE = ("Panoramic cameras cannot be rasterized: VSGL passes are black "
                     "(use a perspective or orthographic camera)")


def panoramic(cam_obj):
    """Whether the render camera is panoramic (no projection matrix a rasterizer can use)."""
    return cam_obj is not None and cam_obj.type == "CAMERA" and cam_obj.data.type == "PANO"


def camera_view(depsgraph, cam_obj, width, height, region=None):
    """``(camera dict or None, warning or None)`` of the render camera for a ``width × height``
    frame, cropped to ``region`` = ``(x, y, w, h)`` pixels when a render border is set.

    ``calc_matrix_camera`` applies sensor fit, lens/ortho scale, shift and pixel aspect for the
    full frame. A border must show the full frame's pixels, not a squeezed whole view, so the
    clip-space x/y are remapped to the border's NDC window: its pixel centres then sit exactly
    where the full frame's do, and only the border is rasterized and shaded.
    A panoramic camera has no projection matrix a rasterizer can use (calc_matrix_camera returns
    a plain perspective one): no camera, so the frame stays black instead of wrong.
    """
    if cam_obj is None:
        return None, None
    if panoramic(cam_obj):
        return None, PANORAMIC_MESSAGE
    render = depsgraph.scene_eval.render
    proj = np.array(cam_obj.calc_matrix_camera(depsgraph, x=width, y=height,
                                               scale_x=render.pixel_aspect_x,
                                               scale_y=render.pixel_aspect_y), dtype=np.float64)
    if region is not None:
        x, y, w, h = region
        crop = np.eye(4)     # ndc' = ndc·W/w + (W − 2x − w)/w maps pixels [x, x+w) onto [−1, 1]
        crop[0, 0], crop[0, 3] = width / w, (width - 2.0 * x - w) / w
        crop[1, 1], crop[1, 3] = height / h, (height - 2.0 * y - h) / h
        proj = crop @ proj
    world = np.array(cam_obj.matrix_world, dtype=np.float64)
    ortho = cam_obj.type == "CAMERA" and cam_obj.data.type == "ORTHO"
    return {"projection": proj, "world": world, "position": world[:3, 3].copy(),
            "ortho": ortho, "forward": -world[:3, 2]}, None


def _srgb_to_linear(c):
    return np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)


def image_pixels(img):
    """Scene-linear, alpha-associated RGBA float32 pixels of an image (rows bottom-to-top, as
    ``image.pixels``), as Cycles holds them for interpolation (scene/image.cpp): byte images tagged
    sRGB (or another display space) are decoded; Non-Color, Raw and linear spaces are read as
    they are; float images are already scene linear. Straight alpha is associated; Channel
    Packed keeps colour and alpha apart; alpha mode None reads alpha 1."""
    w, h = img.size
    if w == 0 or h == 0:
        return np.array([[[1.0, 0.0, 1.0, 1.0]]], np.float32)       # Cycles' missing-image magenta
    px = np.empty(w * h * img.channels, np.float32)
    img.pixels.foreach_get(px)
    px = px.reshape(h, w, img.channels)
    if img.channels < 4:
        grey = img.channels < 3
        rgb = np.repeat(px[..., :1], 3, -1) if grey else px[..., :3]
        a = px[..., 1:2] if img.channels == 2 else np.ones((h, w, 1), np.float32)
        px = np.concatenate([rgb, a], -1)
    px = px.copy()
    cs = img.colorspace_settings.name
    if not img.is_float and cs != "sRGB" and not _is_linear_space(cs):
        px[..., :3] = _srgb_to_linear(px[..., :3])
    if img.alpha_mode == "NONE":
        px[..., 3] = 1.0
    elif img.alpha_mode == "STRAIGHT" and not img.is_float:
        px[..., :3] *= px[..., 3:4]
    return px.astype(np.float32)


def _is_linear_space(name):
    """Colour spaces whose byte values are read as they are (other display spaces: as sRGB)."""
    n = name.lower()
    return n in ("non-color", "raw", "generic data") or "linear" in n or n.startswith("aces")
