"""GLSL VSGL generation: per-texel VPLs and power-weighted cluster moments on the GPU.

Two kernels (``shaders/vpl.glsl``, ``shaders/moments.glsl``) read the RSM textures the raster
stage left on the GPU. Clusters are texel rectangles (:func:`core.vsgl.cluster_partitions`); for
``importance`` the k-d split needs the per-texel power, position and normal (its priority weighs a
cluster's tilt, and a cluster straddling a jump in depth is cut between its layers), so only those
are read back, split on the CPU and the rectangles sent back up with a texture of the texels'
cluster labels: two clusters cut along a normal share a rectangle, and each counts its own texels.
The small VSGL table (K × 16 floats) is read back to drop zero-power clusters and to report
statistics.
"""
from __future__ import annotations

import numpy as np

from ..core.numerics import normalize
from ..core.vsgl import (DIFFUSE, GLOSSY, VSGLSet, cluster_partitions, empty_set, local_frame,
                         variance_floor)
from . import textures

_SHADERS = {}
LOCAL = 8
GROUP = 256
MAX_GROUPS = 65535
#: rows of the moments kernel's output table (shaders/moments.glsl)
MOMENT_ROWS = 8


def _vpl_shader(from_texture):
    key = ("vpl", bool(from_texture))
    if key not in _SHADERS:
        import gpu
        info = gpu.types.GPUShaderCreateInfo()
        names = ["r_pos", "r_nor", "r_albedo", "r_spec"] + (["r_flux", "r_tolight"] if from_texture else [])
        for slot, name in enumerate(names):
            info.sampler(slot, "FLOAT_2D", name)
        for slot, name in enumerate(("vpl_d", "vpl_s", "vpl_lobe")):
            info.image(slot, "RGBA32F", "FLOAT_2D", name, qualifiers={"WRITE"})
        info.push_constant("IVEC2", "size")
        info.push_constant("VEC3", "light_pos")
        info.push_constant("VEC3", "face_axis")
        info.push_constant("VEC3", "light_rgb")
        info.push_constant("VEC4", "light_params")
        info.push_constant("VEC4", "emit_axis")
        info.push_constant("VEC4", "emit_right")
        info.push_constant("VEC3", "emit_centre")
        info.define("FLUX_FROM_TEXTURE", "1" if from_texture else "0")
        info.local_group_size(LOCAL, LOCAL)
        info.compute_source(textures.shader_source("sg_lib.glsl", "vpl.glsl"))
        _SHADERS[key] = gpu.shader.create_from_info(info)
    return _SHADERS[key]


def _moments_shader():
    if "moments" not in _SHADERS:
        import gpu
        info = gpu.types.GPUShaderCreateInfo()
        for slot, name in enumerate(("r_pos", "r_nor", "vpl_d", "vpl_s", "vpl_lobe", "clusters", "labels")):
            info.sampler(slot, "FLOAT_2D", name)
        info.image(0, "RGBA32F", "FLOAT_2D", "vsgl_out", qualifiers={"WRITE"})
        info.push_constant("INT", "cluster0")
        info.push_constant("INT", "tab_w")
        info.push_constant("INT", "tab_h")
        info.local_group_size(GROUP, 1)
        info.compute_source(textures.shader_source("sg_lib.glsl", "moments.glsl"))
        _SHADERS["moments"] = gpu.shader.create_from_info(info)
    return _SHADERS["moments"]


