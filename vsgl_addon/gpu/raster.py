"""Rasterize a scene snapshot into float G-buffer targets with Blender's ``gpu`` module.

One shader serves the camera G-buffer and every RSM face: it writes position (w = 1 where
covered), the shading normal turned towards the eye (surfaces are two-sided), diffuse albedo,
and specular colour + GGX alpha to four RGBA32F targets (a float32
target holds positions exactly enough once they are relative to a local origin, vsgl-math.md H8).
The GLSL backend reads these textures where they are; the numpy backend reads them back.
Rows are bottom-to-top, as Blender's passes store them.
"""
from __future__ import annotations

import numpy as np

from .textures import download, upload

_SHADER = None

_VERT = """
void main()
{
  v_pos = pos;
  v_nor = nor;
  v_albedo = albedo;
  v_spec = spec;
  v_uv = uv;
  gl_Position = view_proj * vec4(pos, 1.0);
}
"""

_FRAG = """
void main()
{
  /* push constants packed to stay within the 128-byte minimum: eye.w = orthographic,
   * eye_axis.w = metallic, f0.w = 1 (base colour texture) + 2 (roughness texture) */
  vec3 to_eye = eye.w > 0.5 ? -eye_axis.xyz : normalize(eye.xyz - v_pos);
  float metallic = eye_axis.w;
  float use_base = mod(f0.w, 2.0);
  float use_rough = floor(f0.w / 2.0);
  float n2 = dot(v_nor, v_nor);
  vec3 n = n2 > 0.0 ? v_nor * inversesqrt(n2) : to_eye;
  if (dot(n, to_eye) < 0.0) {
    n = -n;
  }
  vec3 albedo = v_albedo;
  vec4 spec = v_spec;
  /* Image Textures (scene-linear, repeat): Base Color feeds albedo and the metallic specular
   * colour exactly as materials.principled_parameters does on the CPU */
  if (use_base > 0.5) {
    vec3 b = clamp(texture(base_tex, fract(v_uv)).rgb, 0.0, 1.0);
    albedo = b * (1.0 - metallic);
    spec.rgb = clamp((1.0 - metallic) * f0.rgb + metallic * b, 0.0, 1.0);
  }
  if (use_rough > 0.5) {
    spec.w = clamp(texture(rough_tex, fract(v_uv)).r, 0.0, 1.0);
  }
  out_pos = vec4(v_pos, 1.0);
  out_nor = vec4(n, 1.0);
  out_albedo = vec4(albedo, 1.0);
  /* GGX alpha = roughness², kept ≥ 2^-31 so alpha^4 stays a normal float (brdf.ggx_alpha) */
  out_spec = vec4(spec.rgb, clamp(spec.w * spec.w, 4.656612873077393e-10, 1.0));
}
"""
TARGETS = ("position", "normal", "albedo", "spec")


def _shader():
    global _SHADER
    if _SHADER is None:
        import gpu
        iface = gpu.types.GPUStageInterfaceInfo("vsgl_raster_iface")
        iface.smooth("VEC3", "v_pos")
        iface.smooth("VEC3", "v_nor")
        iface.flat("VEC3", "v_albedo")
        iface.flat("VEC4", "v_spec")
        iface.smooth("VEC2", "v_uv")
        info = gpu.types.GPUShaderCreateInfo()
        info.push_constant("MAT4", "view_proj")
        info.push_constant("VEC4", "eye")
        info.push_constant("VEC4", "eye_axis")
        info.push_constant("VEC4", "f0")
        info.sampler(0, "FLOAT_2D", "base_tex")
        info.sampler(1, "FLOAT_2D", "rough_tex")
        info.vertex_in(0, "VEC3", "pos")
        info.vertex_in(1, "VEC3", "nor")
        info.vertex_in(2, "VEC3", "albedo")
        info.vertex_in(3, "VEC4", "spec")
        info.vertex_in(4, "VEC2", "uv")
        info.vertex_out(iface)
        info.fragment_out(0, "VEC4", "out_pos")
        info.fragment_out(1, "VEC4", "out_nor")
        info.fragment_out(2, "VEC4", "out_albedo")
        info.fragment_out(3, "VEC4", "out_spec")
        info.vertex_source(_VERT)
        info.fragment_source(_FRAG)
        _SHADER = gpu.shader.create_from_info(info)
    return _SHADER


def _image_texture(geometry, key):
    """The GPU texture of one material image, uploaded once per frame (a 1×1 white when None)."""
    cache = geometry.setdefault("gpu_images", {})
    if key not in cache:
        px = geometry.get("images", {}).get(key) if key is not None else None
        if px is None:
            px = np.ones((1, 1, 4), np.float32)
        h, w = px.shape[:2]
        cache[key] = upload(px, w, h)
    return cache[key]


def rasterize(geometry, view_proj, width, height, eye, eye_axis, ortho=False, read=True):
    """Draw ``geometry`` (dict of per-vertex arrays: pos, nor, albedo, spec) with ``view_proj``.

    ``pos`` is relative to the frame's local origin (``view_proj`` includes that translation);
    the returned positions are in the same local frame, as is ``eye`` (camera or light position);
    ``eye_axis`` is the viewing direction, used for the direction to the eye when ``ortho``.
    Returns a dict with ``textures`` (name → GPUTexture, names in :data:`TARGETS`) and, when
    ``read``, the (h·w, 4) float32 arrays of every target plus the boolean ``covered`` mask.
    """
    import gpu
    from gpu_extras.batch import batch_for_shader
    from mathutils import Matrix

    shader = _shader()
    targets = [gpu.types.GPUTexture((width, height), format="RGBA32F") for _ in TARGETS]
    depth = gpu.types.GPUTexture((width, height), format="DEPTH_COMPONENT32F")
    fb = gpu.types.GPUFrameBuffer(color_slots=targets, depth_slot=depth)
    with fb.bind():
        fb.clear(color=(0.0, 0.0, 0.0, 0.0), depth=1.0)
        if len(geometry["pos"]):
            gpu.state.depth_test_set("LESS")
            gpu.state.depth_mask_set(True)
            gpu.state.face_culling_set("NONE")
            for grp in geometry.get("groups") or [{"start": 0, "end": len(geometry["pos"])}]:
                sl = slice(grp["start"], grp["end"])
                batch = batch_for_shader(shader, "TRIS", {
                    name: geometry[name][sl] for name in ("pos", "nor", "albedo", "spec", "uv")})
                shader.bind()
                shader.uniform_float("view_proj", Matrix(np.asarray(view_proj, np.float64).tolist()))
                shader.uniform_float("eye", (*map(float, eye), 1.0 if ortho else 0.0))
                shader.uniform_float("eye_axis", (*map(float, eye_axis), float(grp.get("metallic", 0.0))))
                flags = (grp.get("base") is not None) + 2.0 * (grp.get("rough") is not None)
                shader.uniform_float("f0", (*map(float, grp.get("f0", (0.0, 0.0, 0.0))), float(flags)))
                for slot, key in (("base", grp.get("base")), ("rough", grp.get("rough"))):
                    shader.uniform_sampler(f"{slot}_tex", _image_texture(geometry, key))
                batch.draw(shader)
            gpu.state.depth_test_set("NONE")
            gpu.state.depth_mask_set(False)
    out = {"textures": dict(zip(TARGETS, targets))}
    if read:
        for name, t in zip(TARGETS, targets):
            out[name] = download(t)
        out["covered"] = out["position"][:, 3] > 0.5
    return out
