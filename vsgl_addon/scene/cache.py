"""The scene cache: every evaluated mesh once, as compact object-space arrays kept between frames.

A mesh is read with ``foreach_get`` straight into float32 vertex and int32 index arrays: shared
vertices where its normals are per vertex and no material reads a corner attribute, else one
vertex per face corner (Blender's loops, not the triangles' 3 corners); triangles are grouped by
material slot, one index range each. Objects stay instances: each is a matrix, its slots'
material rows and its ray visibility, drawn instanced from its mesh (gpu/raster.py).

:meth:`SceneCache.sync` keeps what ``depsgraph.updates`` says did not change — a transform only
re-reads matrices (every frame: they are cheap), a geometry update re-reads that object's or that
mesh's geometry, a material update recompiles that material, an image update re-reads that image
and recompiles the materials sampling it (:meth:`SceneCache._invalidate`).
A fresh depsgraph (a new render job) reports every datablock as updated, so its first frame is
read in full. What a frame does not use is dropped, so the cache holds one scene at most.
"""
from __future__ import annotations

import hashlib
import threading
from dataclasses import dataclass, field

import numpy as np

from .images import image_pixels
from .objects import inverses, object_row, ray_class

#: mesh-like object types whose evaluated geometry is read (``to_mesh``)
GEOMETRY_TYPES = {"MESH", "CURVE", "SURFACE", "META", "FONT"}
#: types whose evaluated mesh Blender also lists as an instance they generate (SceneCache.sync)
CURVE_TYPES = {"CURVE", "SURFACE", "FONT"}
ATTRIBUTE_WIDTH = {"uv0": 2, "uv1": 2, "col0": 4, "col1": 4, "tan": 4}


@dataclass
class MeshData:
    """One evaluated mesh in object space. ``co``/``nor`` (V, 3) float32 and ``attributes``
    (slot name → (V, k) float32) are the vertex buffer, ``tris`` (T, 3) int32 the index buffer,
    sorted by material slot: ``slots`` lists ``(slot, first, end)`` triangle ranges. ``gpu``
    holds its vertex buffer and per-slot batches (made on first draw), ``derived`` what is
    computed from the arrays once (bounding points, caster proxies); ``digest`` hashes the
    arrays, so a mesh Blender re-evaluated to the same values is known to be unchanged."""
    key: tuple
    co: np.ndarray
    nor: np.ndarray
    tris: np.ndarray
    slots: list
    attributes: dict
    texspace: tuple
    lo: np.ndarray
    hi: np.ndarray
    digest: str = ""
    gpu: dict = field(default_factory=dict)
    derived: dict = field(default_factory=dict)

    @property
    def n_triangles(self):
        return int(self.tris.shape[0])

    @property
    def nbytes(self):
        return int(sum(a.nbytes for a in [self.co, self.tris, self.nor, *self.attributes.values()]))

    def derive(self, key, make):
        """``make()`` once per mesh and ``key`` (bounds points, closedness, area, caster proxies)."""
        if key not in self.derived:
            self.derived[key] = make()
        return self.derived[key]


@dataclass
class Instance:
    """One drawn object: its mesh's key, object → world matrix (float64), the material row of
    each of its mesh's slots, its ray-visibility bits (scene/objects.RAY_BITS), its name and its
    row of the object table (scene/objects.object_row)."""
    mesh: tuple
    matrix: np.ndarray
    slot_rows: tuple
    ray_class: int
    name: str
    row: np.ndarray

    def material_row(self, slot):
        """The material row a mesh slot is drawn with: a slot beyond the object's last takes the
        last, as Blender does (read_mesh clips the slots already; this keeps every caller safe)."""
        return self.slot_rows[min(slot, len(self.slot_rows) - 1)]


def _needs_signature(needs_list):
    return tuple((tuple(n.uv), tuple(n.color), n.tangent) for n in needs_list)


