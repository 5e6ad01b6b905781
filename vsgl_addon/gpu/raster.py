"""Rasterize a scene snapshot into float G-buffer targets with Blender's ``gpu`` module.

One shader serves the camera G-buffer and every RSM face: it writes position (w = 1 where
covered), the shading normal turned towards the eye (surfaces are two-sided), and the Principled
BSDF's factors at the eye's cosine (``shaders/principled.glsl``, the twin of core/principled): for
the camera the receiver's diffuse albedo, base-lobe factor + GGX α, coat factor + coat α and the
base lobe's Fresnel coefficients (target ``fresnel``, its IOR in position.w), for an RSM face what
the texel reflects per unit incident flux. A float32 target holds positions
exactly enough once they are relative to a local origin (vsgl-math.md H8). With
``material=True`` a second pass writes the raw Principled inputs to four more targets (for the
oracles; a framebuffer holds at most six).
The GLSL backend reads these textures where they are; the numpy backend reads them back.
Rows are bottom-to-top, as Blender's passes store them.
"""
from __future__ import annotations

import numpy as np

from .textures import download, upload

_SHADERS = {}

_VERT = """
void main()
{
  v_pos = pos;
  v_nor = nor;
  v_m0 = m0;
  v_m1 = m1;
  v_m2 = m2;
  v_m3 = m3;
  v_uv = uv;
  gl_Position = view_proj * vec4(pos, 1.0);
  /* ray visibility (m3.w, scene/export.RAY_BITS): an object hidden from the camera is not in the
   * G-buffer (it still bounces light) */
  if (flags.y < 0.5 && (int(m3.w + 0.5) & 4) != 0) {
    gl_Position = vec4(2.0, 2.0, 2.0, 1.0);     /* outside the clip volume: the triangle is dropped */
  }
}
"""

_FRAG = """
void main()
{
  /* push constants (128-byte minimum): eye.w = orthographic; flags = (1 base colour texture +
   * 2 roughness texture, 1 = RSM face, diffuse and glossy factors of the face's light) */
  vec3 to_eye = eye.w > 0.5 ? -eye_axis.xyz : normalize(eye.xyz - v_pos);
  float use_base = mod(flags.x, 2.0);
  float use_rough = floor(flags.x / 2.0);
  float n2 = dot(v_nor, v_nor);
  vec3 n = n2 > 0.0 ? v_nor * inversesqrt(n2) : to_eye;
  if (dot(n, to_eye) < 0.0) {
    n = -n;
  }
  vec4 m0 = v_m0;
  vec4 m1 = v_m1;
  /* Image Textures (scene-linear, repeat) on Base Color and Roughness */
  if (use_base > 0.5) {
    m0.rgb = clamp(texture(base_tex, fract(v_uv)).rgb, 0.0, 1.0);
  }
  if (use_rough > 0.5) {
    m1.w = clamp(texture(rough_tex, fract(v_uv)).r, 0.0, 1.0);
  }
  float mu = clamp(dot(n, to_eye), 0.0, 1.0);
  out_pos = vec4(v_pos, 1.0);
#if MATERIAL_TARGETS
  out_m0 = m0;
  out_m1 = m1;
  out_m2 = v_m2;
  out_m3 = v_m3;
#else
  if (flags.y > 0.5) {
    /* an RSM texel: what it reflects per unit incident flux (core/principled.texel_weights); a
     * face is rasterized once per receiver class (flags.y − 1: the diffuse/glossy bits of its
     * objects' ray visibility); texels of another class stay uncovered but still occlude */
    vec3 albedo, spec;
    float alpha;
    principled_texel(m0, m1, v_m2, v_m3, mu, albedo, spec, alpha);
    bool mine = (int(v_m3.w + 0.5) & 3) == int(flags.y - 0.5);
    out_pos.w = mine ? 1.0 : 0.0;
    out_nor = vec4(n, 0.0);
    out_albedo = vec4(mine ? albedo * flags.z : vec3(0.0), 0.0);
    out_spec = vec4(mine ? spec * flags.w : vec3(0.0), alpha);
    out_fres = vec4(1.0, 0.0, 0.0, 0.0);
  }
  else {
    /* a camera receiver: the factors on the shading's lobe integrals (receiver_weights);
     * normal.w = the coat's GGX alpha, albedo.w = the coat lobe's factor */
    Layers o = principled_layers(m0, m1, v_m2, v_m3, mu);
    float rc = clamp(v_m2.z, 0.0, 1.0);
    out_nor = vec4(n, clamp(rc * rc, 4.656612873077393e-10, 1.0));
    out_albedo = vec4(o.diffuse, o.coat);
    /* the base lobe's Fresnel per light direction; position.w = its IOR (>= 1: still "covered") */
    out_fres = o.fresnel;
    out_pos.w = max(v_m2.x, 1.0);
    /* GGX alpha = roughness², kept ≥ 2^-31 so alpha^4 stays a normal float (brdf.ggx_alpha) */
    out_spec = vec4(o.base, clamp(m1.w * m1.w, 4.656612873077393e-10, 1.0));
  }
#endif
}
"""
TARGETS = ("position", "normal", "albedo", "spec", "fresnel")
#: the raw Principled inputs (core.principled.Principled.packed), for the oracles' read-back
MATERIAL_TARGETS = ("m0", "m1", "m2", "m3")
ATTRIBUTES = ("pos", "nor", "m0", "m1", "m2", "m3", "uv")


