"""The visibility maps on the GPU: every cube face of every map in one instanced draw into an
R32F atlas of depths along each face's axis (core/visibility.py has the design and the numpy lookup), and the
map table the shading kernel reads.

Instance ``i`` draws face ``i mod 6`` of map ``i div 6``: the vertex shader projects the scene
onto that face (a 90° perspective about the map's centre) and into the face's tile of the atlas;
four clip distances keep each face inside its tile (visibility.md §8 row 5: none spill).
"""
from __future__ import annotations

import numpy as np

from ..core import visibility as cvis
from ..core.shading import Cancelled
from . import textures

_SHADERS = {}
#: instances per draw call: bounds one call's work, so a cancel is seen between calls
INSTANCES_PER_DRAW = 96

_VERT = """
void main()
{
  int tile = gl_InstanceID + inst0;
  int m = tile / 6;
  int f = tile - 6 * m;
  vec4 c = texelFetch(map_tab, ivec2(m % tab_w, m / tab_w), 0);
  vec4 ax = texelFetch(map_tab, ivec2(m % tab_w, m / tab_w + tab_h), 0);
  vec3 p = pos - c.xyz;
  int a = f / 2;
  float sgn = (f - 2 * a) == 1 ? -1.0 : 1.0;
  /* face frames as core/visibility._U, _V */
  vec3 U = a == 0 ? vec3(0.0, 1.0, 0.0) : (a == 1 ? vec3(0.0, 0.0, 1.0) : vec3(1.0, 0.0, 0.0));
  vec3 V = a == 0 ? vec3(0.0, 0.0, 1.0) : (a == 1 ? vec3(1.0, 0.0, 0.0) : vec3(0.0, 1.0, 0.0));
  float wq = sgn * p[a];
  float xq = dot(p, U);
  float yq = dot(p, V);
  gl_ClipDistance[0] = wq - xq;
  gl_ClipDistance[1] = wq + xq;
  gl_ClipDistance[2] = wq - yq;
  gl_ClipDistance[3] = wq + yq;
  /* map m's faces side by side from its origin (core/visibility.atlas_layout) */
  int tx = (m % tiles.x) * 6 + f;
  int ty = m / tiles.x;
  /* perspective depth between near and far (depth.x, depth.y); the colour holds the axial depth */
  float zc = wq * (depth.y + depth.x) / (depth.y - depth.x) - 2.0 * depth.y * depth.x / (depth.y - depth.x);
  gl_Position = vec4(((xq + wq) * 0.5 + float(tx) * wq) * (2.0 / float(6 * tiles.x)) - wq,
                     ((yq + wq) * 0.5 + float(ty) * wq) * (2.0 / float(tiles.y)) - wq, zc, wq);
  v_rel = p;
  v_depth = wq;
  v_nor = nor;
  v_axis = ax.xyz;
}
"""

_FRAG = """
void main()
{
  /* the emitter's own surface: behind the centre's tangent plane and facing along n̄
   * (core/visibility.py); it can only block light sent behind the emitter */
  float n2 = dot(v_nor, v_nor);
  if (dot(v_rel, v_axis) <= 0.0 && n2 > 0.0 && abs(dot(v_nor, v_axis)) > SELF_COS * sqrt(n2)) {
    discard;
  }
  out_dist = vec4(v_depth, 0.0, 0.0, 0.0);     /* depth along the face's axis */
}
"""


def _shader():
    if "raster" not in _SHADERS:
        import gpu
        iface = gpu.types.GPUStageInterfaceInfo("vsgl_vis_iface")
        iface.smooth("VEC3", "v_rel")
        iface.smooth("VEC3", "v_nor")
        iface.smooth("FLOAT", "v_depth")
        iface.flat("VEC3", "v_axis")
        info = gpu.types.GPUShaderCreateInfo()
        info.push_constant("IVEC2", "tiles")
        info.push_constant("VEC2", "depth")
        info.push_constant("INT", "inst0")
        info.push_constant("INT", "tab_w")
        info.push_constant("INT", "tab_h")
        info.sampler(0, "FLOAT_2D", "map_tab")
        info.vertex_in(0, "VEC3", "pos")
        info.vertex_in(1, "VEC3", "nor")
        info.vertex_out(iface)
        info.fragment_out(0, "VEC4", "out_dist")
        info.define("SELF_COS", repr(float(cvis.SELF_COS)))
        info.vertex_source(_VERT)
        info.fragment_source(_FRAG)
        _SHADERS["raster"] = gpu.shader.create_from_info(info)
    return _SHADERS["raster"]


def upload_atlas(atlas):
    """A (h, w) float32 atlas array (row 0 at the bottom) as an R32F texture."""
    import gpu
    data = np.ascontiguousarray(atlas, np.float32)
    buf = gpu.types.Buffer("FLOAT", data.size, data.reshape(-1))
    return gpu.types.GPUTexture((data.shape[1], data.shape[0]), format="R32F", data=buf)


