"""Rasterize a scene snapshot into float G-buffer targets with Blender's ``gpu`` module.

One shader serves the camera G-buffer and every RSM face: it writes world position, shading
normal, diffuse albedo and specular colour + GGX alpha to four RGBA32F targets (a float32 target
holds positions exactly enough once they are relative to a local origin, vsgl-math.md H8).
Rows come back bottom-to-top, as Blender's passes store them.
"""
from __future__ import annotations

import numpy as np

_SHADER = None

_VERT = """
void main()
{
  v_pos = pos;
  v_nor = nor;
  v_albedo = albedo;
  v_spec = spec;
  gl_Position = view_proj * vec4(pos, 1.0);
}
"""

_FRAG = """
void main()
{
  vec3 n = normalize(v_nor);
  out_pos = vec4(v_pos, 1.0);
  out_nor = vec4(n, 1.0);
  out_albedo = vec4(v_albedo, 1.0);
  out_spec = v_spec;
}
"""


def _shader():
    global _SHADER
    if _SHADER is None:
        import gpu
        iface = gpu.types.GPUStageInterfaceInfo("vsgl_raster_iface")
        iface.smooth("VEC3", "v_pos")
        iface.smooth("VEC3", "v_nor")
        iface.flat("VEC3", "v_albedo")
        iface.flat("VEC4", "v_spec")
        info = gpu.types.GPUShaderCreateInfo()
        info.push_constant("MAT4", "view_proj")
        info.vertex_in(0, "VEC3", "pos")
        info.vertex_in(1, "VEC3", "nor")
        info.vertex_in(2, "VEC3", "albedo")
        info.vertex_in(3, "VEC4", "spec")
        info.vertex_out(iface)
        info.fragment_out(0, "VEC4", "out_pos")
        info.fragment_out(1, "VEC4", "out_nor")
        info.fragment_out(2, "VEC4", "out_albedo")
        info.fragment_out(3, "VEC4", "out_spec")
        info.vertex_source(_VERT)
        info.fragment_source(_FRAG)
        _SHADER = gpu.shader.create_from_info(info)
    return _SHADER


def _read(tex, w, h):
    buf = tex.read()
    # gpu.types.Buffer exposes a Fortran-strided view; .T.reshape restores row-major (blender-5.md §7)
    return np.asarray(buf).T.reshape(-1).reshape(h, w, 4).astype(np.float32, copy=True)


def rasterize(geometry, view_proj, width, height):
    """Draw ``geometry`` (dict of per-vertex arrays: pos, nor, albedo, spec) with ``view_proj``.

    ``pos`` is relative to the frame's local origin (``view_proj`` includes that translation);
    the returned positions are in the same local frame.
    Returns a dict of (h·w, 4) float32 arrays ``position``, ``normal``, ``albedo``, ``spec`` and a
    boolean ``covered`` mask; rows bottom-to-top.
    """
    import gpu
    from gpu_extras.batch import batch_for_shader

    shader = _shader()
    targets = [gpu.types.GPUTexture((width, height), format="RGBA32F") for _ in range(4)]
    depth = gpu.types.GPUTexture((width, height), format="DEPTH_COMPONENT32F")
    fb = gpu.types.GPUFrameBuffer(color_slots=targets, depth_slot=depth)
    with fb.bind():
        fb.clear(color=(0.0, 0.0, 0.0, 0.0), depth=1.0)
        if len(geometry["pos"]):
            batch = batch_for_shader(shader, "TRIS", {
                "pos": geometry["pos"], "nor": geometry["nor"],
                "albedo": geometry["albedo"], "spec": geometry["spec"]})
            gpu.state.depth_test_set("LESS")
            gpu.state.depth_mask_set(True)
            gpu.state.face_culling_set("NONE")
            shader.bind()
            from mathutils import Matrix
            shader.uniform_float("view_proj", Matrix(np.asarray(view_proj, np.float64).tolist()))
            batch.draw(shader)
            gpu.state.depth_test_set("NONE")
            gpu.state.depth_mask_set(False)
    out = {name: _read(t, width, height).reshape(-1, 4)
           for name, t in zip(("position", "normal", "albedo", "spec"), targets)}
    out["covered"] = out["position"][:, 3] > 0.5
    return out
