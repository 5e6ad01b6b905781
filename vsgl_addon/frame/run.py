"""One frame: prepare → camera → light views → visibility → shade → direct → output.

Plain data in, plain data out; the engine and the viewport only feed it and write or present the
passes. Everything is expressed relative to one local origin (the centre of the scene's bounds) so
float32 targets and the float32 shading path hold far from the world origin (vsgl-math.md H8).
Each stage is a function of the :class:`Frame` and what the stages before it returned; the
backend (frame/backend.py: NumPy or GLSL) is chosen once per frame.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from ..core import vsgl
from ..core.shading import Cancelled
from ..gpu.direct import depth_tile
from ..gpu.textures import download
from ..gpu.raster import upload_geometry
from ..reuse import Reuse, value_key
from . import direct as frame_direct
from . import drawlist, emitters
from .backend import backend_for, check
from .buffers import rsm_from_image
from .output import culling_stats, passes
from .reference import reference_frame
from .settings import NO_SOURCE, FrameResult, budget_vsgl_count
from .views import rsm_faces
from .visibility import casts_shadows, visibility, visibility_key


@dataclass
class Frame:
    """What every stage of one frame reads: the snapshot (its emitters prepared), the settings,
    the raster, the local origin and draw list, the backend, and the frame's messages and timings;
    the camera stage adds the camera raster (``cam_img``) and, where read back, the G-buffer."""
    snapshot: object
    settings: object
    raster: object
    origin: np.ndarray
    geometry: dict
    backend: object
    reference: bool
    direct: bool
    present: bool
    read: bool                   # stages read the raster back (NumPy, or intermediates kept)
    should_stop: object = None
    progress: object = None
    messages: list = field(default_factory=list)
    timings: dict = field(default_factory=dict)
    cam_img: dict = None
    gbuf: object = None
    receivers: np.ndarray = None  # a sample of the camera's visible points (frame-local) the suns fit to
    kernel_in: dict = None
    partial: dict = None         # what earlier slices of a sliced frame finished (the viewport's)
    occludes: bool = None        # indirect shadows asked for and something can occlude (visibility.casts_shadows)

    @property
    def eye(self):
        cam = self.snapshot.camera
        return cam["position"] - self.origin, cam["forward"], cam["ortho"]


@dataclass
class LightViews:
    """The frame's RSM faces and what was made of them: their reuse keys, the core RSMs (where
    read back), the VSGLs, the visibility clusters (the VSGLs' clusters split further: what
    the indirect shadows are seen from, frame/visibility.py; the VSGLs themselves where the frame
    casts no shadows) and the direct path's shadow depths."""
    faces: list
    keys: list
    reuse: Reuse
    extent: float
    rsms: list
    vsgls: object = None
    visibility_clusters: object = None
    depths: list = None
    reused: int = 0


def run_frame(snapshot, raster, settings, should_stop=None, progress=None,
              keep_intermediates=False, store=None, partial=None) -> FrameResult:
    """Compute the VSGL passes of one frame; ``raster`` is :func:`gpu.raster.rasterize`.

    ``settings.backend`` is ``numpy`` or ``glsl`` (the latter needs the GPU context of
    ``render()``). ``should_stop`` is polled between stages, RSM faces and shading chunks (raises
    :class:`core.shading.Cancelled`). With ``settings.direct`` the frame also has the VSGL direct
    path: the passes then hold ``VSGL Direct`` and a ``Combined`` of direct + indirect + emission
    over the world; with ``settings.present`` (GLSL) that image stays on the GPU as
    ``FrameResult.image`` and no pass is read back. ``store``: where the light views are kept for
    the next frame (reuse.py) instead of the scene cache's own (the viewport keeps one per step).
    A cancelled frame keeps the light views it finished in the store; ``partial`` (a dict kept by
    the caller) also keeps its shading bands, so calling again with the same inputs goes on where
    it stopped (the viewport's slices).
    """
    w, h = snapshot.width, snapshot.height
    if snapshot.camera is None:
        zeros = np.zeros((w * h, 3), np.float32)
        return FrameResult(passes(zeros, zeros, None, w, h), {}, {},
                           [*snapshot.warnings, "The scene has no camera: VSGL passes are black"])
    frame = prepare(snapshot, raster, settings, should_stop, progress, keep_intermediates)
    frame.partial = partial
    surface = camera(frame)
    views = light_views(frame, store, keep_intermediates)
    frame.messages += frame.geometry["warnings"]     # materials drawn flat: their shader did not compile
    if frame.reference:
        return reference_frame(frame, views.rsms, views.faces, keep_intermediates)
    stats = {"vsgls": len(views.vsgls), "rsm_faces": len(views.faces), "rsm_faces_reused": views.reused,
             "pixels": surface[2] if surface is not None else None, "triangles": frame.snapshot.n_triangles,
             "backend": settings.backend}
    try:
        vis = visibility(frame, views, stats)
        indirect, tiles = frame.backend.shade(frame, views.vsgls, vis)
    except Cancelled:
        keep_finished(frame, views)
        raise
    extra, image = ({}, None)
    if frame.direct:
        t0 = time.perf_counter()
        extra, image = frame.backend.direct(frame, indirect, direct_inputs(frame, views, stats))
        frame.timings["direct"] = time.perf_counter() - t0
    if tiles is not None:
        stats.update(culling_stats(tiles))
    views.reuse.commit()
    if frame.present:
        return FrameResult({}, frame.timings, stats, frame.messages, image=image)
    ind = frame.backend.indirect_passes(frame, indirect)
    res = FrameResult(passes(ind.diffuse, ind.glossy, surface, w, h, extra), frame.timings, stats, frame.messages)
    if keep_intermediates:
        res.rsms, res.gbuffer, res.vsgls = views.rsms, frame.gbuf, views.vsgls
    return res