def _attribute_vec4(attr, loop_vert, loop_face):
    """A mesh attribute (any domain/type) → per-loop (L, 4) float32 (x, y, z, 1-padded)."""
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
    if attr.domain == "CORNER":
        return a
    index = {"POINT": loop_vert, "FACE": loop_face}.get(attr.domain)
    return None if index is None else a[index]


def _tangents(me, uv_name):
    """Per-loop mikktspace tangents (xyz, bitangent sign) of a UV map (Mesh.calc_tangents, as
    Cycles uses them); None when Blender cannot compute them (faces of more than 4 corners)."""
    try:
        me.calc_tangents(uvmap=uv_name)
    except RuntimeError:
        return None
    t = np.empty(len(me.loops) * 3, np.float32)
    me.loops.foreach_get("tangent", t)
    sgn = np.empty(len(me.loops), np.float32)
    me.loops.foreach_get("bitangent_sign", sgn)
    return np.concatenate([t.reshape(-1, 3), sgn[:, None]], 1)


def _uv_tangents(co, tris, uv):
    """Per-loop tangents from each triangle's UV gradient (the fallback of :func:`_tangents`, for
    faces of more than 4 corners), written to the triangle's three loops; a loop that several
    triangles of one n-gon share keeps the last one's."""
    p, t_uv = co[tris].astype(np.float64), uv[tris].astype(np.float64)
    e1, e2 = p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]
    d1, d2 = t_uv[:, 1] - t_uv[:, 0], t_uv[:, 2] - t_uv[:, 0]
    det = d1[:, 0] * d2[:, 1] - d2[:, 0] * d1[:, 1]
    inv = np.where(np.abs(det) > 1e-20, 1.0 / np.where(det == 0, 1.0, det), 0.0)[:, None]
    t = (e1 * d2[:, 1:2] - e2 * d1[:, 1:2]) * inv
    b = (e2 * d1[:, 0:1] - e1 * d2[:, 0:1]) * inv
    sign = np.where(np.sum(np.cross(np.cross(e1, e2), t) * b, -1) < 0, -1.0, 1.0)
    out = np.zeros((len(co), 4), np.float32)
    out[tris.reshape(-1)] = np.repeat(np.concatenate([t, sign[:, None]], 1), 3, 0)
    return out


def content_digest(*arrays):
    """A hash of arrays' bytes (BLAKE2b: ~1 GB/s, a 1 M-triangle mesh in ~30 ms)."""
    h = hashlib.blake2b(digest_size=16)
    for a in arrays:
        h.update(str((a.dtype.str, a.shape)).encode())
        h.update(np.ascontiguousarray(a).data)
    return h.hexdigest()