def _vis_constants():
    """The visibility lookup's constants as GLSL, from core/visibility.py (one source of truth)."""
    return f"#define VIS_MARGIN {cvis.DEPTH_MARGIN!r}\n"


def _ratio_shader(factor, view_from_eye):
    key = ("ratio", int(factor), bool(view_from_eye))
    if key not in _SHADERS:
        import gpu
        info = gpu.types.GPUShaderCreateInfo()
        names = ["g_pos", "g_nor", "g_spec", "vsgl_tab", "vis_atlas", "vis_tab"] + ([] if view_from_eye else ["g_view"])
        for slot, name in enumerate(names):
            info.sampler(slot, "FLOAT_2D", name)
        info.image(0, "RGBA32F", "FLOAT_2D", "out_ratio", qualifiers={"WRITE"})
        for name in ("k_count", "row0", "tab_w", "tab_h", "vis_res", "vis_tab_w", "vis_tab_h"):
            info.push_constant("INT", name)
        info.push_constant("IVEC2", "size")
        info.push_constant("IVEC2", "bsize")
        info.push_constant("FLOAT", "var_floor")
        if view_from_eye:
            info.push_constant("VEC4", "eye")
            info.push_constant("VEC4", "eye_axis")
        info.define("FACTOR", str(int(factor)))
        info.define("VIEW_FROM_EYE", "1" if view_from_eye else "0")
        info.local_group_size(8, 8)
        info.compute_source(textures.shader_source("sg_lib.glsl", "receiver.glsl") + "\n"
                            + _vis_constants() + textures.shader_source("visibility.glsl", "vis_ratio.glsl"))
        _SHADERS[key] = gpu.shader.create_from_info(info)
    return _SHADERS[key]


