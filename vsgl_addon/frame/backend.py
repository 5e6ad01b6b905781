"""The two implementations of the frame's backend stages, chosen once per frame (:func:`backend_for`):
NumPy (the reference: core arrays read back from the raster) and GLSL (the product's speed: the
raster's textures stay on the GPU). Both take the same raster, clusters and σ² floor.

Each implements, on a :class:`run.Frame`:

* ``camera(frame)``: the camera G-buffer from the raster; returns the Depth/Normal surface passes;
* ``generate(frame, face, image, rsm, counts, extent)``: one RSM face's VSGLs at each of ``counts``
  (core.vsgl.generate_levels: the shading clusters, then the visibility clusters inside them);
* ``shade(frame, vsgls, vis)``: the indirect term, the visibility ratio of ``vis``'s clusters
  (frame/visibility.Visibility) applied; ``(indirect, tiles)``;
* ``direct(frame, indirect, inputs)``: the VSGL direct path's ``VSGL Direct`` and ``Combined``
  (frame/direct.py's inputs); ``(passes, image)``, the image on the GPU (GLSL) or None;
* ``indirect_passes(frame, indirect)``: the indirect term as :class:`core.shading.Indirect` arrays.
"""
from __future__ import annotations

import dataclasses
import time

import numpy as np

from ..core import culling, shading, vsgl
from ..core import direct as core_direct
from ..core import visibility as cvis
from ..gpu import cull as gpu_cull
from ..gpu import direct as gpu_direct
from ..gpu import generate as gpu_generate
from ..gpu import shade as gpu_shade
from ..gpu import visibility as gpu_vis
from ..gpu.textures import download
from .buffers import gbuffer_from_image, kernel_inputs
from .drawlist import camera_view_proj
from .lights import kind_of
from .output import surface_passes


def backend_for(settings, reference=False):
    """The frame's backend: GLSL where the settings ask for it (the brute-force oracle is NumPy's)."""
    return GLSL() if settings.backend == "glsl" and not reference else NumPy()


def check(should_stop):
    """Cancel point between stages, RSM faces and shading chunks (``test_break`` in the engine)."""
    if should_stop is not None and should_stop():
        raise shading.Cancelled()


def read_camera(frame):
    """The camera raster read back as the core G-buffer (``frame.gbuf``); its surface passes."""
    frame.gbuf = g = gbuffer_from_image(frame.snapshot, frame.origin, frame.cam_img)
    return surface_passes(g.position, g.normal, g.valid, frame.snapshot, frame.origin)