def read_mesh(obj, slot_needs, key):
    """The :class:`MeshData` of an evaluated object's geometry (None without triangles).

    ``slot_needs``: the Needs (scene/nodes) of the material on each slot; the attribute slots
    uv0/uv1 (UV maps), col0/col1 (colour attributes) and tan (tangents) are filled per face from
    the Needs of that face's material, zero where a material reads none."""
    me = obj.to_mesh()
    try:
        me.calc_loop_triangles()
        nt = len(me.loop_triangles)
        if nt == 0:
            return None
        nv, nl = len(me.vertices), len(me.loops)
        # the attribute arrays are read in one copy each; loop_triangles' "loops" is the one
        # collection without a raw array (~0.15 s per million triangles), read first, while
        # nothing else is held: foreach_get goes through a temporary of 8 bytes per index there
        # (a 10 M-triangle mesh peaked 229 MiB higher)
        tri_loops = np.empty(nt * 3, np.int32)
        me.loop_triangles.foreach_get("loops", tri_loops)
        co_v = _attribute(me, "position", "vector", nv * 3, np.float32).reshape(nv, 3)
        face_mat = _attribute(me, "material_index", "value", len(me.polygons), np.int32)
        if face_mat is None:
            slot = np.zeros(nt, np.int32)
        else:
            slot = np.empty(nt, np.int32)
            me.loop_triangle_polygons.foreach_get("value", slot)
            _gather_in_place(face_mat, slot)                    # triangle → its face's slot
            del face_mat
            # a face beyond the object's last slot takes the last (Blender's rule), below 0 the first
            np.clip(slot, 0, max(len(slot_needs) - 1, 0), out=slot)
        loop_vert = _attribute(me, ".corner_vert", "value", nl, np.int32)
        if loop_vert is None:
            loop_vert = np.empty(nl, np.int32)
            me.loops.foreach_get("vertex_index", loop_vert)
        used = {"uv0", "uv1", "col0", "col1", "tan"} & {
            name for nd in slot_needs for name in
            [f"uv{i}" for i in range(len(nd.uv))] + [f"col{i}" for i in range(len(nd.color))]
            + (["tan"] if nd.tangent is not False else [])}
        if me.normals_domain == "POINT" and not used:
            # shared vertices: the compact form (a smooth mesh has ~½ as many vertices as triangles)
            co = co_v
            tris = _gather_in_place(loop_vert, tri_loops)          # loops → vertices
            del loop_vert
            nor = np.empty(nv * 3, np.float32)
            me.vertex_normals.foreach_get("vector", nor)
            attributes = {}
        else:
            # one vertex per loop: corner normals (flat, sharp edges, custom) and corner attributes
            co = co_v[loop_vert]
            nor = np.empty(nl * 3, np.float32)
            me.corner_normals.foreach_get("vector", nor)
            tris = tri_loops
            attributes = _loop_attributes(me, slot_needs, used, loop_vert, tris.reshape(-1, 3), slot, co)
        texspace = (np.array(me.texspace_location, np.float64), np.array(me.texspace_size, np.float64))
    finally:
        obj.to_mesh_clear()
    tris = tris.reshape(-1, 3)
    nor = nor.reshape(-1, 3)
    # NaN / infinite vertices never reach the rasterizer (hard scenes, issue 6)
    finite = np.all(np.isfinite(co), axis=1)
    if not finite.all():
        ok = finite[tris].all(1)
        tris, slot = tris[ok], slot[ok]
        if not len(tris):
            return None
    if slot.min(initial=0) != slot.max(initial=0):          # group the triangles by slot
        order = np.argsort(slot, kind="stable")
        tris, slot = np.ascontiguousarray(tris[order]), slot[order]
    bounds = np.searchsorted(slot, np.arange(slot.max(initial=0) + 2))
    slots = [(int(s), int(bounds[s]), int(bounds[s + 1])) for s in range(len(bounds) - 1) if bounds[s + 1] > bounds[s]]
    del slot
    referenced = np.zeros(len(co), bool)
    referenced[tris.reshape(-1)] = True
    if not referenced.all():
        # loose and non-finite vertices go: bounds, window fits and caster proxies see only
        # what is drawn (a NaN vertex made a proxy's grid NaN and its mesh cast no shadow)
        remap = np.cumsum(referenced, dtype=np.int64).astype(np.int32) - 1
        co, nor = co[referenced], nor[referenced]
        attributes = {k: v[referenced] for k, v in attributes.items()}
        tris = _gather_in_place(remap, tris.reshape(-1)).reshape(-1, 3)
    co = np.ascontiguousarray(co)
    digest = content_digest(co, nor, tris, np.asarray(slots, np.int64).reshape(-1, 3), texspace[0], texspace[1],
                            *(attributes[k] for k in sorted(attributes)))
    return MeshData(key, co, nor, tris, slots, attributes, texspace, co.min(0).astype(np.float64),
                    co.max(0).astype(np.float64), digest)


def _gather_in_place(table, index, chunk=1 << 20):
    """``index[:] = table[index]`` in chunks: numpy widens a whole index array to int64 first
    (a 10 M-triangle mesh's 30 M corner indices: 229 MiB more at once)."""
    for start in range(0, len(index), chunk):
        part = index[start:start + chunk]
        part[:] = table[part]
    return index


