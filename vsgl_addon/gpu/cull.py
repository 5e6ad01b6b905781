"""GLSL tile culling: :mod:`core.culling` on the GPU, from the camera raster left there.

Three steps, none reading the G-buffer back:

1. L_ref — the fixed grid of sample pixels (``gather.glsl``) shaded in full by the shading kernel;
   only that small grid comes back, to form the tolerance's budget ε·L_ref;
2. ``tile_stats.glsl`` — one invocation per tile reduces its pixels to the bounds' inputs;
3. ``cull.glsl`` — one invocation per tile bounds every VSGL, picks the threshold bucket and
   writes the keep bits that the shading kernel (``CULL = 1``) walks.
The mask and per-tile error bounds (a few floats per tile) are read back for the render's
statistics. Must run inside a GPU context.
"""
from __future__ import annotations

import numpy as np

from ..core import culling
from ..core.planar import BOX_REACH, NEAR_NONE
from . import textures
from .mask import Mask, mask_texture, mask_words, unpack_mask
from .shade import MODEL_IDS, shade_textures

_SHADERS = {}
GROUP = 64
MAX_GROUPS = 65535
STATS_ROWS = 5


def _stats_shader(view_from_eye):
    key = ("stats", bool(view_from_eye))
    if key not in _SHADERS:
        import gpu
        info = gpu.types.GPUShaderCreateInfo()
        names = ["g_pos", "g_nor", "g_albedo", "g_spec", "g_fres"] + ([] if view_from_eye else ["g_view"])
        for slot, name in enumerate(names):
            info.sampler(slot, "FLOAT_2D", name)
        info.image(0, "RGBA32F", "FLOAT_2D", "stats_out", qualifiers={"WRITE"})
        info.push_constant("IVEC2", "size")
        info.push_constant("INT", "st_w")
        info.push_constant("INT", "st_h")
        if view_from_eye:
            info.push_constant("VEC4", "eye")
            info.push_constant("VEC4", "eye_axis")
        info.define("TILE", str(culling.TILE))
        info.define("VIEW_FROM_EYE", "1" if view_from_eye else "0")
        info.local_group_size(8, 8)
        info.compute_source(textures.shader_source("sg_lib.glsl", "receiver.glsl", "tile_stats.glsl"))
        _SHADERS[key] = gpu.shader.create_from_info(info)
    return _SHADERS[key]


def _cull_shader(model):
    key = ("cull", model)
    if key not in _SHADERS:
        import gpu
        info = gpu.types.GPUShaderCreateInfo()
        for slot, name in enumerate(("stats_tab", "vsgl_tab")):
            info.sampler(slot, "FLOAT_2D", name)
        info.image(0, "RGBA32F", "FLOAT_2D", "mask_out", qualifiers={"WRITE"})
        info.image(1, "RGBA32F", "FLOAT_2D", "err_out", qualifiers={"WRITE"})
        for name in ("tile0", "n_tiles", "k_count", "tab_w", "tab_h", "st_w", "st_h", "q_count",
                     "mask_w", "err_w"):
            info.push_constant("INT", name)
        for name in ("floor_lo", "floor_hi", "budget", "rough_cutoff"):
            info.push_constant("FLOAT", name)
        info.define("MODEL", str(MODEL_IDS[model]))
        fd, fg = culling.LOBE_FACTORS[model]
        for name, value in (("ANGLE_SLACK", culling.ANGLE_SLACK), ("FD", fd), ("FG", fg),
                            ("BOX_REACH", BOX_REACH), ("NEAR_NONE", NEAR_NONE)):
            info.define(name, repr(float(value)))
        info.define("BUCKET_SHIFT", str(culling.BUCKET_SHIFT))
        info.local_group_size(GROUP, 1)
        info.compute_source(textures.shader_source("sg_lib.glsl", "cull.glsl"))
        _SHADERS[key] = gpu.shader.create_from_info(info)
    return _SHADERS[key]


def _gather_shader():
    if "gather" not in _SHADERS:
        import gpu
        info = gpu.types.GPUShaderCreateInfo()
        info.sampler(0, "FLOAT_2D", "src")
        info.image(0, "RGBA32F", "FLOAT_2D", "dst", qualifiers={"WRITE"})
        info.push_constant("IVEC2", "size")
        info.push_constant("IVEC2", "grid")
        info.local_group_size(8, 8)
        info.compute_source(textures.shader_source("gather.glsl"))
        _SHADERS["gather"] = gpu.shader.create_from_info(info)
    return _SHADERS["gather"]


def _eye_uniforms(shader, eye):
    shader.uniform_float("eye", (*map(float, eye[0]), 1.0 if eye[2] else 0.0))
    shader.uniform_float("eye_axis", (*map(float, eye[1]), 0.0))


