"""GLSL direct light, shadow maps and the presented image (the gpu twin of core/direct.py).

:func:`depth_tile` turns a rasterized RSM face into its shadow depth (kept with the face's VSGLs,
reuse.py, so a reused face needs no raster); :func:`atlas` packs a frame's tiles into one texture;
:func:`direct_textures` lights the camera G-buffer (``shaders/direct.glsl``); :func:`composite`
forms the image the viewport draws and F12 writes as Combined (``shaders/composite.glsl``).
Must run inside a GPU context.
"""
from __future__ import annotations

import numpy as np

from ..core.direct import EMPTY, SHADOW_BIAS, SHADOW_OFFSET
from . import textures

LOCAL = 8
#: side of the shadow atlas' rows of tiles
ATLAS_WIDTH = 4096
_SHADERS = {}


def _compile(key, samplers, images, constants, sources, defines=()):
    if key not in _SHADERS:
        import gpu
        info = gpu.types.GPUShaderCreateInfo()
        for slot, name in enumerate(samplers):
            info.sampler(slot, "FLOAT_2D", name)
        for slot, name in enumerate(images):
            info.image(slot, "RGBA32F", "FLOAT_2D", name, qualifiers={"WRITE"})
        for kind, name in constants:
            info.push_constant(kind, name)
        for name, value in (("EMPTY", repr(EMPTY)), ("SHADOW_OFFSET", repr(SHADOW_OFFSET)),
                            ("SHADOW_BIAS", repr(SHADOW_BIAS)), *defines):
            info.define(name, value)
        info.local_group_size(LOCAL, LOCAL)
        info.compute_source(textures.shader_source(*sources))
        _SHADERS[key] = gpu.shader.create_from_info(info)
    return _SHADERS[key]