def _attribute(me, name, prop, n, dtype):
    """A mesh attribute's raw array (None when the mesh has no such attribute)."""
    attr = me.attributes.get(name)
    if attr is None:
        return None
    out = np.empty(n, dtype)
    attr.data.foreach_get(prop, out)
    return out


def _loop_attributes(me, slot_needs, used, loop_vert, tris, slot, co):
    """The per-loop attribute slots ``used`` (uv0 … tan) filled from each slot material's Needs."""
    nl = len(loop_vert)
    want_uv = {name for nd in slot_needs for name in list(nd.uv) + ([nd.tangent] if nd.tangent is not False else [])}
    want_col = {name for nd in slot_needs for name in nd.color}
    uvs, active_uv = {}, None
    for layer in me.uv_layers:
        if layer.name in want_uv or None in want_uv or ("attr:" + layer.name) in want_col:
            a = np.empty(nl * 2, np.float32)
            layer.uv.foreach_get("vector", a)
            uvs[layer.name] = a.reshape(-1, 2)
        if layer.active_render:
            active_uv = layer.name
    if active_uv in uvs:
        uvs[None] = uvs[active_uv]
    loop_face = None
    if want_col:
        starts = np.empty(len(me.polygons), np.int32)
        me.polygons.foreach_get("loop_start", starts)
        totals = np.empty(len(me.polygons), np.int32)
        me.polygons.foreach_get("loop_total", totals)
        loop_face = np.repeat(np.arange(len(starts), dtype=np.int32), totals)
    colors = {}
    default_color = me.attributes.default_color_name or None
    for name in want_col:
        key = default_color if name is None else (name[5:] if name.startswith("attr:") else name)
        attr = me.attributes.get(key) if key else None
        if attr is not None:
            colors[name] = _attribute_vec4(attr, loop_vert, loop_face)
        elif key in uvs:             # an Attribute node naming a UV map: (u, v, 0, 1)
            colors[name] = np.concatenate([uvs[key], np.zeros((nl, 1), np.float32), np.ones((nl, 1), np.float32)], 1)
    tangents = {}
    for nd in slot_needs:
        if nd.tangent is not False and nd.tangent not in tangents:
            name = active_uv if nd.tangent is None else nd.tangent
            if name in uvs:
                t = _tangents(me, name)
                tangents[nd.tangent] = t if t is not None else _uv_tangents(co, tris, uvs[name])
    out = {name: np.zeros((nl, ATTRIBUTE_WIDTH[name]), np.float32) for name in sorted(used)}
    for s, nd in enumerate(slot_needs):
        sel = tris[slot == s].reshape(-1) if len(slot_needs) > 1 else tris.reshape(-1)
        if not sel.size:
            continue
        for kind, layers, prefix in (("uv", uvs, "uv"), ("color", colors, "col")):
            for i, name in enumerate(getattr(nd, kind)):
                src = layers.get(name)
                if src is not None:
                    out[f"{prefix}{i}"][sel] = src[sel]
        if nd.tangent is not False and tangents.get(nd.tangent) is not None:
            out["tan"][sel] = tangents[nd.tangent][sel]
    return out


def _geometry_key(obj, needs_sig):
    """Which cache entry an evaluated object's geometry is: its evaluated mesh (shared by every
    linked duplicate and instance of it), or the object itself for curves, text and metaballs,
    and what its materials read."""
    data = obj.data if obj.type == "MESH" else obj
    return (obj.type, data.as_pointer(), data.name, needs_sig)


def _owners(obj):
    """The names whose geometry update invalidates an object's entry: the object, its data."""
    names = {obj.original.name if obj.original is not None else obj.name}
    data = getattr(obj, "data", None)
    if data is not None:
        names.add(data.original.name if data.original is not None else data.name)
    return names