class NumPy:
    name = "numpy"

    def camera(self, frame):
        return read_camera(frame)

    def generate(self, frame, face, image, rsm, counts, extent):
        s = frame.settings
        return vsgl.generate_levels(rsm, s.clustering, level=s.level, counts=counts, extent=extent)

    def shade(self, frame, vs, vis):
        s, gbuf, timings = frame.settings, frame.gbuf, frame.timings
        w, h = frame.snapshot.width, frame.snapshot.height
        tiles = None
        if s.cull_tolerance is not None and len(vs):
            t0 = time.perf_counter()
            tiles = culling.cull(gbuf, w, h, vs, shading.variance_floor(vs, np.float64), s.model,
                                 s.cull_tolerance, shading.shade, rough_cutoff=s.rough_cutoff)
            timings["cull"] = time.perf_counter() - t0
            check(frame.should_stop)
        used = tiles is not None and culling.worth_it(tiles)
        t0 = time.perf_counter()
        dtype = np.float64 if s.precision == "float64" else np.float32
        ind = shading.shade(gbuf, vs, s.model, dtype=dtype, chunk_pairs=s.chunk_pairs,
                            should_stop=frame.should_stop, progress=frame.progress, rough_cutoff=s.rough_cutoff,
                            cull=tiles if used else None)
        timings["shade"] = time.perf_counter() - t0
        if vis is not None:
            t0 = time.perf_counter()
            full = cvis.frame_ratio(gbuf, vis.vsgls, vis.maps, shading.variance_floor(vis.vsgls, np.float64), w, h,
                                    s.visibility_scale)
            ind.diffuse = (ind.diffuse * full[:, 0:1]).astype(ind.diffuse.dtype)
            ind.glossy = (ind.glossy * full[:, 1:2]).astype(ind.glossy.dtype)
            timings["visibility"] = time.perf_counter() - t0
        return ind, tiles

    def direct(self, frame, ind, inputs):
        """``VSGL Direct`` and ``Combined`` (core/direct.py; gpu/shaders/composite.glsl's twin)."""
        light_samples, shadow, world = inputs
        gbuf, snapshot, origin = frame.gbuf, frame.snapshot, frame.origin
        arrays = dataclasses.replace(shadow, depth=[download(t)[:, 0].reshape(t.height, t.width)
                                                    for t in shadow.depth])
        dd, dg = core_direct.direct(gbuf, light_samples, arrays)
        if world is not None:
            ad, ag = core_direct.ambient(gbuf, world[0], world[1]["sh"])
            dd, dg = dd + ad, dg + ag
        lit = dd + dg
        covered = gbuf.valid
        combined = np.zeros((len(gbuf), 4))
        combined[:, :3] = np.where(covered[:, None], lit + ind.diffuse + ind.glossy + frame.cam_img["emission"][:, :3],
                                   0.0)
        if world is not None and not frame.settings.transparent and not covered.all():
            cam = snapshot.camera
            dirs = core_direct.view_directions(np.linalg.inv(camera_view_proj(snapshot, origin)),
                                               cam["position"] - origin, cam["forward"], cam["ortho"],
                                               snapshot.width, snapshot.height)
            combined[~covered, :3] = core_direct.equirect_lookup(world[0], dirs[~covered])
        combined[:, 3] = covered if frame.settings.transparent else 1.0
        passes = {"VSGL Direct": lit.astype(np.float32), "Combined": np.nan_to_num(combined).astype(np.float32)}
        return passes, None

    def indirect_passes(self, frame, ind):
        return ind


