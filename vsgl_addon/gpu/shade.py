"""GLSL shading backend: the indirect term of every receiver model on the GPU (gpu module).

The kernel (``shaders/shade.glsl``) runs one invocation per pixel and loops over the VSGL table,
so memory is O(pixels + VSGLs). Work is dispatched in bands of rows so that ``should_stop`` and
``progress`` are honoured between bands; the result comes back in one read-back.
Must run inside a GPU context (``render()`` with ``bl_use_gpu_context``, or
:func:`.context.call_with_gpu_context`).
"""
from __future__ import annotations

import numpy as np

from ..core.culling import TILE
from ..core.numerics import finite_or_zero, normalize
from ..core.planar import (BANDWIDTH_MIN, BOX_REACH, EDGE_SOFTNESS, ERF_CLIP, FRONT_MIN, NEAR_FULL, NEAR_NONE,
                           PARALLEL_MIN, box_radiance)
from ..core.sg import lambert_emission_constants
from ..core.shading import MODELS, Cancelled, Indirect, planar_boxes, planar_spread, variance_floor
from ..core.visibility import planes_about
from . import textures
from .mask import mask_texture

MODEL_IDS = {name: i for i, name in enumerate(MODELS)}
_SHADERS = {}
#: (pixel × VSGL) pairs per dispatch: small enough for a responsive cancel and no GPU watchdog
BAND_PAIRS = 1 << 24
LOCAL = 8


def _shader(model, view_from_eye=True, cull=False):
    key = (model, bool(view_from_eye), bool(cull))
    if key not in _SHADERS:
        import gpu
        info = gpu.types.GPUShaderCreateInfo()
        names = ["g_pos", "g_nor", "g_albedo", "g_spec", "g_fres", "vsgl_tab"] + ([] if view_from_eye else ["g_view"]) \
            + (["cull_mask"] if cull else [])
        for slot, name in enumerate(names):
            info.sampler(slot, "FLOAT_2D", name)
        info.image(0, "RGBA32F", "FLOAT_2D", "out_diffuse", qualifiers={"WRITE"})
        info.image(1, "RGBA32F", "FLOAT_2D", "out_glossy", qualifiers={"WRITE"})
        info.push_constant("INT", "k_count")
        info.push_constant("INT", "row0")
        info.push_constant("IVEC2", "size")
        info.push_constant("FLOAT", "var_floor")
        info.push_constant("FLOAT", "rough_cutoff")   # GGX α from which the shortcut is taken; 2 = never
        info.push_constant("INT", "tab_w")           # VSGL table layout (textures.pack_table)
        info.push_constant("INT", "tab_h")
        if view_from_eye:
            info.push_constant("VEC4", "eye")        # xyz: camera position, w: 1 = orthographic
            info.push_constant("VEC4", "eye_axis")   # xyz: viewing direction
        if cull:
            for name in ("mask_w", "q_count", "tiles_x"):   # mask layout (cull.py)
                info.push_constant("INT", name)
        info.define("MODEL", str(MODEL_IDS[model]))
        for name, value in (("EDGE_SOFTNESS", EDGE_SOFTNESS), ("PARALLEL_MIN", PARALLEL_MIN),
                            ("BANDWIDTH_MIN", BANDWIDTH_MIN), ("ERF_CLIP", ERF_CLIP), ("BOX_REACH", BOX_REACH),
                            ("FRONT_MIN", FRONT_MIN), ("NEAR_FULL", NEAR_FULL), ("NEAR_NONE", NEAR_NONE)):
            info.define(name, repr(float(value)))        # core/planar's constants
        info.define("CULL", "1" if cull else "0")
        info.define("TILE", str(TILE))
        info.define("LOCAL_SIZE", str(LOCAL))
        info.define("VIEW_FROM_EYE", "1" if view_from_eye else "0")
        info.local_group_size(LOCAL, LOCAL)
        info.compute_source(textures.shader_source("sg_lib.glsl", "fresnel.glsl", "receiver.glsl", "box_diffuse.glsl",
                                                   "shade.glsl"))
        _SHADERS[key] = gpu.shader.create_from_info(info)
    return _SHADERS[key]