class SceneCache:
    """Meshes, compiled materials and images kept between the frames of one stream (an F12 job's
    frames, later a viewport's redraws). :meth:`sync` returns the frame's meshes and instances."""

    def __init__(self):
        self.meshes = {}          # key → MeshData
        self.owners = {}          # key → names whose geometry update drops it
        self.materials = {}       # material name (None: no material) → CompiledMaterial
        self.images = {}          # image key → (pixels, digest)
        self.views = {}           # light views of the last frame (reuse.py)
        self.world = {}           # the world map's SH and textures (frame/direct.world_light)
        self.world_source = {}    # the world's suns and radiance map by content (scene/world.export_world)
        self.textures = {}        # GPU textures by content (frame/drawlist.GPUTextures)
        self.emitters = {}        # the last frame's emitter measurements (frame/emitters.py)
        self.recompiled = []      # materials compiled by the last sync
        self.last = {}            # what the last sync did (the benchmark's and tests' evidence)

    def _invalidate(self, depsgraph):
        """Drop what ``depsgraph.updates`` says changed: the geometry of an updated object or
        mesh, an updated material, an updated image and the materials sampling it; a node group
        or texture update drops every material (who uses a group is not tracked)."""
        changed_geometry, materials, images, every_material = set(), set(), set(), False
        for u in depsgraph.updates:
            idb = u.id
            kind = type(idb).__name__
            if u.is_updated_geometry:
                changed_geometry.add(idb.name)
            if kind == "Material":
                materials.add(idb.name_full)      # its own node tree is embedded: reported with it
            elif kind == "Image":
                images.add(idb.name)
            elif kind == "Texture" or (kind.endswith("NodeTree") and not idb.is_embedded_data):
                every_material = True
        dropped = [k for k, names in self.owners.items() if names & changed_geometry]
        for k in dropped:
            self.meshes.pop(k, None)
            self.owners.pop(k, None)
        for key in [k for k in self.images if k[0] in images]:
            del self.images[key]
        for name, c in list(self.materials.items()):
            if every_material or name in materials or any(ref.key[0] in images for ref in c.needs.images):
                del self.materials[name]
        return len(dropped)

    def compiled(self, material):
        """A material's CompiledMaterial, compiled once until an update drops it."""
        from .materials import compile_one
        name = None if material is None else material.name_full
        if name not in self.materials:
            self.materials[name] = compile_one(material)
            self.recompiled.append(name)
        return self.materials[name]

    def sync(self, depsgraph):
        """(meshes used, instances in object-table order, materials by row, material objects by row)."""
        dropped = self._invalidate(depsgraph)
        self.recompiled = []
        uniq, compiled = [None], [self.compiled(None)]

        def row_of(m):
            if m not in uniq:
                uniq.append(m)
                compiled.append(self.compiled(m))
            return uniq.index(m)

        used, read, instances = {}, [], []
        # a curve, surface or text object is listed itself and, since Blender 3, its evaluated
        # mesh again as an instance it generates: it is read from that instance only (both were
        # drawn before, coinciding), so its own entry waits until the loop has seen its instances
        deferred, generators = [], set()
        for inst in depsgraph.object_instances:
            obj = inst.object
            if obj.type not in GEOMETRY_TYPES:
                continue
            if inst.is_instance and inst.instance_object is not None:
                generators.add(inst.instance_object.name)
            elif obj.type in CURVE_TYPES:
                deferred.append(obj)
                continue
            self._add(obj, inst, row_of, compiled, used, read, instances)
        for obj in deferred:
            if obj.name not in generators:
                self._add(obj, None, row_of, compiled, used, read, instances)
        if instances:          # object_row's world → object rows: every instance inverted in one call
            for inst, inv in zip(instances, inverses([i.matrix for i in instances])):
                inst.row[0:3] = inv[:3]
        for k in [k for k in self.meshes if k not in used]:
            self.meshes.pop(k)
            self.owners.pop(k, None)
            dropped += 1
        self.meshes.update({k: m for k, m in used.items() if m is not None})
        for k in [k for k, m in used.items() if m is None]:
            self.owners.pop(k, None)
        # instances of one mesh and slot materials are drawn together: their table rows are contiguous
        order = {k: i for i, k in enumerate(dict.fromkeys((i.mesh, i.slot_rows) for i in instances))}
        instances.sort(key=lambda i: order[(i.mesh, i.slot_rows)])
        self.last = {"meshes_read": len(read), "read": read, "meshes_dropped": dropped,
                     "materials_recompiled": [n for n in self.recompiled if n is not None],
                     "meshes": len(self.meshes), "instances": len(instances),
                     "mesh_names": sorted(k[2] for k in self.meshes),
                     "mesh_bytes": sum(m.nbytes for m in self.meshes.values())}
        meshes = {k: self.meshes[k] for k in dict.fromkeys(i.mesh for i in instances)}
        return meshes, instances, compiled, uniq

    def _add(self, obj, inst, row_of, compiled, used, read, instances):
        """One drawn object (``inst`` None: an object of its own, not an instance): its mesh
        from the cache or read now, and its instance row."""
        slot_rows = tuple(row_of(s.material) for s in obj.material_slots) or (0,)
        slot_needs = [compiled[r].needs for r in slot_rows]
        key = _geometry_key(obj, _needs_signature(slot_needs))
        mesh = used.get(key) or self.meshes.get(key)
        if mesh is None and key not in used:
            mesh = read_mesh(obj, slot_needs, key)
            read.append(obj.name)
            self.owners[key] = _owners(obj)
        used[key] = mesh
        if mesh is None:
            return
        matrix = np.array(obj.matrix_world if inst is None else inst.matrix_world, np.float64)
        if np.all(np.isfinite(matrix)):
            instances.append(Instance(key, matrix, slot_rows, ray_class(obj), obj.name,
                                      object_row(obj, inst, matrix, mesh.texspace)))

    def image(self, ref):
        """(pixels, digest) of an image as ``ref`` reads it (8-bit sRGB kept encoded for the
        material raster, decoded for the world), read once until an update drops it."""
        if ref.key not in self.images or ref.image.source in ("SEQUENCE", "MOVIE"):
            # a sequence or movie shows another frame without an update: read every frame
            px = image_pixels(ref.image, keep_srgb=ref.srgb_bytes)
            self.images[ref.key] = (px, content_digest(px))
        return self.images[ref.key]


