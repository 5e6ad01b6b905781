"""One frame: snapshot → raster (G-buffer + RSMs) → VSGL generation → shading → pass arrays.

Plain data in, plain data out; the engine only feeds it and writes the passes. Everything is
expressed relative to one local origin (the centre of the scene's bounds) so float32 targets and
the float32 shading path hold far from the world origin (vsgl-math.md H8).
"""
from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass, field

import numpy as np

from . import direct_light, emitters
from .core import culling, principled, reference, shading, vsgl
from .core import direct as core_direct
from .core import visibility as cvis
from .core.numerics import normalize
from .light_views import face_flux, face_light_uniforms, rsm_faces, translate
from .reuse import Reuse, scene_stamp, value_key
from .scene.cache import content_digest
from .scene.export import OBJECT_TEXELS, normal_matrices, slot_material_rows


@dataclass
class FrameSettings:
    rsm_resolution: int = 128
    clustering: str = "importance"
    level: int = 4
    vsgl_count: int = 64
    model: str = shading.DEFAULT_MODEL
    precision: str = "float32"
    backend: str = "numpy"
    fit_rsm: bool = True            # fit each RSM face's window to the geometry it sees; cull empty faces
    emitter_pieces: int | None = None  # pieces per side of every area emitter; None: the near-field rule
    rough_cutoff: float | None = 0.2025  # GGX α (roughness 0.45) from which receivers take the rough shortcut
    indirect: str = "vsgl"          # or "reference": brute-force VPL sum over the same RSMs
    cull_tolerance: float | None = None  # per-tile VSGL culling at error ≤ ε·L_ref (core.culling); None: off
    visibility: str = "maps"        # indirect shadows: "maps" (core/visibility.py) or "off"
    visibility_scale: int = 2       # the visibility ratio per block of scale × scale pixels
    visibility_resolution: int = 32  # cube-face side of each visibility map
    visibility_maps: int = 32       # maps at most; more VSGLs share them (core.visibility.build_maps)
    chunk_pairs: int = 32768
    direct: bool = False            # the VSGL direct path: lights (RSM depths as shadows), world, emission
    area_samples: int = 4           # elements per side of each area piece in the direct path (direct_light.py)
    transparent: bool = False       # Film > Transparent: no world behind geometry, alpha = coverage
    present: bool = False           # keep the composited image on the GPU (FrameResult.image; the viewport)


NO_SOURCE = ("No light or emissive surface casts VSGL indirect light: indirect passes are black "
             "(spot, point, sun and area lights and emissive materials do)")

#: Quality presets: (RSM resolution, VSGL count per light), importance clustering.
QUALITY_PRESETS = {"DRAFT": (64, 16), "STANDARD": (128, 64), "HIGH": (256, 256)}


def budget_vsgl_count(pixels, budget_ms, throughput_mpairs, lights=1):
    """VSGL count per light whose shading fits ``budget_ms`` at ``throughput_mpairs`` million
    (pixel × VSGL) pairs per second: K = budget·throughput/(pixels·lights), clamped to [2, 4096]
    and rounded down to a power of two. A fixed function of the settings, never of a timing, so
    a static scene never flickers and every farm node picks the same K."""
    k = budget_ms * 1e-3 * throughput_mpairs * 1e6 / max(1, pixels * max(1, lights))
    k = int(min(max(k, 2.0), 4096.0))
    return 1 << (k.bit_length() - 1)


@dataclass
class FrameResult:
    passes: dict
    timings: dict = field(default_factory=dict)
    stats: dict = field(default_factory=dict)
    messages: list = field(default_factory=list)
    rsms: list = field(default_factory=list)
    gbuffer: shading.GBuffer | None = None
    vsgls: vsgl.VSGLSet | None = None
    image: object = None            # with FrameSettings.present: the RGBA GPUTexture of the frame


def instance_table(snapshot, origin):
    """The raster's object table (instances, gpu/raster.TABLE_TEXELS, 4) float32: each row the
    object's texels (scene/export.object_row) and then its object → frame-local matrix (3 rows of
    [L | t − origin], formed in float64 so a far-away object keeps its precision), the rows of its
    normal matrix (scene/export.normal_matrices: ∝ L⁻ᵀ), and (ray-visibility bits, det L's sign,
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


def _geometry(snapshot, origin):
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
    return {"draws": draws, "objects": instance_table(snapshot, origin), "images": snapshot.images,
            "gpu_images": {}, "origin": np.asarray(origin, np.float64)}


def subset_geometry(geometry, snapshot, instance, tris):
    """The draw list of some triangles (``tris``, mesh-local) of one instance alone, sharing
    ``geometry``'s object table and images (emitters.py measures an emissive patch with it)."""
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