def vsgl_table(vsgls, maps=None):
    """The table the kernel reads, rows (μ, σ²), (−ξ_e, η), (J, code), (ρ, ρI/π, η', s), (map, 0,
    box weight, 2I(η)/A), (e₁, a₁), (n̄, a₂) in the :func:`textures.pack_table` layout: ``(texture, width,
    height)``; code = component + 2·(hidden from diffuse receivers) + 4·(hidden from glossy
    receivers) (``VSGLSet.receivers``); row 4 each visibility cluster's map (a table of visibility
    clusters, :class:`core.visibility.Maps`; the ratio's, which also has row 7, each cluster's
    behind plane (n̄, d) about the VSGLs' origin); rows 5–6 and the box weight its planar rectangle
    (core/planar.box_frames; weight 0 without a covariance and for glossy clusters); s the texels'
    deviation along the axis (core/shading.planar_spread; 0 without a covariance)."""
    k = max(len(vsgls), 1)
    tab = np.zeros((7 if maps is None else 8, k, 4), np.float32)
    boxes = planar_boxes(vsgls, np.float64)
    if boxes is not None and len(vsgls):
        normal, e1, _, half, weight = boxes
        tab[4, :, 2] = weight
        tab[4, :, 3] = box_radiance(vsgls.sharpness, half)
        tab[5, :, :3], tab[5, :, 3] = e1, half[:, 0]
        tab[6, :, :3], tab[6, :, 3] = normal, half[:, 1]
        tab[3, :, 3] = planar_spread(vsgls, np.float64)
    if maps is not None and len(vsgls):
        tab[4, :, 0] = maps.index
        # the planes about the maps' origin re-expressed about the VSGLs' (x·n̄ ≥ d)
        tab[7] = planes_about(maps.behind, np.asarray(maps.origin, float) - vsgls.origin)
    if len(vsgls):
        # row 3: a diffuse VSGL's emission constants (core/sg.lambert_emission_constants), once
        # per VSGL instead of a B⁻¹(η) per pair
        tab[3, :, :3] = np.stack(lambert_emission_constants(vsgls.sharpness), -1)
        tab[0, :, :3] = vsgls.mean
        tab[0, :, 3] = vsgls.variance
        tab[1, :, :3] = -vsgls.axis
        tab[1, :, 3] = vsgls.sharpness
        tab[2, :, :3] = vsgls.intensity
        rec = vsgls.receiver_factors
        tab[2, :, 3] = vsgls.component + 2.0 * (rec[:, 0] <= 0) + 4.0 * (rec[:, 1] <= 0)
    return textures.pack_table(list(tab))