def _shader(material):
    if material not in _SHADERS:
        import gpu
        from . import textures
        iface = gpu.types.GPUStageInterfaceInfo(f"vsgl_raster_iface{int(material)}")
        iface.smooth("VEC3", "v_pos")
        iface.smooth("VEC3", "v_nor")
        for name in ("v_m0", "v_m1", "v_m2", "v_m3"):
            iface.flat("VEC4", name)
        iface.smooth("VEC2", "v_uv")
        info = gpu.types.GPUShaderCreateInfo()
        info.push_constant("MAT4", "view_proj")
        info.push_constant("VEC4", "eye")
        info.push_constant("VEC4", "eye_axis")
        info.push_constant("VEC4", "flags")
        info.sampler(0, "FLOAT_2D", "base_tex")
        info.sampler(1, "FLOAT_2D", "rough_tex")
        info.sampler(2, "FLOAT_2D", "lut")
        for i, (name, kind) in enumerate(zip(ATTRIBUTES, ("VEC3", "VEC3", "VEC4", "VEC4", "VEC4", "VEC4", "VEC2"))):
            info.vertex_in(i, kind, name)
        info.vertex_out(iface)
        for i, name in enumerate(("out_pos",) + (("out_m0", "out_m1", "out_m2", "out_m3") if material
                                                 else ("out_nor", "out_albedo", "out_spec", "out_fres"))):
            info.fragment_out(i, "VEC4", name)
        info.define("MATERIAL_TARGETS", "1" if material else "0")
        info.vertex_source(_VERT)
        info.fragment_source(textures.shader_source("fresnel.glsl", "principled.glsl") + _FRAG)
        _SHADERS[material] = gpu.shader.create_from_info(info)
    return _SHADERS[material]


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


def rasterize(geometry, view_proj, width, height, eye, eye_axis, ortho=False, read=True, rsm=None,
              material=False, receiver_class=0):
    """Draw ``geometry`` (dict of per-vertex arrays :data:`ATTRIBUTES`) with ``view_proj``.

    ``rsm``: None for the camera, else the (diffuse, glossy) factors of the face's light (an RSM
    face writes texel weights) — and only the texels of objects whose diffuse/glossy ray
    visibility bits equal ``receiver_class`` are covered. ``material``: also the raw-input targets.

    ``pos`` is relative to the frame's local origin (``view_proj`` includes that translation);
    the returned positions are in the same local frame, as is ``eye`` (camera or light position);
    ``eye_axis`` is the viewing direction, used for the direction to the eye when ``ortho``.
    Returns a dict with ``textures`` (name → GPUTexture, names in :data:`TARGETS`) and, when
    ``read``, the (h·w, 4) float32 arrays of every target plus the boolean ``covered`` mask.
    """
    import gpu
    from gpu_extras.batch import batch_for_shader
    from mathutils import Matrix

    from .principled import lut_texture
    lut = geometry.setdefault("gpu_images", {}).get("__lut__")
    if lut is None:
        lut = geometry["gpu_images"]["__lut__"] = lut_texture()
    # a framebuffer takes at most 6 colour targets: the raw inputs are a second pass of their own
    passes = [(False, TARGETS)] + ([(True, MATERIAL_TARGETS)] if material else [])
    names, targets = [], []
    for raw, pass_names in passes:
        shader = _shader(raw)
        # the raw pass reads neither the normal nor the tables: the compiler drops what is unused
        used = [name for name, _ in shader.attrs_info_get()]
        pass_targets = [gpu.types.GPUTexture((width, height), format="RGBA32F")
                        for _ in ((None,) if raw else ()) + pass_names]
        depth = gpu.types.GPUTexture((width, height), format="DEPTH_COMPONENT32F")
        fb = gpu.types.GPUFrameBuffer(color_slots=pass_targets, depth_slot=depth)
        with fb.bind():
            fb.clear(color=(0.0, 0.0, 0.0, 0.0), depth=1.0)
            if len(geometry["pos"]):
                gpu.state.depth_test_set("LESS")
                gpu.state.depth_mask_set(True)
                gpu.state.face_culling_set("NONE")
                for grp in geometry.get("groups") or [{"start": 0, "end": len(geometry["pos"])}]:
                    sl = slice(grp["start"], grp["end"])
                    batch = batch_for_shader(shader, "TRIS", {name: geometry[name][sl] for name in used})
                    shader.bind()
                    tex = (grp.get("base") is not None) + 2.0 * (grp.get("rough") is not None)
                    values = {"view_proj": Matrix(np.asarray(view_proj, np.float64).tolist()),
                              "eye": (*map(float, eye), 1.0 if ortho else 0.0),
                              "eye_axis": (*map(float, eye_axis), 0.0),
                              "flags": (float(tex), 0.0 if rsm is None else 1.0 + receiver_class,
                                        *map(float, rsm if rsm is not None else (1.0, 1.0)))}
                    samplers = {"lut": lut, "base_tex": _image_texture(geometry, grp.get("base")),
                                "rough_tex": _image_texture(geometry, grp.get("rough"))}
                    for name, value in (*values.items(), *samplers.items()):
                        try:
                            (shader.uniform_sampler if name in samplers else shader.uniform_float)(name, value)
                        except ValueError:          # not in this variant (compiled out)
                            pass
                    batch.draw(shader)
                gpu.state.depth_test_set("NONE")
                gpu.state.depth_mask_set(False)
        if raw:
            pass_targets = pass_targets[1:]      # its position target repeats the first pass's
        names += list(pass_names)
        targets += pass_targets
    out = {"textures": dict(zip(names, targets))}
    if read:
        for name, t in zip(names, targets):
            out[name] = download(t)
        out["covered"] = out["position"][:, 3] > 0.5
    return out