#: the F12 caches of the last scene rendered, one per view layer (each layer has its own depsgraph)
_RENDER_CACHES = {}


def render_cache(scene_name, layer_name=None):
    """The F12 cache of a scene's view layer for the frames of one render job (a new job's
    depsgraph reports everything as updated, so nothing would carry over anyway)."""
    if any(k[0] != scene_name for k in _RENDER_CACHES):
        _RENDER_CACHES.clear()
    return _RENDER_CACHES.setdefault((scene_name, layer_name), SceneCache())


def release_render_cache(scene_name, layer_name=None):
    """Drop a job's cache at its last frame, inside ``render()``: its GPU buffers and textures are
    freed while the GPU context is current (kept until Python's exit, they crashed it: SIGSEGV
    after the demo render had been written)."""
    _RENDER_CACHES.pop((scene_name, layer_name), None)


#: F12 caches let go by :func:`release_all`, waiting for a GPU context to be freed in
_RELEASED = []
#: the render_cancel handler (the render job's thread) and view_draw (the main thread) may meet here
_RELEASED_LOCK = threading.Lock()


def release_all():
    """Let go of every F12 cache without freeing anything on the GPU: the render_cancel and
    render_complete handlers (an animation stopped before its last frame, or whose last frame was
    skipped) call it after ``render()`` has returned — on the render job's thread in the UI, where
    Blender has already disabled the render's GPU context (render/intern/engine.cc) — so the caches
    only move to a list that :func:`free_released` empties where a context is current."""
    with _RELEASED_LOCK:
        _RELEASED.extend(_RENDER_CACHES.values())
        _RENDER_CACHES.clear()


def free_released():
    """Free the caches :func:`release_all` let go (their last references: the GPU buffers, batches
    and textures go here). Only where a GPU context is current: ``render()``, ``view_draw``."""
    with _RELEASED_LOCK:
        _RELEASED.clear()
