"""Light views kept between the frames of one scene cache (scene/cache.py): an RSM face, the
VSGLs generated from it and the visibility maps are reused when nothing they are made of changed.

The rule is a fixed function of the frame's inputs, never of timing or history beyond the last
frame (or, for the viewport's slices, the last try of the same frame): a face is reused when the scene's stamp (:func:`scene_stamp`: every instance's mesh content,
matrix, materials and object texels, by value) and the face's own
key (its light, view-projection — the local origin included — resolution and receiver class, and
the settings that shape it) both equal the last frame's. A reused face is then bit for bit the one
a cold frame would rasterize, so a farm node that renders frame 57 alone writes the same image
as an animation that reached it from frame 1 (tests/blender/test_scene_cache.py)."""
from __future__ import annotations

import hashlib

import numpy as np


def _feed(h, x):
    """Hash any nesting of dicts, lists, tuples, arrays and scalars by value."""
    if isinstance(x, dict):
        h.update(b"{")
        for k in sorted(x, key=str):
            _feed(h, str(k))
            _feed(h, x[k])
        h.update(b"}")
    elif isinstance(x, (list, tuple)):
        h.update(b"[")
        for v in x:
            _feed(h, v)
        h.update(b"]")
    elif isinstance(x, np.ndarray):
        h.update(str((x.dtype.str, x.shape)).encode())
        h.update(np.ascontiguousarray(x).tobytes())
    else:
        h.update(repr(x).encode())


def value_key(*parts):
    h = hashlib.sha256()
    for p in parts:
        _feed(h, p)
    return h.hexdigest()


def scene_stamp(snapshot, geometry):
    """What the light views depend on beyond their own keys, by content: every instance's mesh
    (its arrays' digest) and slot materials, the raster's object table (matrices about the local
    origin, object texels), the materials' generated sources and the images' pixels. A datablock
    Blender re-evaluates to the same values (an animated property holding still) changes nothing."""
    return value_key([(snapshot.meshes[i.mesh].digest, i.slot_rows) for i in snapshot.instances],
                     geometry["objects"], [m.key for m in snapshot.materials],
                     sorted(snapshot.image_digests.items()))


def snapshot_key(snapshot):
    """Everything a frame reads of a snapshot besides the camera and size, by content: the
    instances (mesh digest, slot materials, matrix, ray visibility, object texels), the materials' generated
    sources, the images' pixels, the lights and the world. Two exports with one key render the
    same frame (the viewport keeps refining across a view_update that changed nothing of it)."""
    return value_key([(snapshot.meshes[i.mesh].digest, i.slot_rows, i.matrix, i.ray_class) for i in snapshot.instances],
                     snapshot.objects, [m.key for m in snapshot.materials], sorted(snapshot.image_digests.items()),
                     snapshot.lights, snapshot.world_key, list(snapshot.warnings))


class Reuse:
    """The last frame's light views under a scene stamp; what this frame looks up or adds is
    what the next one can reuse (nothing else is kept: memory stays one frame's views)."""

    def __init__(self, store, stamp):
        self.store, self.stamp = store, stamp
        same = store is not None and store.get("stamp") == stamp
        self.previous = store.get("views", {}) if same else {}
        self.current = {}
        self.hits = 0

    def get(self, key):
        value = self.previous.get(key)
        if value is not None:
            self.current[key] = value
            self.hits += 1
        return value

    def put(self, key, value):
        self.current[key] = value
        return value

    def commit(self, wanted=None):
        """Keep this frame's views for the next. A cancelled frame that its caller goes on with
        (frame/run.keep_finished) passes the keys it ``wanted``: it keeps what it finished and
        those of the last frame's views among them not yet looked up, a view being a function of
        its key — never more than one frame's views."""
        if self.store is not None:
            views = dict(self.current)
            for key in wanted or ():
                if key not in views and key in self.previous:
                    views[key] = self.previous[key]
            self.store.clear()
            self.store.update(stamp=self.stamp, views=views)
