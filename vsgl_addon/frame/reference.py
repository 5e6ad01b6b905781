"""The brute-force VPL sum over every texel of the frame's RSMs (core.reference): the oracle the
VSGLs' approximation error is measured against, with per-pair ray-cast visibility as the oracle
of the visibility term."""
from __future__ import annotations

import time

import numpy as np

from ..core import reference
from .casters import occluders
from .output import passes, surface_passes
from .settings import FrameResult


def reference_frame(frame, rsms, faces, keep):
    """The oracle's passes of a prepared frame whose camera G-buffer and RSMs were read back with
    the raw material inputs. With indirect shadows on every pair is ray cast
    (casters.occluders: Embree where ``embreex`` is installed, else Blender's BVH tree)."""
    snapshot, gbuf, origin, timings = frame.snapshot, frame.gbuf, frame.origin, frame.timings
    t0 = time.perf_counter()
    n = len(gbuf)
    diffuse, glossy = np.zeros((n, 3)), np.zeros((n, 3))
    occ = occluders(snapshot, origin) if frame.settings.visibility != "off" else None
    for rsm in rsms:
        ind = reference.vpl_brute_force(gbuf, rsm, should_stop=frame.should_stop, occluders=occ)
        diffuse += ind.diffuse
        glossy += ind.glossy
    timings["reference"] = time.perf_counter() - t0
    stats = {"vsgls": 0, "vpls": int(sum(int(r.valid.sum()) for r in rsms)), "rsm_faces": len(faces),
             "pixels": int(gbuf.valid.sum()), "triangles": snapshot.n_triangles, "backend": "reference"}
    surface = surface_passes(gbuf.position, gbuf.normal, gbuf.valid, snapshot, origin)
    res = FrameResult(passes(diffuse, glossy, surface, snapshot.width, snapshot.height), timings, stats,
                      frame.messages)
    if keep:
        res.rsms, res.gbuffer = rsms, gbuf
    return res