def light_uniforms(kind, light_position, face_axis, light_rgb, plane=0.0, spot=None, emitter=None,
                   shape=(0.0, False), hole=None):
    """Push constants of the VPL kernel for one RSM face (same units as core.lights).

    ``kind`` is ``point``, ``spot``, ``sun`` or ``area``; ``plane = 2 tan(φ/2)/N``; ``light_rgb`` is
    the radiant intensity (W/sr), for the sun the flux per texel (W), for an area piece L·A
    (core.lights.area_texel_flux); ``spot = (size, blend)``; ``emitter = (normal, spread)`` of an
    area piece, whose spread goes in as (tan(s/2), k) — tan(s/2) < 0 for no spread — with its X
    axis and the half sides of its rectangle (``emitter = (normal, spread, right, (hu, hv))``:
    ``emit_axis = (normal, hv)``, ``emit_right = (right, hu)``, core.lights.near_field_flux) and
    whether it occludes and the rectangle's centre (``emitter[4:6]``; ``light_position`` is the
    RSM's eye). ``shape = (radius, soft)`` of a point or spot light goes in as
    ``emit_right = (radius, soft, 0, 0)`` (core.lights.local_light_texel_flux). ``hole``: a sun's
    texel rectangle (x0, y0, x1, y1) whose share of each texel it drops (core.lights.hole_weight),
    in ``emit_right``, which a sun does not use otherwise.
    """
    cos_half, width, code = 1.0, 1.0, {"point": 0.0, "spot": 1.0, "sun": 2.0, "area": 3.0}[kind]
    normal, right, centre = (0.0, 0.0, 1.0, 0.0), (1.0, 0.0, 0.0, 0.0), (0.0, 0.0, 0.0)
    if kind in ("point", "spot"):
        right = (float(shape[0]), float(bool(shape[1])), 0.0, 0.0)
    if spot is not None:
        cos_half = float(np.cos(0.5 * spot[0]))
        width = max((1.0 - cos_half) * spot[1], 1e-8)
    if emitter is not None:
        from ..core.lights import spread_normalization
        half = emitter[3]
        normal = (*map(float, emitter[0]), float(half[1]))
        right = (*map(float, emitter[2]), float(half[0]))
        centre = tuple(map(float, emitter[5]))
        # no spread: z says whether the (opaque, emissive) emitter occludes its bounce
        cos_half, width = spread_normalization(emitter[1]) or (-1.0, 1.0 if emitter[4] else 0.0)
    if hole is not None:
        right = tuple(map(float, hole))
    return {"light_pos": tuple(map(float, light_position)), "face_axis": tuple(map(float, face_axis)),
            "light_rgb": tuple(map(float, light_rgb)), "light_params": (float(plane), cos_half, width, code),
            "emit_axis": normal, "emit_right": right, "emit_centre": centre}