def _material(img):
    """The raw Principled inputs of a raster read with ``material=True`` (else None)."""
    if "m0" not in img:
        return None
    return principled.Principled.unpacked(np.concatenate([img[f"m{i}"] for i in range(4)], 1))


def rsm_from_image(face, img):
    """Core :class:`vsgl.RSM` arrays of one rasterized face (the numpy backend's input)."""
    n = face["resolution"]
    ok = img["covered"]
    pos = img["position"][:, :3].astype(np.float64)
    nor = normalize(img["normal"][:, :3].astype(np.float64))
    flux, to_light = face_flux(face, pos, nor)
    return vsgl.RSM(pos, nor, img["albedo"][:, :3],
                    img["spec"][:, :3], img["spec"][:, 3], flux * ok[:, None], to_light, (n, n), ok,
                    material=_material(img), components=face["light"].get("components", (1.0, 1.0)),
                    receivers=face.get("receivers", (1.0, 1.0)))


def _camera_view_proj(snapshot, origin):
    cam = snapshot.camera
    return cam["projection"] @ np.linalg.inv(cam["world"]) @ translate(origin)


def raster_camera(snapshot, raster, origin, geometry, read=True, material=False, emission=False):
    cam = snapshot.camera
    return raster(geometry, _camera_view_proj(snapshot, origin), snapshot.width, snapshot.height,
                  cam["position"] - origin, cam["forward"], cam["ortho"], read=read, material=material,
                  emission=emission)


def gbuffer_from_image(snapshot, origin, img):
    """Core :class:`shading.GBuffer` of the camera raster; the view is recomputed in float64."""
    cam = snapshot.camera
    ok = img["covered"]
    pos = img["position"][:, :3].astype(np.float64)
    if cam["ortho"]:
        view = np.broadcast_to(-cam["forward"], pos.shape)
    else:
        view = normalize(cam["position"] - origin - pos)
    nrm = normalize(img["normal"][:, :3].astype(np.float64))
    spec = img["spec"]
    fresnel = np.concatenate([img["fresnel"], np.maximum(img["position"][:, 3:4], 1.0)], 1)
    return shading.GBuffer(pos, nrm, view, img["albedo"][:, :3], spec[:, :3], spec[:, 3], ok,
                           coat=img["albedo"][:, 3], coat_alpha=img["normal"][:, 3], material=_material(img),
                           fresnel=fresnel)


def scene_extent(snapshot):
    lo, hi = snapshot.bounds()
    return float(np.max(hi - lo)) if np.all(np.isfinite(hi - lo)) else 0.0


def _check(should_stop):
    """Cancel point between stages and between RSM faces (``test_break`` in the engine)."""
    if should_stop is not None and should_stop():
        raise shading.Cancelled()


