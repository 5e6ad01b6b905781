"""What the raster's object table holds of an object, and its ray visibility (plain arrays at the
boundary with Blender): the object's rows (matrices, random number, colour, texture space), the
batched inverses and normal matrices of instance matrices, and each triangle's material row."""
from __future__ import annotations

import numpy as np


#: an object's ray visibility as bits (Cycles ``object_ray_visibility``): hidden from diffuse rays,
#: from glossy rays, from the camera. Shadow visibility is not modelled: an RSM holds one surface
#: per texel, so an object that bounces light but casts no shadow has no place in it.
RAY_BITS = {"visible_diffuse": 1, "visible_glossy": 2, "visible_camera": 4}


def ray_class(obj):
    """The bits of :data:`RAY_BITS` an object has switched off (0: visible to every ray)."""
    return sum(bit for name, bit in RAY_BITS.items() if not getattr(obj, name, True))


def slot_material_rows(mesh, inst):
    """The material row of each of a mesh's triangles as ``inst`` draws it."""
    rows = np.zeros(mesh.n_triangles, np.int64)
    for slot, a, b in mesh.slots:
        rows[a:b] = inst.material_row(slot)
    return rows


#: texels per row of the object table (node_common.glsl node_object_texel)
OBJECT_TEXELS = 10


def inverses(matrices):
    """The inverses of square matrices (N, k, k) in one batched call; a singular one → identity."""
    m = np.asarray(matrices, np.float64)
    try:
        return np.linalg.inv(m)
    except np.linalg.LinAlgError:
        out = np.empty_like(m)
        for i, a in enumerate(m):
            try:
                out[i] = np.linalg.inv(a)
            except np.linalg.LinAlgError:
                out[i] = np.eye(m.shape[-1])
        return out


def normal_matrices(linear):
    """Normal matrices of linear parts (..., 3, 3): the cofactor matrix (rows r1×r2, r2×r0, r0×r1
    of L, = det L · L⁻ᵀ) times sign(det L) — L⁻ᵀ up to a positive factor (normals are normalized
    after), and still defined where L is singular (an object scaled flat keeps rotated normals)."""
    m = np.asarray(linear, np.float64)
    r0, r1, r2 = m[..., 0, :], m[..., 1, :], m[..., 2, :]
    cof = np.stack([np.cross(r1, r2), np.cross(r2, r0), np.cross(r0, r1)], -2)
    det = np.sum(r0 * cof[..., 0, :], -1)
    return cof * np.where(det < 0, -1.0, 1.0)[..., None, None]


def object_row(obj, inst, matrix, texspace):
    """One row of the object table (:data:`OBJECT_TEXELS` texels, node_common.glsl): the
    world → object and object → world 3×4 matrices, location + random, colour, texture space
    location + pass index, texture space size. Random is Cycles' object random number: the
    object's random id / (2³² − 1) (scene/object.cpp), the id being an instance's random_id, or
    for an object of its own (``inst`` None or not an instance) a hash of its name
    (blender/object.cpp). Texels 0–2, world → object, are left to SceneCache.sync, which
    inverts every instance's matrix in one call (:func:`inverses`)."""
    m = np.array(matrix, np.float64)
    row = np.zeros((OBJECT_TEXELS, 4), np.float64)
    row[3:6] = m[:3]
    row[6, :3] = m[:3, 3]
    rid = int(inst.random_id) if inst is not None and inst.is_instance else hash_uint2(hash_string(obj.name), 0)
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