def shade_textures(gtex, width, height, table, k, floor, model, should_stop=None, progress=None,
                   eye=None, rough_cutoff=None, cull=None, state=None):
    """Dispatch the kernel over a G-buffer already on the GPU.

    ``table`` is :func:`vsgl_table`; ``cull`` (optional) is a :class:`.mask.Mask` (the tiles'
    keep bits on the GPU). ``gtex`` maps ``pos`` (xyz, w = valid), ``nor``, ``albedo``,
    ``spec`` (rgb, w = GGX α) and optionally ``view`` (unit direction to the eye) to textures of ``width × height``; without
    ``view``, ``eye = (position, axis, orthographic)`` of the camera gives it per pixel, as the
    raster sees it (one full-frame texture less). Returns the (diffuse, glossy) output textures.
    ``state`` (a dict, optional) keeps the outputs and the rows done across calls: a call that
    was cancelled leaves them there, and the next call with the same inputs goes on from them (its
    bands hold textures.SLICE_BAND_PAIRS pairs, so each is a short unit of a sliced frame).
    """
    import gpu
    if model not in MODEL_IDS:
        raise ValueError(f"unknown receiver model {model!r}; expected one of {MODELS}")
    from_eye = "view" not in gtex
    shader = _shader(model, from_eye, cull is not None)
    pairs = BAND_PAIRS if state is None else textures.SLICE_BAND_PAIRS
    state = {} if state is None else state
    if "out" not in state:
        state.update(out=(textures.empty(width, height), textures.empty(width, height)), row=0)
    out_d, out_g = state["out"]
    band = max(LOCAL, (pairs // max(1, width * max(k, 1))) // LOCAL * LOCAL)
    groups_x = -(-width // LOCAL)
    for row0 in range(0, height, band):
        if should_stop is not None and should_stop():
            raise Cancelled()
        if row0 < state["row"]:          # done by an earlier call: still polled, so the polls
            continue                     # come in the same order every call (viewport.Slice)
        rows = min(band, height - row0)
        shader.bind()
        for name, key in (("g_pos", "pos"), ("g_nor", "nor"), ("g_albedo", "albedo"), ("g_spec", "spec"),
                          ("g_fres", "fres")) + (() if from_eye else (("g_view", "view"),)):
            shader.uniform_sampler(name, gtex[key])
        if from_eye:
            shader.uniform_float("eye", (*map(float, eye[0]), 1.0 if eye[2] else 0.0))
            shader.uniform_float("eye_axis", (*map(float, eye[1]), 0.0))
        shader.uniform_sampler("vsgl_tab", table[0])
        if cull is not None:
            shader.uniform_sampler("cull_mask", cull.texture)
            for name, value in (("mask_w", cull.width), ("q_count", cull.words),
                                ("tiles_x", cull.tiles_x)):
                shader.uniform_int(name, int(value))
        shader.uniform_int("tab_w", table[1])
        shader.uniform_int("tab_h", table[2])
        shader.image("out_diffuse", out_d)
        shader.image("out_glossy", out_g)
        if cull is None:
            shader.uniform_int("k_count", int(k))   # the culled kernel reads counts per tile
        shader.uniform_int("row0", int(row0))
        shader.uniform_int("size", (int(width), int(height)))
        shader.uniform_float("var_floor", float(floor))
        shader.uniform_float("rough_cutoff", 2.0 if rough_cutoff is None else float(rough_cutoff))
        gpu.compute.dispatch(shader, groups_x, -(-rows // LOCAL), 1)
        state["row"] = row0 + rows
        if progress is not None:
            progress(min(1.0, (row0 + rows) / height))
    return out_d, out_g


def gbuffer_textures(gbuffer, origin, width):
    """A :class:`core.shading.GBuffer` as the kernels' textures, ``width`` pixels a row:
    positions about ``origin`` (H8; w = valid), unit normals and views, GGX α in ``spec``'s w,
    the coat lobe's factor in ``albedo``'s w and its α in ``nor``'s w, the base lobe's Fresnel
    coefficients in ``fres`` and its IOR in ``pos``'s w (≥ 1 where valid), as gpu/raster.py writes."""
    n = len(gbuffer)
    valid = gbuffer.valid
    fres = np.tile([1.0, 0.0, 0.0, 0.0, 1.0], (n, 1)) if gbuffer.fresnel is None else gbuffer.fresnel
    cols = {
        "pos": [np.where(valid[:, None], gbuffer.position - origin, 0.0), valid * np.maximum(fres[:, 4], 1.0)],
        "fres": [fres[:, :4]],
        "nor": [normalize(gbuffer.normal), np.clip(gbuffer.coat_alpha, 2.0 ** -31, 1.0)],
        "view": [normalize(gbuffer.view), np.zeros(n)],
        "albedo": [gbuffer.albedo, gbuffer.coat],
        "spec": [gbuffer.specular, np.clip(gbuffer.alpha, 2.0 ** -31, 1.0)],
    }
    return {key: textures.upload(*textures.pack(c, n, width)) for key, c in cols.items()}


def shade(gbuffer, vsgls, model="sg2024", should_stop=None, progress=None, width=1024, rough_cutoff=None,
          cull=None, visibility=None):
    """GLSL counterpart of :func:`core.shading.shade` for G-buffer arrays (float32, GGX).

    Positions are uploaded relative to ``vsgls.origin`` like the numpy path (H8). With ``cull``
    (a :class:`core.culling.TileCulling` built for this ``width``) the G-buffer is an image
    ``width`` pixels wide. ``visibility``: :class:`core.visibility.Maps` with its atlas array,
    uploaded as it is (the numpy path's exact input), and the ratio's block ``scale``:
    ``(maps, scale)``; the ratio is applied on the GPU (gpu/visibility.py).
    """
    n = len(gbuffer)
    w = max(1, min(width, n))
    gtex = gbuffer_textures(gbuffer, vsgls.origin, w)
    h = gtex["pos"].height
    k = len(vsgls)
    if k == 0 or not gbuffer.valid.any():
        z = np.zeros((n, 3), np.float32)
        return Indirect(z, z.copy())
    maps = None if visibility is None else visibility[0]
    table = vsgl_table(vsgls, maps)
    out_d, out_g = shade_textures(gtex, w, h, table, k, variance_floor(vsgls), model,
                                  should_stop, progress, rough_cutoff=rough_cutoff,
                                  cull=None if cull is None else mask_texture(cull))
    if maps is not None:
        from . import visibility as gvis
        atlas = gvis.upload_atlas(maps.atlas)
        ratio, bw, bh = gvis.ratio_textures(gtex, w, h, table, k, variance_floor(vsgls), maps, atlas,
                                            visibility[1], frame_origin=vsgls.origin)
        gvis.apply_ratio(gtex, w, h, ratio, bw, bh, visibility[1], out_d, out_g)
    d = textures.download(out_d)[:n, :3]
    g = textures.download(out_g)[:n, :3]
    return Indirect(finite_or_zero(d), finite_or_zero(g))
