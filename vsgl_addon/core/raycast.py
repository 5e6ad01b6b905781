"""Segment occlusion against a triangle soup: the ray tracer of the visibility oracle.

``Occluders(triangles).blocked(a, b)`` answers, per segment, whether any triangle cuts the open
segment from ``a`` to ``b`` (shortened by ``eps`` at both ends, so the surfaces the segment
starts and ends on do not count). Two engines, chosen by measurement (``bench/raycast_speed.py``
on the 2-core CI machine, 100 k triangles, random segments in a room):

* ``embree`` — Embree 4 through ``embreex`` (a test and bench dependency, not shipped):
  about 11 M segments/s, vectorised over numpy arrays;
* ``bvhtree`` — Blender's ``mathutils.bvhtree`` (always there inside Blender): about 0.34 M
  segments/s, one Python call per segment, 32× slower, so only the fallback.

``auto`` takes Embree where it imports. Both work in float32 (Embree's precision), which is why
``eps`` is needed at all: a segment ending on a surface may otherwise hit it.
"""
from __future__ import annotations

import numpy as np

ENGINES = ("auto", "embree", "bvhtree")


def available_engine(engine="auto"):
    """The engine ``engine`` resolves to here (``embree`` or ``bvhtree``), or raise ImportError."""
    if engine not in ENGINES:
        raise ValueError(f"unknown ray-cast engine {engine!r}; expected one of {ENGINES}")
    if engine in ("auto", "embree"):
        try:
            import embreex.rtcore_scene  # noqa: F401
            return "embree"
        except ImportError:
            if engine == "embree":
                raise
    import mathutils.bvhtree  # noqa: F401  (raises ImportError outside Blender)
    return "bvhtree"


class Occluders:
    """A static triangle soup ``(T, 3, 3)`` that segments are tested against."""

    def __init__(self, triangles, engine="auto"):
        tri = np.asarray(triangles, np.float64).reshape(-1, 3, 3)
        area2 = np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=-1)
        self.triangles = tri[np.isfinite(area2) & (area2 > 0)]   # degenerate ones block nothing
        self.engine = available_engine(engine)
        self._scene = None
        if len(self.triangles) == 0:
            return
        if self.engine == "embree":
            from embreex import rtcore_scene
            from embreex.mesh_construction import TriangleMesh
            self._scene = rtcore_scene.EmbreeScene()
            TriangleMesh(self._scene, np.ascontiguousarray(self.triangles, np.float32))
        else:
            from mathutils.bvhtree import BVHTree
            verts = self.triangles.reshape(-1, 3).tolist()
            polys = np.arange(3 * len(self.triangles)).reshape(-1, 3).tolist()
            self._scene = BVHTree.FromPolygons(verts, polys, all_triangles=True)

    def __len__(self):
        return int(len(self.triangles))

    def blocked(self, a, b, eps=1e-4):
        """Boolean per segment ``a → b`` ((N, 3) each): True where a triangle lies on it strictly
        between ``eps`` from either end. Segments shorter than ``2·eps`` are never blocked."""
        a = np.asarray(a, np.float64).reshape(-1, 3)
        d = np.asarray(b, np.float64).reshape(-1, 3) - a
        length = np.sqrt(np.einsum("ij,ij->i", d, d))
        out = np.zeros(a.shape[0], bool)
        todo = np.flatnonzero(length > 2.0 * eps)
        if self._scene is None or todo.size == 0:
            return out
        w = d[todo] / length[todo, None]
        o = a[todo] + eps * w
        far = length[todo] - 2.0 * eps
        if self.engine == "embree":
            hit = self._scene.run(np.ascontiguousarray(o, np.float32), np.ascontiguousarray(w, np.float32),
                                  dists=np.ascontiguousarray(far, np.float32), query="OCCLUDED")
            out[todo] = np.asarray(hit) >= 0
        else:
            from mathutils import Vector
            cast = self._scene.ray_cast
            out[todo] = [cast(Vector(oi), Vector(wi), float(fi))[0] is not None
                         for oi, wi, fi in zip(o.tolist(), w.tolist(), far.tolist())]
        return out