def reference_level(gtex, width, height, table, k, floor, model, eye=None, rough_cutoff=None):
    """L_ref from the sample grid, shaded by the GLSL kernel (core.culling.reference_level)."""
    import gpu
    gx, gy = culling.reference_grid(width, height)
    shader = _gather_shader()
    sub = {}
    for key, tex in gtex.items():
        sub[key] = textures.empty(gx, gy)
        shader.bind()
        shader.uniform_sampler("src", tex)
        shader.image("dst", sub[key])
        shader.uniform_int("size", (int(width), int(height)))
        shader.uniform_int("grid", (gx, gy))
        gpu.compute.dispatch(shader, -(-gx // 8), -(-gy // 8), 1)
    # through the culled kernel with every bit set: the variant a culled frame shades with
    tiles = (-(-gx // culling.TILE)) * (-(-gy // culling.TILE))
    keep_all = culling.TileCulling(np.ones((tiles, k), bool), np.zeros(tiles, np.int64), 0.0, 0.0,
                                   gx, gy, np.zeros(tiles))
    out_d, out_g = shade_textures(sub, gx, gy, table, k, floor, model, eye=eye, rough_cutoff=rough_cutoff,
                                  cull=mask_texture(keep_all))
    total = textures.download(out_d)[:, :3] + textures.download(out_g)[:, :3]
    return culling.reference_from_samples(total, textures.download(sub["pos"])[:, 3] > 0.5)


def tile_stats(gtex, width, height, eye=None):
    """The stats table texture (tile_stats.glsl rows) and its layout ``(texture, w, h)``."""
    import gpu
    from_eye = "view" not in gtex
    tx, ty = -(-width // culling.TILE), -(-height // culling.TILE)
    st_w, st_h = textures.table_layout(tx * ty)
    out = textures.empty(st_w, STATS_ROWS * st_h)
    shader = _stats_shader(from_eye)
    shader.bind()
    for name, key in (("g_pos", "pos"), ("g_nor", "nor"), ("g_albedo", "albedo"), ("g_spec", "spec"),
                      ("g_fres", "fres")) + (() if from_eye else (("g_view", "view"),)):
        shader.uniform_sampler(name, gtex[key])
    if from_eye:
        _eye_uniforms(shader, eye)
    shader.image("stats_out", out)
    shader.uniform_int("size", (int(width), int(height)))
    shader.uniform_int("st_w", st_w)
    shader.uniform_int("st_h", st_h)
    gpu.compute.dispatch(shader, -(-tx // 8), -(-ty // 8), 1)
    return out, st_w, st_h


def cull_textures(gtex, width, height, table, k, floors, model, tolerance, eye=None,
                  rough_cutoff=None):
    """Cull on the GPU: ``(Mask, TileCulling)``. ``floors`` = (float64 floor, float32 floor) of
    :func:`core.shading.variance_floor`; ``table`` is :func:`.shade.vsgl_table` of the VSGLs in
    the G-buffer's frame."""
    import gpu
    ref = reference_level(gtex, width, height, table, k, floors[1], model, eye, rough_cutoff)
    budget = max(float(tolerance), 0.0) * ref
    stats, st_w, st_h = tile_stats(gtex, width, height, eye)
    tx, ty = -(-width // culling.TILE), -(-height // culling.TILE)
    n = tx * ty
    q = mask_words(k)
    mw, mh = textures.table_layout(n * q)
    ew, eh = textures.table_layout(n)
    mask = textures.empty(mw, mh)
    err = textures.empty(ew, eh)
    shader = _cull_shader(model)
    per_dispatch = MAX_GROUPS * GROUP
    for tile0 in range(0, n, per_dispatch):
        shader.bind()
        shader.uniform_sampler("stats_tab", stats)
        shader.uniform_sampler("vsgl_tab", table[0])
        shader.image("mask_out", mask)
        shader.image("err_out", err)
        for name, value in (("tile0", tile0), ("n_tiles", n), ("k_count", k), ("tab_w", table[1]), ("tab_h", table[2]),
                            ("st_w", st_w), ("st_h", st_h), ("q_count", q), ("mask_w", mw),
                            ("err_w", ew)):
            shader.uniform_int(name, int(value))
        for name, value in (("floor_lo", floors[0]), ("floor_hi", floors[1]), ("budget", budget)):
            shader.uniform_float(name, float(value))
        if model != "asg-asg":   # its glossy bound has no direction factor to switch off
            shader.uniform_float("rough_cutoff", 2.0 if rough_cutoff is None else float(rough_cutoff))
        gpu.compute.dispatch(shader, -(-min(per_dispatch, n - tile0) // GROUP), 1, 1)
    pixels = np.rint(textures.unpack_table(stats, n, STATS_ROWS)[3, :, 3]).astype(np.int64)
    keep = unpack_mask(textures.download(mask), n, k)
    bound = textures.download(err)[:n, 0].astype(np.float64)
    tc = culling.TileCulling(keep, pixels, ref, float(tolerance), int(width), int(height), bound)
    return Mask(mask, mw, mh, q, tx), tc