def run_frame(snapshot, raster, settings: FrameSettings, should_stop=None, progress=None,
              keep_intermediates=False, store=None) -> FrameResult:
    """Compute the VSGL passes of one frame; ``raster`` is :func:`gpu.raster.rasterize`.

    ``settings.backend`` is ``numpy`` or ``glsl`` (the latter needs the GPU context of
    ``render()``); both take the same raster, clusters and σ² floor. ``should_stop`` is polled
    between stages, RSM faces and shading chunks (raises :class:`shading.Cancelled`). With
    ``settings.direct`` the frame also has the VSGL direct path (direct_light.py, core/direct.py):
    the passes then hold ``VSGL Direct`` and a ``Combined`` of direct + indirect + emission over
    the world; with ``settings.present`` (GLSL) that image stays on the GPU as ``FrameResult.image``
    and no pass is read back. ``store``: where the light views are kept for the next frame
    (reuse.py) instead of the scene cache's own (the viewport keeps one per refinement step).
    """
    w, h = snapshot.width, snapshot.height
    zeros = np.zeros((w * h, 3), np.float32)
    timings = {}
    lo, hi = snapshot.bounds()
    origin = 0.5 * (lo + hi)
    messages = list(snapshot.warnings)
    if snapshot.camera is None:
        messages.append("The scene has no camera: VSGL passes are black")
        return FrameResult(_passes(zeros, zeros, None, w, h), timings, {}, messages)
    reference = settings.indirect == "reference"
    glsl = settings.backend == "glsl" and not reference
    direct = settings.direct and not reference
    present = direct and glsl and settings.present
    read = not glsl or keep_intermediates
    _check(should_stop)
    t0 = time.perf_counter()
    geometry = _geometry(snapshot, origin)
    from .gpu.raster import upload_geometry
    upload_geometry(geometry)
    timings["upload"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    snapshot, emitter_messages = emitters.prepare(snapshot, raster, geometry, origin, settings.fit_rsm,
                                                  settings.emitter_pieces)
    messages += emitter_messages
    if not snapshot.lights and not direct:
        messages.append(NO_SOURCE)
    cam_img = raster_camera(snapshot, raster, origin, geometry, read=read, material=reference, emission=direct)
    surface = None
    if read:
        gbuf = gbuffer_from_image(snapshot, origin, cam_img)
        surface = _surface_passes(gbuf.position, gbuf.normal, gbuf.valid, snapshot, origin)
    else:
        gbuf = None
        if not present:
            # the GLSL path reads back only what the Depth and Normal passes need, and turns it into
            # those passes at once (4K: every full-frame array is 130 MB)
            from .gpu.textures import download
            pos = download(cam_img["textures"]["position"])
            valid = pos[:, 3] > 0.5
            nrm = download(cam_img["textures"]["normal"])
            surface = _surface_passes(pos[:, :3], nrm[:, :3], valid, snapshot, origin)
            del pos, nrm
    faces = receiver_faces(snapshot, rsm_faces(snapshot, origin, settings.rsm_resolution, settings.fit_rsm))
    if not reference and settings.visibility != "off":
        for f in faces:       # an emissive surface shadows its own bounce (core.lights.near_field_flux)
            f["emitter_occludes"] = f["light"].get("shape") == "PATCH"
    # light views of the last frame whose inputs did not change are reused (reuse.py): a face
    # whose VSGLs (and, for the direct path, shadow depth) the last frame made from the same inputs
    # is not rasterized again. Never for the oracle (it reads the raw material targets) or when
    # the intermediates are kept (tests, export)
    store = reuse_store(snapshot, reference or keep_intermediates, store)
    reuse = Reuse(store, scene_stamp(snapshot, geometry))
    extent = scene_extent(snapshot)
    counts = [max(1, int(round(settings.vsgl_count * f.get("budget_share", 1.0)))) for f in faces]
    keys = [value_key(f, settings.rsm_resolution, glsl, settings.clustering, settings.level, count, extent)
            for f, count in zip(faces, counts)]
    reused = [reuse.get(key) for key in keys]
    if direct:           # a face reused without its shadow depth is rasterized again
        reused = [v if v is not None and v.get("depth") is not None else None for v in reused]
    images = []
    for f, view in zip(faces, reused):
        _check(should_stop)
        images.append(None if view is not None else raster_face(raster, geometry, f, read=read, material=reference))
    timings["raster"] = time.perf_counter() - t0
    messages += geometry["warnings"]         # materials drawn flat: their shader did not compile
    faces_reused = sum(v is not None for v in reused)
    rsms = [None if img is None else rsm_from_image(f, img) for f, img in zip(faces, images)] if read else []
    if reference:
        return _reference_frame(snapshot, gbuf, rsms, faces, origin, timings, messages, should_stop,
                                keep_intermediates, settings.visibility != "off")
    t0 = time.perf_counter()
    sets, depths = [], []
    for i, f in enumerate(faces):
        _check(should_stop)
        view = reused[i]
        if view is None:
            if glsl:
                from .gpu import generate as gpu_generate
                vs_f = gpu_generate.generate_textures(
                    _kernel_inputs(images[i]["textures"]), (f["resolution"],) * 2, face_light_uniforms(f),
                    settings.clustering, settings.level, counts[i], extent)
            else:
                vs_f = vsgl.generate(rsms[i], settings.clustering, level=settings.level, count=counts[i],
                                     extent=extent)
            if "receivers" in f:
                vs_f.receivers = np.tile(np.asarray(f["receivers"], float), (len(vs_f), 1))
            view = {"vsgls": vs_f, "depth": None}
            if direct:
                from .gpu.direct import depth_tile
                view["depth"] = depth_tile(images[i]["textures"]["position"], f)
            reuse.put(keys[i], view)
        sets.append(view["vsgls"])
        depths.append(view["depth"])
    vs = vsgl.VSGLSet.concatenate(sets)
    timings["generate"] = time.perf_counter() - t0
    _check(should_stop)
    stats = {"vsgls": len(vs), "rsm_faces": len(faces), "rsm_faces_reused": faces_reused,
             "pixels": surface[2] if surface is not None else None, "triangles": snapshot.n_triangles,
             "backend": settings.backend}
    vis = None
    if settings.visibility == "maps" and len(vs) and not occlusion_possible(snapshot):
        stats["visibility"] = "skipped: nothing can occlude (convex scene)"
    elif settings.visibility == "maps" and len(vs):
        t0 = time.perf_counter()
        key = ("visibility", tuple(keys), settings.visibility_resolution, settings.visibility_maps)
        vis = reuse.get(key) or reuse.put(key, _visibility_maps(vs, snapshot, origin, extent, settings,
                                                                 should_stop, read=not glsl))
        timings["visibility maps"] = time.perf_counter() - t0
        stats["visibility_maps"] = vis[0].count
        messages += vis[0].warnings
        _check(should_stop)
    cam = snapshot.camera
    eye = (cam["position"] - origin, cam["forward"], cam["ortho"])
    world = _world(snapshot) if direct else None
    light_samples = shadow = None
    if direct:
        picked, ranges = direct_light.shadow_faces(faces)
        light_samples = direct_light.samples(snapshot.lights, ranges, origin, settings.area_samples)
        shadow = direct_light.shadow_maps(faces, picked, [depths[i] for i in picked])
        stats["direct_samples"] = len(light_samples)
    image = None
    if glsl:
        images.clear()           # the RSM textures are no longer needed (GPU memory)
        kernel_in = _kernel_inputs(cam_img["textures"])
        out, tiles = _shade_glsl(kernel_in, w, h, vs, settings, should_stop, progress, eye, timings, vis)
        passes = {}
        if direct:
            from .gpu import direct as gpu_direct
            t0 = time.perf_counter()
            world_tex = _world_textures(world)
            lit = gpu_direct.direct_textures(kernel_in, w, h, light_samples, shadow, world_tex, eye,
                                             geometry["gpu_images"]["__lut__"])
            image = gpu_direct.composite(kernel_in, cam_img["textures"]["emission"], lit, out, w, h, world_tex,
                                         np.linalg.inv(_camera_view_proj(snapshot, origin)), eye,
                                         settings.transparent)
            timings["direct"] = time.perf_counter() - t0
            if not present:
                passes = _read_direct(lit, image)
        kernel_in.clear()        # free the G-buffer textures before the read-backs
        cam_img["textures"].clear()
        ind = None if present else _read_indirect(out, w, h)
    else:
        tiles = None
        if settings.cull_tolerance is not None and len(vs):
            t0 = time.perf_counter()
            tiles = culling.cull(gbuf, w, h, vs, shading.variance_floor(vs, np.float64), settings.model,
                                 settings.cull_tolerance, shading.shade, rough_cutoff=settings.rough_cutoff)
            timings["cull"] = time.perf_counter() - t0
            _check(should_stop)
        used = tiles is not None and culling.worth_it(tiles)
        t0 = time.perf_counter()
        dtype = np.float64 if settings.precision == "float64" else np.float32
        ind = shading.shade(gbuf, vs, settings.model, dtype=dtype, chunk_pairs=settings.chunk_pairs,
                            should_stop=should_stop, progress=progress, rough_cutoff=settings.rough_cutoff,
                            cull=tiles if used else None)
        timings["shade"] = time.perf_counter() - t0
        if vis is not None:
            t0 = time.perf_counter()
            full = cvis.frame_ratio(gbuf, vs, vis[0], shading.variance_floor(vs, np.float64), w, h,
                                    settings.visibility_scale)
            ind.diffuse = (ind.diffuse * full[:, 0:1]).astype(ind.diffuse.dtype)
            ind.glossy = (ind.glossy * full[:, 1:2]).astype(ind.glossy.dtype)
            timings["visibility"] = time.perf_counter() - t0
        passes = {}
        if direct:
            t0 = time.perf_counter()
            passes = _direct_numpy(gbuf, cam_img["emission"], ind, light_samples, shadow, world, snapshot, origin,
                                   settings.transparent)
            timings["direct"] = time.perf_counter() - t0
    if tiles is not None:
        stats.update(_culling_stats(tiles))
    reuse.commit()
    if present:
        return FrameResult({}, timings, stats, messages, image=image)
    res = FrameResult(_passes(ind.diffuse, ind.glossy, surface, w, h, passes), timings, stats, messages)
    if keep_intermediates:
        res.rsms, res.gbuffer, res.vsgls = rsms, gbuf, vs
    return res


def reuse_store(snapshot, private, store=None):
    """The reuse store of a frame (reuse.py): ``store``, else the scene cache's, or None (nothing
    reused)."""
    if private or snapshot.cache is None:
        return None
    return snapshot.cache.views if store is None else store


def _world(snapshot):
    """``(radiance, entry)`` of the snapshot's world, or None: ``entry["sh"]`` its SH irradiance
    coefficients (core/direct.world_sh), made once per map (by its content key,
    SceneSnapshot.world_key; a snapshot without one: its pixels' digest) and kept on the scene cache
    with the GPU textures (:func:`_world_textures`)."""
    if snapshot.world is None:
        return None
    radiance = snapshot.world
    key = snapshot.world_key or ("pixels", content_digest(radiance))
    kept = {} if snapshot.cache is None else snapshot.cache.world
    if kept.get("key") != key:
        from .scene.world import directions
        kept.clear()
        kept.update(key=key, sh=core_direct.world_sh(radiance, *directions(*radiance.shape[:2])))
    return radiance, kept


def _world_textures(world):
    """The world's GPU textures (gpu/direct.world_textures) with whether there is a world, made
    once per world map and kept with its coefficients."""
    from .gpu.direct import world_textures
    if world is None:
        return world_textures(None, None), False
    radiance, entry = world
    if "textures" not in entry:
        entry["textures"] = world_textures(radiance, entry["sh"])
    return entry["textures"], True


def _read_indirect(out, w, h):
    from .gpu.textures import download
    if out is None:
        return shading.Indirect(np.zeros((w * h, 3), np.float32), np.zeros((w * h, 3), np.float32))
    diffuse = np.ascontiguousarray(download(out[0])[:, :3])
    glossy = np.ascontiguousarray(download(out[1])[:, :3])
    return shading.Indirect(diffuse, glossy)


def _read_direct(lit, image):
    """``VSGL Direct`` and ``Combined`` read back from the GPU direct path."""
    from .gpu.textures import download
    d = download(lit[0])[:, :3] + download(lit[1])[:, :3]
    return {"VSGL Direct": np.ascontiguousarray(d), "Combined": download(image)}


def _direct_numpy(gbuf, emission, ind, light_samples, shadow, world, snapshot, origin, transparent):
    """``VSGL Direct`` and ``Combined`` of the numpy backend (core/direct.py; gpu/shaders/composite.glsl's twin)."""
    from .gpu.textures import download
    arrays = dataclasses.replace(shadow, depth=[download(t)[:, 0].reshape(t.height, t.width) for t in shadow.depth])
    dd, dg = core_direct.direct(gbuf, light_samples, arrays)
    if world is not None:
        ad, ag = core_direct.ambient(gbuf, world[0], world[1]["sh"])
        dd, dg = dd + ad, dg + ag
    lit = dd + dg
    covered = gbuf.valid
    combined = np.zeros((len(gbuf), 4))
    combined[:, :3] = np.where(covered[:, None], lit + ind.diffuse + ind.glossy + emission[:, :3], 0.0)
    if world is not None and not transparent and not covered.all():
        cam = snapshot.camera
        dirs = core_direct.view_directions(np.linalg.inv(_camera_view_proj(snapshot, origin)),
                                           cam["position"] - origin, cam["forward"], cam["ortho"],
                                           snapshot.width, snapshot.height)
        combined[~covered, :3] = core_direct.equirect_lookup(world[0], dirs[~covered])
    combined[:, 3] = covered if transparent else 1.0
    return {"VSGL Direct": lit.astype(np.float32), "Combined": np.nan_to_num(combined).astype(np.float32)}


def _culling_stats(tiles):
    """A frame's tile culling in its statistics: the share of pairs it would keep, the share
    shaded (all where culling was not worth it), the per-pixel error bound and L_ref."""
    used = culling.worth_it(tiles)
    return {"cull_would_keep": tiles.kept_fraction, "kept_pairs": tiles.kept_fraction if used else 1.0,
            "cull_error_bound": float(tiles.error_bound.max(initial=0.0)) if used else 0.0,
            "cull_reference": tiles.reference}


def occluders(snapshot, origin, engine="auto"):
    """The snapshot's triangles about ``origin`` as :class:`core.raycast.Occluders`."""
    from .core.raycast import Occluders
    return Occluders(np.asarray(snapshot.positions, np.float64).reshape(-1, 3, 3) - origin, engine)


def _reference_frame(snapshot, gbuf, rsms, faces, origin, timings, messages, should_stop, keep,
                     shadows=False):
    """The brute-force VPL sum over every texel of the same RSMs (core.reference): the VSGLs'
    approximation error is measured against this. With ``shadows`` every pair is ray cast
    (:func:`occluders`: Embree where ``embreex`` is installed, else Blender's BVH tree)."""
    t0 = time.perf_counter()
    n = len(gbuf)
    diffuse, glossy = np.zeros((n, 3)), np.zeros((n, 3))
    occ = occluders(snapshot, origin) if shadows else None
    for rsm in rsms:
        ind = reference.vpl_brute_force(gbuf, rsm, should_stop=should_stop, occluders=occ)
        diffuse += ind.diffuse
        glossy += ind.glossy
    timings["reference"] = time.perf_counter() - t0
    stats = {"vsgls": 0, "vpls": int(sum(int(r.valid.sum()) for r in rsms)), "rsm_faces": len(faces),
             "pixels": int(gbuf.valid.sum()), "triangles": snapshot.n_triangles, "backend": "reference"}
    surface = _surface_passes(gbuf.position, gbuf.normal, gbuf.valid, snapshot, origin)
    res = FrameResult(_passes(diffuse, glossy, surface, snapshot.width, snapshot.height), timings, stats,
                      messages)
    if keep:
        res.rsms, res.gbuffer = rsms, gbuf
    return res


def frame_buffers(snapshot, raster, settings):
    """(origin, camera G-buffer, RSMs) of one frame as core arrays, in the frame's local
    coordinates — what the VSGL stages consume (export operator, tests)."""
    lo, hi = snapshot.bounds()
    origin = 0.5 * (lo + hi)
    geometry = _geometry(snapshot, origin)
    snapshot = emitters.prepare(snapshot, raster, geometry, origin, settings.fit_rsm, settings.emitter_pieces)[0]
    gbuf = None
    if snapshot.camera is not None:
        gbuf = gbuffer_from_image(snapshot, origin, raster_camera(snapshot, raster, origin, geometry,
                                                                  material=True))
    faces = receiver_faces(snapshot, rsm_faces(snapshot, origin, settings.rsm_resolution, settings.fit_rsm))
    rsms = [rsm_from_image(f, raster_face(raster, geometry, f, material=True)) for f in faces]
    return origin, gbuf, rsms


def _kernel_inputs(tex):
    """Raster targets under the names the GLSL kernels bind."""
    return {"pos": tex["position"], "nor": tex["normal"], "albedo": tex["albedo"], "spec": tex["spec"],
            "fres": tex["fresnel"]}


def _visibility_maps(vs, snapshot, origin, extent, settings, should_stop, read):
    """The frame's visibility maps (core/visibility.py) rasterized over :func:`casters`:
    ``(Maps, atlas texture)``; with ``read`` the atlas is also read back into ``Maps.atlas``
    (the numpy backend's lookup)."""
    from .gpu import visibility as gpu_vis
    maps = cvis.build_maps(vs, settings.visibility_resolution, settings.visibility_maps)
    cell = cvis.PROXY_SIGMAS * float(np.median(np.sqrt(np.maximum(vs.variance, 0.0))))
    atlas = gpu_vis.render_maps(casters(snapshot, origin, cell), maps, far=4.0 * max(extent, 1e-6),
                                should_stop=should_stop)
    if read:
        maps.atlas = gpu_vis.download_atlas(atlas)
    return maps, atlas


def casters(snapshot, origin, cell):
    """What the visibility maps draw, per corner and frame-local (``pos``, ``nor`` float32): every
    triangle with its shading normals up to :data:`core.visibility.PROXY_TRIANGLES`; above, each
    instance's mesh as :func:`core.visibility.mesh_proxy` with a cell ``cell`` in world units,
    coarsened by steps of √2 until the whole proxy holds at most PROXY_TRIANGLES triangles (every
    map draws the casters six times: 32 maps of a million-triangle proxy took 4 s on llvmpipe).
    The proxy is made in object space, once per mesh and cell: the object cell is cell / the
    instance's largest axis scale, rounded down to a power of 2^¼ (a fixed rule, so instances of
    one mesh at like scales share one proxy)."""
    if snapshot.n_triangles <= cvis.PROXY_TRIANGLES:
        tri, nor = [np.zeros((0, 3, 3))], [np.zeros((0, 3, 3))]
        for i, inst in enumerate(snapshot.instances):
            mesh = snapshot.meshes[inst.mesh]
            tri.append(snapshot.instance_triangles(i) - origin)
            nor.append(normalize(mesh.nor[mesh.tris].astype(np.float64) @ normal_matrices(inst.matrix[:3, :3]).T))
        return {"pos": np.concatenate(tri).reshape(-1, 3).astype(np.float32),
                "nor": np.concatenate(nor).reshape(-1, 3).astype(np.float32)}
    levels = [int(np.floor(4.0 * np.log2(max(cell / max(_scale(i.matrix), 1e-30), 1e-30))))
              for i in snapshot.instances]
    # the first step from the meshes' areas: a surface of area A crosses ≈ 1.5·A/c² cells of side c
    # (a cube's mean projected area is 1.5 c², Cauchy) and keeps ≈ 2 triangles per cell, never more
    # than it has (measured on the pebble: 1.4–1.5 × 2A/c²); then coarser by √2 until it fits
    areas = [_area(snapshot.meshes[i.mesh]) for i in snapshot.instances]
    sizes = [snapshot.meshes[i.mesh].n_triangles for i in snapshot.instances]
    step = 0
    while step < 64 and sum(min(3.0 * a / 2.0 ** ((q + 2 * step) / 2.0), t)
                            for a, q, t in zip(areas, levels, sizes)) > cvis.PROXY_TRIANGLES:
        step += 1
    while True:
        proxies = [_proxy(snapshot.meshes[i.mesh], q + 2 * step) for i, q in zip(snapshot.instances, levels)]
        total = sum(len(p[1]) for p in proxies)
        if total <= cvis.PROXY_TRIANGLES or step >= 64:
            break
        step += max(1, int(np.ceil(np.log2(total / cvis.PROXY_TRIANGLES))))
    tri = [np.zeros((0, 3, 3))]
    for inst, (verts, faces) in zip(snapshot.instances, proxies):
        tri.append(verts[faces] @ inst.matrix[:3, :3].T + (inst.matrix[:3, 3] - origin))
    tri = np.concatenate(tri)
    nrm = normalize(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]))
    return {"pos": tri.reshape(-1, 3).astype(np.float32), "nor": np.repeat(nrm, 3, 0).astype(np.float32)}