class GLSL:
    name = "glsl"

    def camera(self, frame):
        """The G-buffer stays on the GPU; only what the Depth and Normal passes need is read back,
        and turned into those passes at once (4K: every full-frame array is 130 MB). With the
        intermediates kept (tests, export) the core G-buffer is read as well."""
        if frame.read:
            return read_camera(frame)
        if frame.present:
            return None
        tex = frame.cam_img["textures"]
        pos = frame.cam_img["position"] = download(tex["position"])     # the suns' views fit to it too
        valid = pos[:, 3] > 0.5
        nrm = download(tex["normal"])
        return surface_passes(pos[:, :3], nrm[:, :3], valid, frame.snapshot, frame.origin)

    def generate(self, frame, face, image, rsm, counts, extent):
        s = frame.settings
        args, kw = kind_of(face["light"]).flux_terms(face)
        return gpu_generate.generate_levels(kernel_inputs(image["textures"]), (face["resolution"],) * 2,
                                            gpu_generate.light_uniforms(*args, **kw), s.clustering, s.level,
                                            counts, extent)

    def shade(self, frame, vs, vis):
        """Shading straight from the camera raster's textures (VSGL means are frame-local), with
        tile culling on the GPU when the settings ask for it and the visibility ratio from ``vis``
        (frame/visibility.py) applied on the GPU: ``((diffuse, glossy) textures or None without
        VSGLs, TileCulling or None)``."""
        s, timings, should_stop = frame.settings, frame.timings, frame.should_stop
        w, h, eye = frame.snapshot.width, frame.snapshot.height, frame.eye
        frame.kernel_in = kernel_in = kernel_inputs(frame.cam_img["textures"])
        if len(vs) == 0:
            return None, None
        local = vs.about(np.zeros(3))   # the raster's frame: means about origin 0
        table = gpu_shade.vsgl_table(local)
        floor = shading.variance_floor(local)
        # a sliced frame (the viewport) keeps its culling, finished bands and whether the ratio is applied
        state = None if frame.partial is None else frame.partial.setdefault("shade", {})
        mask = tiles = None
        if s.cull_tolerance is not None:
            if state is not None and "cull" in state:
                mask, tiles = state["cull"]
            else:
                t0 = time.perf_counter()
                mask, tiles = gpu_cull.cull_textures(kernel_in, w, h, table, len(local),
                                                     (shading.variance_floor(local, np.float64), floor),
                                                     s.model, s.cull_tolerance, eye, s.rough_cutoff)
                timings["cull"] = time.perf_counter() - t0
                if state is not None:
                    state["cull"] = (mask, tiles)
            check(should_stop)
        t0 = time.perf_counter()
        if tiles is not None and not culling.worth_it(tiles):
            mask = None
        out_d, out_g = gpu_shade.shade_textures(kernel_in, w, h, table, len(local), floor, s.model,
                                                should_stop, frame.progress, eye, s.rough_cutoff, mask, state)
        if vis is not None and not (state or {}).get("ratio"):
            t1 = time.perf_counter()
            occ = vis.vsgls.about(np.zeros(3))
            ratio, bw, bh = gpu_vis.ratio_textures(kernel_in, w, h, gpu_shade.vsgl_table(occ, vis.maps), len(occ),
                                                   shading.variance_floor(occ), vis.maps, vis.atlas,
                                                   s.visibility_scale, eye, should_stop,
                                                   state=None if state is None else state.setdefault("ratio bands", {}))
            gpu_vis.apply_ratio(kernel_in, w, h, ratio, bw, bh, s.visibility_scale, out_d, out_g)
            if state is not None:
                state["ratio"] = True
            timings["visibility"] = time.perf_counter() - t1
        timings["shade"] = time.perf_counter() - t0 - timings.get("visibility", 0.0)
        return (out_d, out_g), tiles

    def direct(self, frame, out, inputs):
        light_samples, shadow, world = inputs
        snapshot, w, h = frame.snapshot, frame.snapshot.width, frame.snapshot.height
        world_tex = world_textures(world)
        lit = gpu_direct.direct_textures(frame.kernel_in, w, h, light_samples, shadow, world_tex, frame.eye,
                                         frame.geometry["gpu_images"]["__lut__"])
        image = gpu_direct.composite(frame.kernel_in, frame.cam_img["textures"]["emission"], lit, out, w, h,
                                     world_tex, np.linalg.inv(camera_view_proj(snapshot, frame.origin)), frame.eye,
                                     frame.settings.transparent)
        if frame.present:
            return {}, image
        d = download(lit[0])[:, :3] + download(lit[1])[:, :3]
        return {"VSGL Direct": np.ascontiguousarray(d), "Combined": download(image)}, image

    def indirect_passes(self, frame, out):
        """The indirect textures read back, the G-buffer textures freed first (GPU memory)."""
        frame.kernel_in.clear()
        frame.cam_img["textures"].clear()
        w, h = frame.snapshot.width, frame.snapshot.height
        if out is None:
            return shading.Indirect(np.zeros((w * h, 3), np.float32), np.zeros((w * h, 3), np.float32))
        diffuse = np.ascontiguousarray(download(out[0])[:, :3])
        glossy = np.ascontiguousarray(download(out[1])[:, :3])
        return shading.Indirect(diffuse, glossy)


def world_textures(world):
    """The world's GPU textures (gpu/direct.world_textures) with whether there is a world, made
    once per world map and kept with its coefficients (frame/direct.world_light)."""
    if world is None:
        return gpu_direct.world_textures(None, None), False
    radiance, entry = world
    if "textures" not in entry:
        entry["textures"] = gpu_direct.world_textures(radiance, entry["sh"])
    return entry["textures"], True
