"""The frame's visibility stage: indirect shadows from visibility maps (core/visibility.py),
rasterized over the scene's casters (frame/casters.py) on the GPU for both backends, and skipped
where nothing can occlude (a convex scene pays nothing)."""
from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from ..core import visibility as cvis
from ..gpu import visibility as gpu_vis
from .backend import check
from .casters import casters, occlusion_possible


@dataclass
class Visibility:
    """A frame's indirect shadows: the visibility clusters they are seen from (``vsgls``: the
    VSGLs' clusters split further, frame/run.cluster_counts), their maps and the atlas texture."""
    maps: object
    atlas: object
    vsgls: object


def visibility_maps(vs, snapshot, origin, extent, settings, should_stop, read):
    """The visibility maps of clusters ``vs`` rasterized over :func:`casters.casters`: a
    :class:`Visibility`; with ``read`` the atlas is also read back into ``Maps.atlas`` (the numpy
    backend's lookup)."""
    maps = cvis.build_maps(vs, settings.visibility_resolution, settings.visibility_maps)
    cell = cvis.PROXY_SIGMAS * float(np.median(np.sqrt(np.maximum(vs.variance, 0.0))))
    atlas = gpu_vis.render_maps(casters(snapshot, origin, cell), maps, far=4.0 * max(extent, 1e-6),
                                should_stop=should_stop)
    if read:
        maps.atlas = gpu_vis.download_atlas(atlas)
    return Visibility(maps, atlas, vs)


def visibility_key(views, settings):
    """The reuse key of the frame's visibility maps: its light views' keys and the maps' settings."""
    return ("visibility", tuple(views.keys), settings.visibility_resolution, settings.visibility_maps)


def casts_shadows(frame):
    """Whether the frame casts indirect shadows: maps asked for and something can occlude
    (:func:`casters.occlusion_possible`, tested once per frame: the light views ask too, so a
    convex scene makes no visibility clusters either)."""
    if frame.occludes is None:
        frame.occludes = frame.settings.visibility == "maps" and occlusion_possible(frame.snapshot)
    return frame.occludes


def visibility(frame, views, stats):
    """The :class:`Visibility` of the frame's visibility clusters, reused while their keys are
    unchanged, or None (indirect shadows off, no VSGLs, or nothing can occlude)."""
    s, vs = frame.settings, views.visibility_clusters
    if s.visibility != "maps" or not len(views.vsgls):
        return None
    if not casts_shadows(frame):
        stats["visibility"] = "skipped: nothing can occlude (convex scene)"
        return None
    t0 = time.perf_counter()
    key = visibility_key(views, s)
    vis = views.reuse.get(key) or views.reuse.put(key, visibility_maps(
        vs, frame.snapshot, frame.origin, views.extent, s, frame.should_stop, read=frame.backend.name == "numpy"))
    frame.timings["visibility maps"] = time.perf_counter() - t0
    stats["visibility_maps"] = vis.maps.count
    stats["visibility_clusters"] = len(vis.vsgls)
    frame.messages += vis.maps.warnings       # more maps asked for than fit the atlas
    check(frame.should_stop)
    return vis