def _scale(matrix):
    return float(np.max(np.linalg.norm(np.asarray(matrix)[:3, :3], axis=0)))


def _area(mesh):
    return mesh.derive("area", lambda: cvis.mesh_area(mesh.co, mesh.tris))


def _proxy(mesh, q):
    """A mesh's caster proxy at the object cell 2^(q/4), made once per mesh and level."""
    return mesh.derive(("proxy", q), lambda: cvis.mesh_proxy(mesh.co, mesh.tris, 2.0 ** (q / 4.0)))


def occlusion_possible(snapshot):
    """core.visibility.occlusion_possible of the scene's triangles (True beyond the triangles it
    tests, without expanding the instances)."""
    if snapshot.n_triangles > cvis.OCCLUSION_TEST_TRIANGLES:
        return True
    return cvis.occlusion_possible(snapshot.triangles())


def _shade_glsl(kernel_in, w, h, vs, settings, should_stop, progress, eye, timings, vis=None):
    """GLSL shading straight from the camera raster textures (``kernel_in``, :func:`_kernel_inputs`;
    VSGL means are frame-local), with tile culling on the GPU when the settings ask for it and the
    visibility ratio from ``vis`` (:func:`_visibility_maps`) applied on the GPU:
    ``((diffuse, glossy) textures or None without VSGLs, TileCulling or None)``."""
    from .gpu import cull as gpu_cull
    from .gpu import shade as gpu_shade
    if len(vs) == 0:
        return None, None
    local = vs.about(np.zeros(3))   # the raster's frame: means about origin 0
    table = gpu_shade.vsgl_table(local, None if vis is None else vis[0])
    floor = shading.variance_floor(local)
    mask = tiles = None
    if settings.cull_tolerance is not None:
        t0 = time.perf_counter()
        mask, tiles = gpu_cull.cull_textures(kernel_in, w, h, table, len(local),
                                             (shading.variance_floor(local, np.float64), floor),
                                             settings.model, settings.cull_tolerance, eye,
                                             settings.rough_cutoff)
        timings["cull"] = time.perf_counter() - t0
        _check(should_stop)
    t0 = time.perf_counter()
    if tiles is not None and not culling.worth_it(tiles):
        mask = None
    out_d, out_g = gpu_shade.shade_textures(kernel_in, w, h, table, len(local), floor, settings.model,
                                            should_stop, progress, eye, settings.rough_cutoff, mask)
    if vis is not None:
        t1 = time.perf_counter()
        from .gpu import visibility as gpu_vis
        ratio, bw, bh = gpu_vis.ratio_textures(kernel_in, w, h, table, len(local), floor, vis[0], vis[1],
                                               settings.visibility_scale, eye, should_stop)
        gpu_vis.apply_ratio(kernel_in, w, h, ratio, bw, bh, settings.visibility_scale, out_d, out_g)
        timings["visibility"] = time.perf_counter() - t1
    timings["shade"] = time.perf_counter() - t0 - timings.get("visibility", 0.0)
    return (out_d, out_g), tiles