def _vpl(rtex, shape, uniforms):
    import gpu
    h, w = shape
    shader = _vpl_shader("flux" in rtex)
    out = {name: textures.empty(w, h) for name in ("vpl_d", "vpl_s", "vpl_lobe")}
    shader.bind()
    for name, key in (("r_pos", "pos"), ("r_nor", "nor"), ("r_albedo", "albedo"), ("r_spec", "spec")):
        shader.uniform_sampler(name, rtex[key])
    if "flux" in rtex:
        shader.uniform_sampler("r_flux", rtex["flux"])
        shader.uniform_sampler("r_tolight", rtex["to_light"])
        uniforms = {}  # the light's push constants are compiled out
    for name, tex in out.items():
        shader.image(name, tex)
    shader.uniform_int("size", (int(w), int(h)))
    for name, value in uniforms.items():
        shader.uniform_float(name, value)
    gpu.compute.dispatch(shader, -(-w // LOCAL), -(-h // LOCAL), 1)
    return out


def generate_textures(rtex, shape, uniforms, clustering, level=None, count=None, extent=0.0):
    """VSGLs of one RSM face whose textures (``pos`` xyz + valid, ``nor``, ``albedo``, ``spec``
    rgb + GGX α, optionally ``flux``/``to_light``) are on the GPU. Means are in the textures' frame
    (origin 0)."""
    return generate_levels(rtex, shape, uniforms, clustering, level, (count,), extent)[0]


def generate_levels(rtex, shape, uniforms, clustering, level=None, counts=(None,), extent=0.0):
    """:func:`generate_textures` at each of ``counts`` (ascending), the clusters of each inside
    those of the one before (core.vsgl.generate_levels): one VPL pass and one k-d split, a moments
    pass per count."""
    vpl = _vpl(rtex, shape, uniforms)
    comps = [DIFFUSE, GLOSSY]
    if clustering == "importance":
        weights = {DIFFUSE: textures.download(vpl["vpl_d"])[:, 3].astype(np.float64),
                   GLOSSY: textures.download(vpl["vpl_s"])[:, 3].astype(np.float64)}
        comps = [c for c in comps if weights[c].sum() > 0]
        pos = textures.download(rtex["pos"])[:, :3] if comps else None
        nor = textures.download(rtex["nor"])[:, :3] if comps else None
        per = [max(1, int(c) // max(1, len(comps))) for c in counts]
        by_comp = [cluster_partitions(shape, clustering, counts=per, weight=weights[c], positions=pos, normals=nor)
                   for c in comps]
    else:
        by_comp = [cluster_partitions(shape, clustering, level=level, counts=counts) for _ in comps]
    if not comps:
        return [empty_set() for _ in counts]
    return [_moments(rtex, vpl, shape, [p[i] for p in by_comp], comps, extent) for i in range(len(counts))]


def _moments(rtex, vpl, shape, parts, comps, extent):
    """The VSGL set of one partition: ``parts`` per component ``(rects, labels)``."""
    import gpu
    h, w = shape
    rect_sets = [r for r, _ in parts]
    rects = np.concatenate(rect_sets).astype(np.float32)
    comp = np.concatenate([np.full(len(r), c, np.float32) for r, c in zip(rect_sets, comps)])
    n = rects.shape[0]
    comp_row = np.zeros((n, 4), np.float32)
    comp_row[:, 0] = comp
    # a cluster whose texels are not its whole rectangle counts those labelled with its id (its
    # index within its component; −1: every texel of the rectangle). Only a component whose
    # rectangles overlap (a cut along a normal leaves both halves its rectangle, and their later
    # cuts keep the overlap: their areas sum to more than the map's) needs its labels, and a face
    # none of whose components does uploads a 1×1 stand-in instead of a label per texel
    comp_row[:, 1] = -1.0
    label_rgba = None
    first = 0
    for (r, lab), c in zip(parts, comps):
        if lab is not None and int(((r[:, 1] - r[:, 0]) * (r[:, 3] - r[:, 2])).sum()) > h * w:
            comp_row[first:first + len(r), 1] = np.arange(len(r), dtype=np.float32)
            if label_rgba is None:
                label_rgba = np.full((h * w, 4), -1.0, np.float32)
            label_rgba[:, c] = lab
        first += len(r)
    label_tex = (textures.upload(np.full((1, 4), -1.0, np.float32), 1, 1) if label_rgba is None
                 else textures.upload(label_rgba, w, h))
    clusters, tab_w, tab_h = textures.pack_table([rects, comp_row])
    out = textures.empty(tab_w, MOMENT_ROWS * tab_h)
    shader = _moments_shader()
    for c0 in range(0, n, MAX_GROUPS):
        shader.bind()
        for name, tex in (("r_pos", rtex["pos"]), ("r_nor", rtex["nor"]), ("vpl_d", vpl["vpl_d"]),
                          ("vpl_s", vpl["vpl_s"]), ("vpl_lobe", vpl["vpl_lobe"]), ("clusters", clusters), ("labels", label_tex)):
            shader.uniform_sampler(name, tex)
        shader.image("vsgl_out", out)
        shader.uniform_int("cluster0", int(c0))
        shader.uniform_int("tab_w", tab_w)
        shader.uniform_int("tab_h", tab_h)
        gpu.compute.dispatch(shader, min(MAX_GROUPS, n - c0), 1, 1)
    return _table_to_set(textures.unpack_table(out, n, MOMENT_ROWS), extent)


def _table_to_set(tab, extent):
    keep = tab[3, :, 3] > 0
    t = tab[:, keep].astype(np.float64)
    return VSGLSet(np.zeros(3), t[0, :, :3], t[0, :, 3], -t[1, :, :3], t[1, :, 3], t[3, :, :3],
                   t[2, :, 3].round().astype(np.int8), t[7, :, 3].round().astype(np.int64), variance_floor(extent),
                   lift=t[4, :, 0], normal=t[4, :, 1:4],
                   covariance=np.concatenate([t[5, :, :3], t[6, :, :3]], -1), grid=t[7, :, :3])


def generate(rsm, clustering="two", level=None, count=None, origin=None, extent=None):
    """GLSL counterpart of :func:`core.vsgl.generate` for an RSM given as arrays (GGX, Banerjee)."""
    valid = rsm.valid
    origin, rel, extent = local_frame(rsm, origin, extent)
    h, w = rsm.shape
    n = rsm.n_texels
    z = np.zeros(n)
    cols = {"pos": [rel, valid], "nor": [normalize(rsm.normal), z], "albedo": [rsm.albedo, z],
            "spec": [rsm.specular, np.clip(rsm.alpha, 2.0 ** -31, 1.0)],
            "flux": [np.where(valid[:, None], rsm.flux, 0.0), z], "to_light": [rsm.to_light, z]}
    rtex = {k: textures.upload(textures.pack(c, n, w)[0], w, h) for k, c in cols.items()}
    vs = generate_textures(rtex, rsm.shape, None, clustering, level, count, extent)
    vs.origin = origin
    vs.stats = {"clustering": clustering, "texels": int(valid.sum()), "vsgls": len(vs), "backend": "glsl"}
    return vs