def ratio_textures(gtex, width, height, table, k, floor, maps, atlas, factor, eye=None, should_stop=None,
                   frame_origin=(0.0, 0.0, 0.0), state=None):
    """The visibility ratio per block (``shaders/vis_ratio.glsl``) over a G-buffer on the GPU
    (``gtex`` as gpu/shade.shade_textures takes it; ``table`` = the visibility clusters' table
    built with ``maps``, gpu/shade.vsgl_table; positions about ``frame_origin``):
    the texture of (R_d, R_g, representative pixel x, y) per block, and (bw, bh). ``state`` (a
    dict, optional) keeps the texture and the rows done across calls, as shade_textures does, in
    bands of textures.SLICE_BAND_PAIRS pairs."""
    import gpu
    f = int(factor)
    bw, bh = -(-width // f), -(-height // f)
    from_eye = "view" not in gtex
    shader = _ratio_shader(f, from_eye)
    pairs = (1 << 23) if state is None else textures.SLICE_BAND_PAIRS
    state = {} if state is None else state
    if "out" not in state:
        state.update(out=textures.empty(bw, bh), row=0)
    out = state["out"]
    vtab = map_table(maps, frame_origin)
    band = max(8, (pairs // max(1, bw * max(k, 1))) // 8 * 8)
    for row0 in range(0, bh, band):
        if should_stop is not None and should_stop():
            raise Cancelled()
        if row0 < state["row"]:          # done by an earlier call (polled all the same)
            continue
        rows = min(band, bh - row0)
        shader.bind()
        for name, tex in (("g_pos", gtex["pos"]), ("g_nor", gtex["nor"]), ("g_spec", gtex["spec"]),
                          ("vsgl_tab", table[0]), ("vis_atlas", atlas), ("vis_tab", vtab[0])) \
                + (() if from_eye else (("g_view", gtex["view"]),)):
            shader.uniform_sampler(name, tex)
        if from_eye:
            shader.uniform_float("eye", (*map(float, eye[0]), 1.0 if eye[2] else 0.0))
            shader.uniform_float("eye_axis", (*map(float, eye[1]), 0.0))
        shader.image("out_ratio", out)
        for name, value in (("k_count", k), ("row0", row0), ("tab_w", table[1]), ("tab_h", table[2]),
                            ("vis_res", maps.resolution), ("vis_tab_w", vtab[1]), ("vis_tab_h", vtab[2])):
            shader.uniform_int(name, int(value))
        shader.uniform_int("size", (int(width), int(height)))
        shader.uniform_int("bsize", (int(bw), int(bh)))
        shader.uniform_float("var_floor", float(floor))
        gpu.compute.dispatch(shader, -(-bw // 8), -(-rows // 8), 1)
        state["row"] = row0 + rows
    return out, bw, bh


def _upsample_shader(factor):
    key = ("upsample", int(factor))
    if key not in _SHADERS:
        import gpu
        info = gpu.types.GPUShaderCreateInfo()
        for slot, name in enumerate(("g_pos", "g_nor", "ratio")):
            info.sampler(slot, "FLOAT_2D", name)
        info.image(0, "RGBA32F", "FLOAT_2D", "out_diffuse", qualifiers={"READ", "WRITE"})
        info.image(1, "RGBA32F", "FLOAT_2D", "out_glossy", qualifiers={"READ", "WRITE"})
        info.push_constant("IVEC2", "size")
        info.push_constant("IVEC2", "bsize")
        info.define("FACTOR", str(int(factor)))
        info.local_group_size(8, 8)
        info.compute_source(textures.shader_source("sg_lib.glsl", "vis_upsample.glsl"))
        _SHADERS[key] = gpu.shader.create_from_info(info)
    return _SHADERS[key]


def apply_ratio(gtex, width, height, ratio, bw, bh, factor, out_d, out_g):
    """Multiply the shading outputs by the ratio upsampled to full resolution
    (``shaders/vis_upsample.glsl``), in place on the GPU."""
    import gpu
    shader = _upsample_shader(factor)
    shader.bind()
    shader.uniform_sampler("g_pos", gtex["pos"])
    shader.uniform_sampler("g_nor", gtex["nor"])
    shader.uniform_sampler("ratio", ratio)
    shader.image("out_diffuse", out_d)
    shader.image("out_glossy", out_g)
    shader.uniform_int("size", (int(width), int(height)))
    shader.uniform_int("bsize", (int(bw), int(bh)))
    gpu.compute.dispatch(shader, -(-width // 8), -(-height // 8), 1)


def map_table(maps, frame_origin=(0.0, 0.0, 0.0)):
    """Rows (c, ε), (n̄, R), (atlas origin of its first face), (its medoid's behind plane n̄, d:
    core/visibility.Maps.map_behind) per map in the :func:`textures.pack_table` layout, the
    centres and planes re-expressed about ``frame_origin`` (that of the geometry or G-buffer
    they meet)."""
    m = max(maps.count, 1)
    tab = np.zeros((4, m, 4), np.float32)
    shift = np.asarray(maps.origin, float) - np.asarray(frame_origin, float)
    if maps.count:
        tab[2, :, :2] = maps.tile_origins()
        if maps.map_behind is not None:
            tab[3] = cvis.planes_about(maps.map_behind, shift)
        else:              # no shared map: its clusters' own planes (vsgl_table's row 7) decide
            tab[3, :, 3] = -cvis.FAR
        tab[0, :, :3] = maps.centre + shift
        tab[0, :, 3] = maps.eps
        tab[1, :, :3] = maps.axis
        tab[1, :, 3] = maps.resolution
    return textures.pack_table(list(tab))


def render_maps(geometry, maps, far, should_stop=None):
    """Rasterize the atlas of ``maps`` over ``geometry``'s ``pos``/``nor`` arrays (frame-local,
    origin 0; ``far`` bounds every distance): returns the R32F atlas texture (``maps.shape``).
    ``should_stop`` is polled between draws (raises core.shading.Cancelled)."""
    import gpu
    from gpu_extras.batch import batch_for_shader
    h, w = maps.shape
    atlas = gpu.types.GPUTexture((w, h), format="R32F")
    dtex = gpu.types.GPUTexture((w, h), format="DEPTH_COMPONENT32F")
    fb = gpu.types.GPUFrameBuffer(color_slots=(atlas,), depth_slot=dtex)
    tab, tab_w, tab_h = map_table(maps)
    tx, ty = cvis.atlas_layout(maps.count, maps.resolution)     # maps per row, rows
    near = max(0.5 * maps.eps, 1e-7 * far)
    with fb.bind():
        fb.clear(color=(cvis.FAR, 0.0, 0.0, 0.0), depth=1.0)
        if len(geometry["pos"]) and maps.count:
            shader = _shader()
            batch = batch_for_shader(shader, "TRIS", {"pos": geometry["pos"], "nor": geometry["nor"]})
            gpu.state.depth_test_set("LESS")
            gpu.state.depth_mask_set(True)
            gpu.state.face_culling_set("NONE")
            gpu.state.clip_distances_set(4)
            total = 6 * maps.count
            cancelled = False
            for i0 in range(0, total, INSTANCES_PER_DRAW):
                if should_stop is not None and should_stop():
                    cancelled = True     # raised below, once the GPU state is reset
                    break
                shader.bind()
                shader.uniform_sampler("map_tab", tab)
                shader.uniform_int("tiles", (tx, ty))
                shader.uniform_float("depth", (float(near), float(far)))
                shader.uniform_int("inst0", i0)
                shader.uniform_int("tab_w", tab_w)
                shader.uniform_int("tab_h", tab_h)
                batch.draw_instanced(shader, instance_count=min(INSTANCES_PER_DRAW, total - i0))
            gpu.state.clip_distances_set(0)
            gpu.state.depth_test_set("NONE")
            gpu.state.depth_mask_set(False)
            if cancelled:            # never a partly drawn atlas: a caller might keep it
                raise Cancelled()
    return atlas


def download_atlas(atlas):
    """The atlas as a (h, w) float32 array, row 0 at the bottom (the Buffer's view of a
    one-channel texture is Fortran-strided over C-ordered memory, as textures.download notes)."""
    buf = atlas.read()
    out = np.asarray(buf).ravel(order="F").reshape(atlas.height, atlas.width)
    del buf
    return np.ascontiguousarray(out, np.float32)
