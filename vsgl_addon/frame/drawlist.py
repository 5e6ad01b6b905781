"""What the raster draws: the frame's draw list (instanced draws over an object table), the camera
and RSM-face raster calls, and the RSM faces per receiver class. Plain data over the snapshot
(scene/export.SceneSnapshot); ``raster`` is gpu.raster.rasterize."""
from __future__ import annotations

import numpy as np

from ..reuse import scene_stamp, value_key
from ..scene.objects import OBJECT_TEXELS, normal_matrices, slot_material_rows
from .projection import translate


def instance_table(snapshot, origin):
    """The raster's object table (instances, gpu/raster.TABLE_TEXELS, 4) float32: each row the
    object's texels (scene/objects.object_row) and then its object → frame-local matrix (3 rows of
    [L | t − origin], formed in float64 so a far-away object keeps its precision), the rows of its
    normal matrix (scene/objects.normal_matrices: ∝ L⁻ᵀ), and (ray-visibility bits, det L's sign,
    0, 0)."""
    n = len(snapshot.instances)
    table = np.zeros((n, OBJECT_TEXELS + 7, 4), np.float64)
    if n:
        table[:, :OBJECT_TEXELS] = snapshot.objects
        m = np.stack([i.matrix for i in snapshot.instances])
        lin = m[:, :3, :3]
        table[:, OBJECT_TEXELS:OBJECT_TEXELS + 3, :3] = lin
        table[:, OBJECT_TEXELS:OBJECT_TEXELS + 3, 3] = m[:, :3, 3] - origin
        table[:, OBJECT_TEXELS + 3:OBJECT_TEXELS + 6, :3] = normal_matrices(lin)
        table[:, OBJECT_TEXELS + 6, 0] = [i.ray_class for i in snapshot.instances]
        table[:, OBJECT_TEXELS + 6, 1] = np.where(np.linalg.det(lin) >= 0, 1.0, -1.0)
    return table.astype(np.float32)


def geometry(snapshot, origin):
    """The raster's draw list: one instanced draw per (mesh, material slot, run of instances
    sharing the slot's material), in material order, with the object table and the images."""
    draws = []
    base = 0
    runs = []
    for inst in snapshot.instances:          # instances of one (mesh, slot materials) are contiguous
        if runs and runs[-1][0] == (inst.mesh, inst.slot_rows):
            runs[-1][2] += 1
        else:
            runs.append([(inst.mesh, inst.slot_rows), base, 1])
        base += 1
    for (key, _), first, count in runs:
        mesh = snapshot.meshes[key]
        for slot, a, b in mesh.slots:
            row = snapshot.instances[first].material_row(slot)
            draws.append({"mesh": mesh, "slot": slot, "range": (a, b), "row": row,
                          "material": snapshot.materials[row], "base": first, "count": count})
    draws.sort(key=lambda d: (d["row"], d["base"]))
    objects = instance_table(snapshot, origin)
    kept = {} if snapshot.cache is None else snapshot.cache.textures
    digests = {**snapshot.image_digests, "__objects__": value_key(objects), "__lut__": "principled"}
    geometry = {"draws": draws, "objects": objects, "images": snapshot.images,
                "gpu_images": GPUTextures(kept, digests), "origin": np.asarray(origin, np.float64)}
    geometry["stamp"] = scene_stamp(snapshot, geometry)   # what the frame's kept work is keyed by
    return geometry


class GPUTextures(dict):
    """The frame's GPU textures by name, as gpu/raster.py fills it while it draws (the material
    images, the object table ``__objects__``, the Principled LUT ``__lut__``). Those the last frame
    of the same scene cache uploaded with the same content (``digests``: the images' pixel
    digests, the table's) are here from the start, and what the raster uploads is kept under its
    content for the next frame: an animation or a viewport redraw uploads only what changed."""

    def __init__(self, kept, digests):
        for key in [k for k, (digest, _) in kept.items() if digests.get(k) != digest]:
            del kept[key]
        super().__init__({k: texture for k, (_, texture) in kept.items()})
        self.kept, self.digests = kept, digests

    def __setitem__(self, key, texture):
        super().__setitem__(key, texture)
        if key in self.digests:
            self.kept[key] = (self.digests[key], texture)


def subset_geometry(geometry, snapshot, instance, tris):
    """The draw list of some triangles (``tris``, mesh-local) of one instance alone, sharing
    ``geometry``'s object table and images (frame/emitters.py measures an emissive patch with it)."""
    inst = snapshot.instances[instance]
    mesh = snapshot.meshes[inst.mesh]
    rows = slot_material_rows(mesh, inst)[tris]
    draws = [{"mesh": mesh, "slot": None, "tris": np.ascontiguousarray(mesh.tris[tris[rows == r]]), "row": int(r),
              "material": snapshot.materials[r], "base": instance, "count": 1} for r in np.unique(rows)]
    return dict(geometry, draws=draws)


def raster_face(raster, geometry, face, read=True, material=False):
    """One RSM face: texels carry what they reflect per unit incident flux (raster.py), scaled by
    the light's diffuse and glossy ray visibility (scene/lights.py ``components``), and only
    texels of the face's receiver class are covered (:func:`receiver_faces`)."""
    n = face["resolution"]
    return raster(geometry, face["view_proj"], n, n, face["eye"], face["axis"], face["ortho"], read=read,
                  rsm=face["light"].get("components", (1.0, 1.0)), material=material,
                  receiver_class=face.get("receiver_class", 0))


def receiver_faces(snapshot, faces):
    """Each RSM face once per receiver class of the scene's shadow-casting objects: the
    diffuse/glossy bits of their ray visibility (Cycles: an object hidden from glossy rays is
    not seen by the receivers' glossy lobes, so what it bounces reaches diffuse receivers only).
    A scene where every object is visible to both — nearly every scene — keeps its faces as they
    are; otherwise a face's VSGL budget is split evenly over the classes."""
    rc = snapshot.ray_class
    classes = {0} if rc is None else {int(c) & 3 for c in np.unique(rc)}
    if classes == {0}:
        return faces
    bouncing = sorted(classes - {3})         # hidden from both: it bounces nothing (still occludes)
    return [dict(f, receiver_class=c, receivers=(0.0 if c & 1 else 1.0, 0.0 if c & 2 else 1.0),
                 budget_share=f.get("budget_share", 1.0) / len(bouncing)) for f in faces for c in bouncing]


def camera_view_proj(snapshot, origin):
    cam = snapshot.camera
    return cam["projection"] @ np.linalg.inv(cam["world"]) @ translate(origin)


def raster_camera(snapshot, raster, origin, geometry, read=True, material=False, emission=False):
    cam = snapshot.camera
    return raster(geometry, camera_view_proj(snapshot, origin), snapshot.width, snapshot.height,
                  cam["position"] - origin, cam["forward"], cam["ortho"], read=read, material=material,
                  emission=emission)