def prepare(snapshot, raster, settings, should_stop=None, progress=None, keep_intermediates=False):
    """The :class:`Frame`: local origin, draw list (uploaded to the GPU), the emitters cut into
    pieces and the emissive patches measured (frame/emitters.py), the backend."""
    lo, hi = snapshot.bounds()
    origin = 0.5 * (lo + hi)
    reference = settings.indirect == "reference"
    backend = backend_for(settings, reference)
    direct = settings.direct and not reference
    check(should_stop)
    timings = {}
    t0 = time.perf_counter()
    geometry = drawlist.geometry(snapshot, origin)
    upload_geometry(geometry)      # before any raster: it starts the frame's material warnings
    timings["upload"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    prepared, emitter_messages = emitters.prepare(snapshot, raster, geometry, origin, settings.fit_rsm,
                                                  settings.emitter_pieces)
    timings["emitters"] = time.perf_counter() - t0
    messages = [*snapshot.warnings, *emitter_messages]
    if not prepared.lights and not direct:
        messages.append(NO_SOURCE)
    return Frame(prepared, settings, raster, origin, geometry, backend, reference, direct,
                 present=direct and backend.name == "glsl" and settings.present,
                 read=backend.name == "numpy" or keep_intermediates, should_stop=should_stop,
                 progress=progress, messages=messages, timings=timings)


def camera(frame, material=None):
    """The camera raster (``frame.cam_img``; the raw material targets for the oracle) and its
    surface passes (Depth, Normal, covered pixels) as the backend reads them; a sliced frame
    (``partial``) keeps its raster for the next slice."""
    t0 = time.perf_counter()
    kept = {} if frame.partial is None else frame.partial     # a sliced frame rasterizes its camera once
    if "camera" not in kept:
        kept["camera"] = drawlist.raster_camera(frame.snapshot, frame.raster, frame.origin, frame.geometry,
                                                read=frame.read,
                                                material=frame.reference if material is None else material,
                                                emission=frame.direct)
    frame.cam_img = kept["camera"]
    surface = frame.backend.camera(frame)
    frame.receivers = visible_points(frame)
    frame.timings["camera"] = time.perf_counter() - t0
    return surface


#: the most visible points a sun's view is fitted to (a fixed stride over the covered pixels)
RECEIVER_SAMPLES = 1 << 15


def visible_points(frame):
    """Every k-th covered pixel's position (frame-local, at most :data:`RECEIVER_SAMPLES`) where a
    sun's view will be fitted to them (views.sun_views), else None. Read from the G-buffer where
    it was read back, else the position target alone is downloaded (kept with the camera raster,
    which a sliced frame keeps)."""
    img, snapshot = frame.cam_img, frame.snapshot
    s = frame.settings
    if not (s.fit_rsm and s.fit_camera) or not any(light["type"] == "SUN" for light in snapshot.lights):
        return None
    if frame.gbuf is not None:
        pos = frame.gbuf.position[frame.gbuf.valid]
    else:
        if "position" not in img:
            img["position"] = download(img["textures"]["position"])
        pos = img["position"][img["position"][:, 3] > 0.5, :3]
    return np.asarray(pos[::max(1, -(-len(pos) // RECEIVER_SAMPLES))], np.float64)


def face_list(frame):
    """The frame's RSM faces (frame/views.py: a sun's fitted to ``frame.receivers``), once per
    receiver class (drawlist.receiver_faces);
    with indirect shadows on, an emissive surface shadows its own bounce
    (core.lights.near_field_flux)."""
    s = frame.settings
    faces = drawlist.receiver_faces(frame.snapshot, rsm_faces(frame.snapshot, frame.origin, s.rsm_resolution,
                                                              s.fit_rsm, frame.receivers))
    if not frame.reference and s.visibility != "off":
        for f in faces:
            f["emitter_occludes"] = f["light"].get("shape") == "PATCH"
    return faces


def scene_extent(snapshot):
    lo, hi = snapshot.bounds()
    return float(np.max(hi - lo)) if np.all(np.isfinite(hi - lo)) else 0.0


def light_views(frame, store=None, keep_intermediates=False):
    """Every RSM face rasterized and turned into VSGLs (and, for the direct path, a shadow depth),
    or reused from the last frame where its inputs did not change (reuse.py): a reused face is
    not rasterized at all. Never reused for the oracle (it reads the raw material targets) or
    when the intermediates are kept (tests, export)."""
    s, snapshot, timings = frame.settings, frame.snapshot, frame.timings
    t0 = time.perf_counter()
    faces = face_list(frame)
    reuse = Reuse(reuse_store(snapshot, frame.reference or keep_intermediates, store), frame.geometry["stamp"])
    extent = scene_extent(snapshot)
    glsl = frame.backend.name == "glsl"
    counts = [cluster_counts(frame, n) for n in face_counts(frame, faces)]
    keys = [value_key(f, s.rsm_resolution, glsl, s.clustering, s.level, n, extent) for f, n in zip(faces, counts)]
    reused = [reuse.get(key) for key in keys]
    if frame.direct:           # a face reused without its shadow depth is rasterized again
        reused = [v if v is not None and v.get("depth") is not None else None for v in reused]
    views = LightViews(faces, keys, reuse, extent, [], reused=sum(v is not None for v in reused))
    if frame.reference:        # the oracle sums the texels themselves, with the raw material inputs
        for f in faces:
            check(frame.should_stop)
            views.rsms.append(rsm_from_image(f, drawlist.raster_face(frame.raster, frame.geometry, f, material=True)))
        timings["raster"] = time.perf_counter() - t0
        return views
    sets, finer, views.depths = [], [], []
    try:
        for i, f in enumerate(faces):
            check(frame.should_stop)
            view = reused[i]
            if view is None:
                view, rsm = _face_view(frame, f, counts[i], extent)
                reuse.put(keys[i], view)
                if keep_intermediates:
                    views.rsms.append(rsm)
            sets.append(view["vsgls"][0])
            finer.append(view["vsgls"][-1])
            views.depths.append(view["depth"])
        check(frame.should_stop)
    except Cancelled:
        keep_finished(frame, views)
        raise
    views.vsgls = vsgl.VSGLSet.concatenate(sets)
    views.visibility_clusters = (views.vsgls if all(a is b for a, b in zip(sets, finer))
                                 else vsgl.VSGLSet.concatenate(finer))
    return views


def cluster_counts(frame, count):
    """The cluster counts of one RSM face: its VSGLs and, where the frame casts indirect shadows
    (visibility.casts_shadows: not the oracle's, not a convex scene's), its visibility clusters,
    Shadow Points × as many (core/visibility.py: each is seen from one point, and a VSGL's
    shadows need several points of its cluster)."""
    s = frame.settings
    refine = int(s.visibility_points)
    if frame.reference or refine <= 1 or s.clustering != "importance" or not casts_shadows(frame):
        return (count,)           # the fixed clusterings (tiles, two, texels) have no finer level
    return (count, count * refine)


def keep_finished(frame, views):
    """A cancelled frame that its caller goes on with (``partial``: the viewport's slices) keeps
    the light views and visibility maps it finished; any other cancelled frame keeps nothing."""
    if frame.partial is not None:
        views.reuse.commit(wanted=[*views.keys, visibility_key(views, frame.settings)])


def _face_view(frame, face, counts, extent):
    """One RSM face rasterized and made into its VSGLs at each of ``counts`` (:func:`cluster_counts`)
    and, for the direct path, its shadow depth: ``(view, core RSM or None)`` (the RSM where the
    frame reads the raster back). Its textures go when it returns (GPU memory: one face's at a
    time)."""
    t0 = time.perf_counter()
    img = drawlist.raster_face(frame.raster, frame.geometry, face, read=frame.read)
    rsm = rsm_from_image(face, img) if frame.read else None
    t1 = time.perf_counter()
    sets = frame.backend.generate(frame, face, img, rsm, counts, extent)
    if "receivers" in face:
        for vs in sets:
            vs.receivers = np.tile(np.asarray(face["receivers"], float), (len(vs), 1))
    view = {"vsgls": sets, "depth": depth_tile(img["textures"]["position"], face) if frame.direct else None}
    t2 = time.perf_counter()
    frame.timings["raster"] = frame.timings.get("raster", 0.0) + t1 - t0
    frame.timings["generate"] = frame.timings.get("generate", 0.0) + t2 - t1
    return view, rsm


def face_counts(frame, faces):
    """The clusters of each RSM face: VSGL Count × the face's share of its light
    (views.light_faces), at least one. Under Time Budget the count per source is the rule's
    (budget_vsgl_count), halved while the faces' VSGLs exceed the budget's pairs — a cluster is up
    to two VSGLs, its diffuse and its glossy lobe (core.vsgl.generate), and each face at least one
    cluster; a frame with more light views than the budget allows says so."""
    s, snapshot = frame.settings, frame.snapshot

    def per_face(count):
        return [max(1, int(round(count * f.get("budget_share", 1.0)))) for f in faces]
    if s.budget is None:
        return per_face(s.vsgl_count)
    pixels = snapshot.width * snapshot.height
    allowed = s.budget[0] * 1e-3 * s.budget[1] * 1e6 / max(pixels, 1)      # VSGLs in all
    count = budget_vsgl_count(pixels, *s.budget, sources(snapshot.lights))
    while count > 2 and 2 * sum(per_face(count)) > allowed:
        count //= 2
    counts = per_face(count)
    if 2 * sum(counts) > allowed:
        frame.messages.append(f"Time Budget: the frame's {len(faces)} light views take up to {2 * sum(counts)} "
                              f"VSGLs, more than the {allowed:.0f} its budget allows at this resolution and "
                              "throughput")
    return counts


def sources(lights):
    """The VSGL sources of the Time Budget rule: every light and emissive patch, and the world
    as one (its suns share one light's count, as a cut light's pieces do: frame/emitters.cut_light)."""
    return (round(sum(light.get("budget_share", 1.0) for light in lights if not light.get("world")))
            + any(light.get("world") for light in lights))


def reuse_store(snapshot, private, store=None):
    """The reuse store of a frame (reuse.py): ``store``, else the scene cache's, or None (nothing
    reused)."""
    if private or snapshot.cache is None:
        return None
    return snapshot.cache.views if store is None else store


def direct_inputs(frame, views, stats):
    """The direct path's light samples, shadow maps and world light (frame/direct.py)."""
    picked, ranges = frame_direct.shadow_faces(views.faces)
    light_samples = frame_direct.samples(frame.snapshot.lights, ranges, frame.origin, frame.settings.area_samples)
    shadow = frame_direct.shadow_maps(views.faces, picked, [views.depths[i] for i in picked])
    stats["direct_samples"] = len(light_samples)
    return light_samples, shadow, frame_direct.world_light(frame.snapshot)


def frame_buffers(snapshot, raster, settings):
    """(origin, camera G-buffer, RSMs) of one frame as core arrays with the raw material inputs, in
    the frame's local coordinates — what the VSGL stages consume (export operator, tests, bench):
    the same stages as :func:`run_frame`, every face rasterized and read back."""
    frame = prepare(snapshot, raster, settings, keep_intermediates=True)
    frame.direct = False
    gbuf = None
    if frame.snapshot.camera is not None:
        camera(frame, material=True)
        gbuf = frame.gbuf
    rsms = [rsm_from_image(f, drawlist.raster_face(raster, frame.geometry, f, material=True))
            for f in face_list(frame)]
    return frame.origin, gbuf, rsms