def _groups(w, h):
    return -(-int(w) // LOCAL), -(-int(h) // LOCAL), 1


def _tile_shader(copy):
    return _compile(("tile", copy), ["src"], ["dst"],
                    [("INT", "res"), ("IVEC2", "offset"), ("VEC4", "eye"), ("VEC4", "axis")],
                    ("shadow_depth.glsl",), (("COPY", "1" if copy else "0"),))


def depth_tile(position, face):
    """The shadow depth (``res × res``, r = distance or sun depth, EMPTY where nothing was seen)
    of one face from its raster's position texture."""
    import gpu
    res = int(face["resolution"])
    out = textures.empty(res, res)
    sh = _tile_shader(False)
    sh.bind()
    sh.uniform_sampler("src", position)
    sh.image("dst", out)
    sh.uniform_int("res", res)
    sh.uniform_int("offset", (0, 0))
    sh.uniform_float("eye", (*map(float, face["eye"]), 1.0 if face["ortho"] else 0.0))
    sh.uniform_float("axis", (*map(float, face["axis"]), 0.0))
    gpu.compute.dispatch(sh, *_groups(res, res))
    return out


def atlas(tiles):
    """``(texture, offsets)``: the tiles side by side in rows of :data:`ATLAS_WIDTH` texels."""
    import gpu
    offsets, x, y, row_h = [], 0, 0, 0
    for t in tiles:
        if x + t.width > ATLAS_WIDTH:
            x, y, row_h = 0, y + row_h, 0
        offsets.append((x, y))
        x += t.width
        row_h = max(row_h, t.height)
    width = max(1, max((o[0] + t.width for o, t in zip(offsets, tiles)), default=1))
    out = textures.upload(np.full((max(1, y + row_h) * width, 4), EMPTY, np.float32), width, max(1, y + row_h))
    sh = _tile_shader(True)
    for t, (ox, oy) in zip(tiles, offsets):
        sh.bind()
        sh.uniform_sampler("src", t)
        sh.image("dst", out)
        sh.uniform_int("res", int(t.width))
        sh.uniform_int("offset", (int(ox), int(oy)))
        gpu.compute.dispatch(sh, *_groups(t.width, t.height))
    return out, offsets


def sample_table(s):
    """The samples table (``shaders/direct.glsl``) of :class:`core.direct.Samples`."""
    k = max(len(s), 1)
    tab = np.zeros((5, k, 4), np.float32)
    if len(s):
        tab[0, :, :3], tab[0, :, 3] = s.position, s.kind
        tab[1, :, :3], tab[1, :, 3] = s.axis, s.area
        tab[2, :, :3], tab[2, :, 3] = s.power, s.components[:, 0]
        tab[3, :, :2], tab[3, :, 2] = s.cone, s.components[:, 1]
        tab[4, :, :2], tab[4, :, 2:] = s.faces, s.shape
    return textures.pack_table(list(tab))


def face_table(faces, offsets):
    """The face table (``shaders/direct.glsl``) of :class:`core.direct.ShadowFaces`."""
    k = max(len(faces), 1)
    tab = np.zeros((7, k, 4), np.float32)
    for j in range(len(faces)):
        tab[0:4, j] = faces.view_proj[j]
        tab[4, j, :3], tab[4, j, 3] = faces.eye[j], float(faces.ortho[j])
        tab[5, j, :3], tab[5, j, 3] = faces.axis[j], faces.texel[j]
        tab[6, j] = (*offsets[j], faces.depth[j].width, float(faces.front_half[j]))
    return textures.pack_table(list(tab))


def world_textures(radiance, coeff):
    """``(environment, SH)`` textures of the world (a 1×1 black one and zeros without)."""
    if radiance is None:
        env, sh = np.zeros((1, 1, 3)), np.zeros((9, 3))
    else:
        env, sh = radiance, coeff
    h, w = env.shape[:2]
    rgba = np.zeros((h * w, 4), np.float32)
    rgba[:, :3] = env.reshape(-1, 3)
    sh4 = np.zeros((9, 4), np.float32)
    sh4[:, :3] = sh
    return textures.upload(rgba, w, h), textures.upload(sh4, 9, 1)


def direct_textures(gtex, width, height, samples, faces, world, eye, lut):
    """(diffuse, glossy) direct-light textures of a camera G-buffer on the GPU (``gtex`` as
    gpu/shade.shade_textures takes it; ``faces``: ShadowFaces whose ``depth`` are tile
    textures; ``world``: :func:`world_textures` output and whether there is a world;
    ``eye`` = (position, axis, orthographic); ``lut``: the Principled tables' texture the raster
    uploaded, gpu/principled.lut_texture)."""
    import gpu
    samplers = ["g_pos", "g_nor", "g_albedo", "g_spec", "g_fres", "samples_tab", "faces_tab", "atlas",
                "world_env", "world_sh", "lut"]
    consts = [("IVEC2", "size"), ("INT", "n_samples"), ("INT", "s_w"), ("INT", "s_h"), ("INT", "f_w"),
              ("INT", "f_h"), ("INT", "has_world"), ("VEC4", "eye"), ("VEC4", "eye_axis")]
    sh = _compile(("direct",), samplers, ["out_diffuse", "out_glossy"], consts,
                  ("sg_lib.glsl", "fresnel.glsl", "principled.glsl", "receiver.glsl", "world.glsl", "direct.glsl"),
                  (("VIEW_FROM_EYE", "1"),))
    s_tab = sample_table(samples)
    at, offsets = atlas(faces.depth)
    f_tab = face_table(faces, offsets)
    out_d, out_g = textures.empty(width, height), textures.empty(width, height)
    (env, sh_tex), has_world = world
    sh.bind()
    for name, key in (("g_pos", "pos"), ("g_nor", "nor"), ("g_albedo", "albedo"), ("g_spec", "spec"),
                      ("g_fres", "fres")):
        sh.uniform_sampler(name, gtex[key])
    for name, tex in (("samples_tab", s_tab[0]), ("faces_tab", f_tab[0]), ("atlas", at), ("world_env", env),
                      ("world_sh", sh_tex), ("lut", lut)):
        sh.uniform_sampler(name, tex)
    sh.image("out_diffuse", out_d)
    sh.image("out_glossy", out_g)
    sh.uniform_int("size", (int(width), int(height)))
    sh.uniform_int("n_samples", len(samples))
    sh.uniform_int("s_w", s_tab[1])
    sh.uniform_int("s_h", s_tab[2])
    sh.uniform_int("f_w", f_tab[1])
    sh.uniform_int("f_h", f_tab[2])
    sh.uniform_int("has_world", 1 if has_world else 0)
    sh.uniform_float("eye", (*map(float, eye[0]), 1.0 if eye[2] else 0.0))
    sh.uniform_float("eye_axis", (*map(float, eye[1]), 0.0))
    gpu.compute.dispatch(sh, *_groups(width, height))
    return out_d, out_g


def composite(gtex, emission, direct, indirect, width, height, world, inv_view_proj, eye, transparent):
    """The RGBA image: direct + indirect (or None) + emission over the world background."""
    import gpu
    from mathutils import Matrix
    samplers = ["g_pos", "g_emit", "direct_d", "direct_g", "ind_d", "ind_g", "world_env"]
    consts = [("MAT4", "inv_view_proj"), ("VEC4", "eye"), ("VEC4", "eye_axis"), ("IVEC4", "size")]
    sh = _compile(("composite",), samplers, ["out_image"], consts, ("sg_lib.glsl", "world.glsl", "composite.glsl"))
    out = textures.empty(width, height)
    (env, _), has_world = world
    sh.bind()
    ind = indirect if indirect is not None else direct
    for name, tex in (("g_pos", gtex["pos"]), ("g_emit", emission), ("direct_d", direct[0]), ("direct_g", direct[1]),
                      ("ind_d", ind[0]), ("ind_g", ind[1]), ("world_env", env)):
        sh.uniform_sampler(name, tex)
    sh.image("out_image", out)
    sh.uniform_float("inv_view_proj", Matrix(np.asarray(inv_view_proj, np.float64).tolist()))
    sh.uniform_float("eye", (*map(float, eye[0]), 1.0 if eye[2] else 0.0))
    sh.uniform_float("eye_axis", (*map(float, eye[1]), 0.0))
    sh.uniform_int("size", (int(width), int(height), (1 if has_world else 0) + (2 if transparent else 0)
                            + (0 if indirect is None else 4), 0))
    gpu.compute.dispatch(sh, *_groups(width, height))
    return out