def _surface_passes(pos, nrm, valid, snapshot, origin):
    """(Depth, Normal, covered pixel count) of the camera raster; positions are frame-local."""
    n = valid.shape[0]
    depth = np.full((n, 1), 1e10, np.float32)
    normal = np.zeros((n, 3), np.float32)
    cam = snapshot.camera
    eye = (cam["position"] - origin).astype(np.float32)
    depth[valid, 0] = (pos[valid] - eye) @ np.asarray(cam["forward"], np.float32)
    normal[valid] = nrm[valid]
    return depth, normal, int(valid.sum())


class Passes(dict):
    """Pass arrays by name. ``Combined`` and ``VSGL Indirect`` are formed from the diffuse and
    glossy passes on access and not stored, so a 4K frame never holds every pass at once."""

    def __missing__(self, key):
        if key not in ("Combined", "VSGL Indirect") or "VSGL Diffuse" not in self:
            raise KeyError(key)
        total = self["VSGL Diffuse"] + self["VSGL Glossy"]
        if key == "VSGL Indirect":
            return total
        combined = np.ones((total.shape[0], 4), np.float32)
        combined[:, :3] = total
        return combined

    def get(self, key, default=None):
        try:
            return self[key]
        except KeyError:
            return default


def _passes(diffuse, glossy, surface, w, h, extra=None):
    """Pass arrays (w·h, channels), float32, rows bottom-to-top; ``surface`` is
    :func:`_surface_passes` of the camera raster, or None (no camera); ``extra``: the direct
    path's ``VSGL Direct`` and ``Combined`` (stored: they replace the derived Combined)."""
    if surface is None:
        depth, normal = np.full((w * h, 1), 1e10, np.float32), np.zeros((w * h, 3), np.float32)
    else:
        depth, normal, _ = surface
    return Passes({"VSGL Diffuse": np.asarray(diffuse, np.float32), "VSGL Glossy": np.asarray(glossy, np.float32),
                   "Depth": depth, "Normal": normal, **(extra or {})})
