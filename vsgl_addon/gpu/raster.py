"""Rasterize a scene snapshot into float G-buffer targets with Blender's ``gpu`` module.

One shader serves the camera G-buffer and every RSM face: it writes position (w = 1 where
covered), the shading normal turned towards the eye (surfaces are two-sided), and the Principled
BSDF's factors at the eye's cosine (``shaders/principled.glsl``, the twin of core/principled): for
the camera the receiver's diffuse albedo, base-lobe factor + GGX α, coat factor + coat α and the
base lobe's Fresnel coefficients (target ``fresnel``, its IOR in position.w), for an RSM face what
the texel reflects per unit incident flux. A float32 target holds positions
exactly enough once they are relative to a local origin (vsgl-math.md H8). With
``material=True`` a second pass writes the raw Principled inputs to four more targets (for the
oracles) and the emitted radiance to a fifth (a framebuffer holds at most six).
The GLSL backend reads these textures where they are; the numpy backend reads them back.
Rows are bottom-to-top, as Blender's passes store them.
"""
from __future__ import annotations

import logging
import threading
from collections import OrderedDict
from dataclasses import dataclass, field

import numpy as np

from ..scene.objects import OBJECT_TEXELS
from .textures import download, upload

log = logging.getLogger(__name__)

#: compiled raster shaders (:class:`_Entry`) by (material source hash, raw-input pass, emission
#: target), least recently used first: a material whose node tree did not change is never compiled
#: again (scene/nodes/compiler.py); an editing session's superseded trees are dropped beyond
#: SHADER_CACHE_SIZE. The F12 render thread and the viewport's main thread share it: every look-up,
#: insertion and eviction holds _LOCK, a compile does not (:func:`_shader`)
_SHADERS = OrderedDict()
_LOCK = threading.Lock()
SHADER_CACHE_SIZE = 512
#: the push constants of every raster variant (type, name)
PUSH_CONSTANTS = (("MAT4", "view_proj"), ("VEC4", "eye"), ("VEC4", "eye_axis"), ("VEC4", "flags"), ("VEC4", "origin"))

_VERT = """
/* the instance's row of the object table (flags.x: the draw's first row; gl_InstanceID counts
 * from 0 whatever instance_start is): texels OBJECT_TEXELS … +2 the object → frame-local matrix,
 * +3 … +5 the normal matrix, +6 (ray-visibility bits, handedness) (frame/drawlist.instance_table) */
vec4 instance_texel(int row, int i)
{
  return texelFetch(objects, ivec2(OBJECT_TEXELS + i, row), 0);
}

void main()
{
  int row = int(flags.x + 0.5) + gl_InstanceID;
  vec4 h = vec4(pos, 1.0);
  vec4 m0 = instance_texel(row, 0), m1 = instance_texel(row, 1), m2 = instance_texel(row, 2);
  v_pos = vec3(dot(m0, h), dot(m1, h), dot(m2, h));
  vec3 n = vec3(dot(instance_texel(row, 3).xyz, nor), dot(instance_texel(row, 4).xyz, nor),
                dot(instance_texel(row, 5).xyz, nor));
  float n2 = dot(n, n);
  v_nor = n2 > 0.0 ? n * inversesqrt(n2) : vec3(0.0);
  vec4 bits = instance_texel(row, 6);
  v_uv0 = uv0;
  v_uv1 = uv1;
  v_col0 = col0;
  v_col1 = col1;
  v_tan = vec4(dot(m0.xyz, tan.xyz), dot(m1.xyz, tan.xyz), dot(m2.xyz, tan.xyz), tan.w * bits.y);
  v_obj = vec2(float(row), bits.x);
  gl_Position = view_proj * vec4(v_pos, 1.0);
  /* ray visibility (scene/export.RAY_BITS): an object hidden from the camera is not in the
   * G-buffer (it still bounces light) */
  if (flags.y < 0.5 && (int(bits.x + 0.5) & 4) != 0) {
    gl_Position = vec4(2.0, 2.0, 2.0, 1.0);     /* outside the clip volume: the triangle is dropped */
  }
}
"""

_FRAG = """
void main()
{
  /* push constants (128-byte minimum): eye.w = orthographic; flags = (first instance row, 1 + receiver class on an
   * RSM face, diffuse and glossy factors of the face's light); origin = the frame's local origin */
  vec3 to_eye = eye.w > 0.5 ? -eye_axis.xyz : normalize(eye.xyz - v_pos);
  float n2 = dot(v_nor, v_nor);
  vec3 n = n2 > 0.0 ? v_nor * inversesqrt(n2) : to_eye;
  g_back = dot(n, to_eye) < 0.0 ? 1.0 : 0.0;
  if (g_back > 0.5) {
    n = -n;                 /* two-sided: the node tree sees the side facing the eye, as Cycles' */
  }
  vec3 ng = cross(dFdx(v_pos), dFdy(v_pos));
  ng = dot(ng, ng) > 0.0 ? normalize(ng) : n;
  g_P = v_pos + origin.xyz;
  g_N = n;
  g_Ng = dot(ng, to_eye) < 0.0 ? -ng : ng;
  g_I = to_eye;
  g_obj = int(v_obj.x + 0.5);
  g_rsm = flags.y > 0.5 ? 1.0 : 0.0;
  g_ray_length = eye.w > 0.5 ? abs(dot(eye.xyz - v_pos, eye_axis.xyz)) : length(eye.xyz - v_pos);
  g_duv0 = vec2(0.0);
  g_duv1 = vec2(0.0);
  g_dcol0 = vec4(0.0);
  g_dcol1 = vec4(0.0);
  Bsdf b = vsgl_material();
  /* a perturbed normal facing away from the eye is bent back to the horizon's front side */
  vec3 ns = b.normal;
  float c = dot(ns, to_eye);
  if (!(c > 1e-4)) {
    ns = normalize(ns + (1e-4 - c) * to_eye);
  }
  n = ns;
  vec4 m0 = vec4(b.base, b.metallic);
  vec4 m1 = vec4(b.tint, b.roughness);
  vec4 m2 = vec4(b.ior, b.coat_weight, b.coat_roughness, b.coat_ior);
  vec4 m3 = vec4(b.coat_tint, b.weight);
  float w = max(b.weight, 0.0);
  float mu = clamp(dot(n, to_eye), 0.0, 1.0);
  out_pos = vec4(v_pos, 1.0);
#if MATERIAL_TARGETS
  out_m0 = m0;
  out_m1 = m1;
  out_m2 = m2;
  out_m3 = m3;
  out_emit = vec4(b.emission, 0.0);
#else
  if (flags.y > 0.5) {
    /* an RSM texel: what it reflects per unit incident flux (core/principled.texel_weights); a
     * face is rasterized once per receiver class (flags.y − 1: the diffuse/glossy bits of its
     * objects' ray visibility); texels of another class stay uncovered but still occlude */
    vec3 albedo, spec;
    float alpha;
    principled_texel(m0, m1, m2, m3, mu, albedo, spec, alpha);
    bool mine = (int(v_obj.y + 0.5) & 3) == int(flags.y - 0.5);
    out_pos.w = mine ? 1.0 : 0.25;     /* 0.25: a surface of another class (a shadow depth, not a VPL) */
    out_nor = vec4(n, 0.0);
    out_albedo = vec4(mine ? albedo * (w * flags.z) : vec3(0.0), 0.0);
    out_spec = vec4(mine ? spec * (w * flags.w) : vec3(0.0), alpha);
    out_fres = vec4(1.0, 0.0, 0.0, 0.0);
  }
  else {
    /* a camera receiver: the factors on the shading's lobe integrals (receiver_weights) times
     * the closure's weight; normal.w = the coat's GGX alpha, albedo.w = the coat lobe's factor */
    Layers o = principled_layers(m0, m1, m2, m3, mu);
    float rc = clamp(m2.z, 0.0, 1.0);
    out_nor = vec4(n, clamp(rc * rc, 4.656612873077393e-10, 1.0));
    out_albedo = vec4(o.diffuse * w, o.coat * w);
    /* the base lobe's Fresnel per light direction; position.w = its IOR (>= 1: still "covered") */
    out_fres = o.fresnel;
    out_pos.w = max(m2.x, 1.0);
    /* GGX alpha = roughness², kept ≥ 2^-31 so alpha^4 stays a normal float (brdf.ggx_alpha) */
    out_spec = vec4(o.base * w, clamp(m1.w * m1.w, 4.656612873077393e-10, 1.0));
#if EMISSION_TARGET
    out_emit = vec4(b.emission, 0.0);   /* what the camera sees emitted (the VSGL direct path) */
#endif
  }
#endif
}
"""
TARGETS = ("position", "normal", "albedo", "spec", "fresnel")
#: the raw Principled inputs (core.principled.Principled.packed; m3.w the closure's weight), for
#: the oracles' read-back, and the emitted radiance (frame/emitters.py measures emissive patches with it)
MATERIAL_TARGETS = ("m0", "m1", "m2", "m3", "emission")
ATTRIBUTES = (("pos", "VEC3"), ("nor", "VEC3"), ("uv0", "VEC2"), ("uv1", "VEC2"), ("col0", "VEC4"),
              ("col1", "VEC4"), ("tan", "VEC4"))
#: texels per row of the raster's object table (frame/drawlist.instance_table)
TABLE_TEXELS = OBJECT_TEXELS + 7


def _samplers(compiled):
    """The samplers of a material's raster shader, in binding order."""
    return ("lut", "objects", *(f"img{i}" for i in range(len(compiled.needs.images))))


@dataclass
class _Entry:
    """One raster shader of the cache: ``material`` is the compiled material it draws — the flat
    fallback's when the node tree did not compile, and then ``warning`` says so — and ``uniforms``
    every name it declares. ``ready`` is set once the compile is over (``shader`` None: it raised)."""
    ready: threading.Event = field(default_factory=threading.Event)
    shader: object = None
    material: object = None
    uniforms: frozenset = frozenset()
    warning: str | None = None


def _shader(compiled, raw, emission=False):
    """The raster shader (:class:`_Entry`) of one compiled material (cached by its source's hash);
    ``emission``: the camera pass also writes the emitted radiance. A generated source that does not
    compile falls back to the material's flat socket values: the entry's warning names the material
    (a bug of ours, never the user's: the render goes on) and the log has the compiler's error.

    Threads (the F12 render thread in its own GPU context, the viewport's main thread): _LOCK guards
    the look-up, insertion and eviction only. The first thread to miss a key puts a pending entry in
    the cache and compiles it unlocked; a thread that wants that key meanwhile waits for that one
    compile (no key is compiled twice), and none waits on _LOCK through a compile. Held across
    compiles, _LOCK would make a viewport redraw wait for every F12 compile of any material, and a
    deadlock would need only that some compile block on a lock of Blender's that the waiting thread
    holds while it draws; now it needs that of a compile of the very material the waiter draws (a
    GL compile in the thread's own context takes none). An entry is never evicted between its
    look-up and its use: the caller holds it.
    """
    key = (compiled.key, raw, emission)
    with _LOCK:
        entry = _SHADERS.get(key)
        mine = entry is None
        if mine:
            while len(_SHADERS) >= SHADER_CACHE_SIZE:
                _SHADERS.popitem(last=False)
            entry = _SHADERS[key] = _Entry()
        else:
            _SHADERS.move_to_end(key)
    if not mine:
        entry.ready.wait()
        # a compile that raised in its thread is out of the cache: try again here (and raise here)
        return entry if entry.shader is not None else _shader(compiled, raw, emission)
    try:
        try:
            entry.shader, entry.material = _create(compiled, raw, emission), compiled
        except Exception:                 # noqa: BLE001  (gpu raises plain Exception)
            from ..scene.nodes.compiler import compile_material
            what = f"Material {compiled.name!r}" if compiled.name else "The faces without a material"
            entry.warning = (f"{what}: its node tree did not compile for the GPU and renders with its flat "
                             "socket values (a VSGL bug: the log has the error)")
            log.warning(entry.warning, exc_info=True)
            flat = compile_material(None, compiled.fallback)
            entry.shader, entry.material = _create(flat, raw, emission), flat
        entry.uniforms = frozenset([name for _, name in PUSH_CONSTANTS] + list(_samplers(entry.material)))
    except BaseException:
        with _LOCK:
            if _SHADERS.get(key) is entry:
                del _SHADERS[key]
        raise
    finally:
        entry.ready.set()
    return entry


def _bind(entry, values, samplers):
    """Set a draw's uniforms (``values``: push constants, ``samplers``: textures). A name the shader
    does not declare is a bug of ours and raises; a declared one that the GLSL compiler dropped,
    being unused in this variant, is skipped."""
    for name, value in (*values.items(), *samplers.items()):
        if name not in entry.uniforms:
            raise ValueError(f"the raster shader declares no uniform {name!r}")
        try:
            (entry.shader.uniform_sampler if name in samplers else entry.shader.uniform_float)(name, value)
        except ValueError:          # declared, compiled out of this variant
            pass


def _create(compiled, raw, emission=False):
    """Compile the raster shader of one material (the toolbox, its generated function, main);
    ``emission`` only for the first pass (``raw`` writes the emission among its own targets)."""
    import gpu
    from . import textures
    iface = gpu.types.GPUStageInterfaceInfo(f"vsgl_raster_iface{int(raw)}{int(emission)}")
    iface.smooth("VEC3", "v_pos")
    iface.smooth("VEC3", "v_nor")
    iface.smooth("VEC2", "v_uv0")
    iface.smooth("VEC2", "v_uv1")
    iface.smooth("VEC4", "v_col0")
    iface.smooth("VEC4", "v_col1")
    iface.smooth("VEC4", "v_tan")
    iface.flat("VEC2", "v_obj")           # (object-table row, ray-visibility bits)
    info = gpu.types.GPUShaderCreateInfo()
    for kind, name in PUSH_CONSTANTS:
        info.push_constant(kind, name)
    for i, name in enumerate(_samplers(compiled)):
        info.sampler(i, "FLOAT_2D", name)
    for i, (name, kind) in enumerate(ATTRIBUTES):
        info.vertex_in(i, kind, name)
    info.vertex_out(iface)
    outs = ("out_pos",) + (("out_m0", "out_m1", "out_m2", "out_m3", "out_emit") if raw
                           else ("out_nor", "out_albedo", "out_spec", "out_fres")
                           + (("out_emit",) if emission else ()))
    for i, name in enumerate(outs):
        info.fragment_out(i, "VEC4", name)
    info.define("MATERIAL_TARGETS", "1" if raw else "0")
    info.define("EMISSION_TARGET", "1" if emission else "0")
    info.define("OBJECT_TEXELS", str(OBJECT_TEXELS))
    info.vertex_source(_VERT)
    info.fragment_source(textures.shader_source("fresnel.glsl", "principled.glsl", *libraries(compiled.source))
                         + compiled.source + _FRAG)
    return gpu.shader.create_from_info(info)


#: the GLSL of every node handler (scene/nodes), in dependency order
NODE_LIBRARIES = ("node_common.glsl", "node_color.glsl", "node_texture.glsl", "node_image.glsl", "node_vector.glsl")
_DEFINED = {}


def libraries(source):
    """The node libraries a generated source needs: node_common, and every library defining a
    function the source — or a library already needed — calls (llvmpipe's compile time grows with
    the source it parses: a material of constants compiles 3× faster without the texture and colour
    libraries)."""
    import re

    from .textures import shader_source
    if not _DEFINED:
        for name in NODE_LIBRARIES:
            text = shader_source(name)
            _DEFINED[name] = (set(re.findall(r"^\w+\s+(node_\w+)\s*\(", text, re.M)), text)
    need = {NODE_LIBRARIES[0]}
    grown = True
    while grown:
        grown = False
        text = source + "".join(_DEFINED[n][1] for n in need)
        for name in NODE_LIBRARIES:
            if name not in need and any(f in text for f in _DEFINED[name][0]):
                need.add(name)
                grown = True
    return [n for n in NODE_LIBRARIES if n in need]


def _image_texture(geometry, key):
    """The GPU texture of one material image, uploaded once per frame (a 1×1 white when absent)."""
    cache = geometry.setdefault("gpu_images", {})
    if key not in cache:
        px = geometry.get("images", {}).get(key)
        if px is None:
            px = np.ones((1, 1, 4), np.float32)
        h, w = px.shape[:2]
        cache[key] = upload(px, w, h)
    return cache[key]


def _object_texture(geometry):
    cache = geometry.setdefault("gpu_images", {})
    if "__objects__" not in cache:
        table = geometry.get("objects")
        if table is None or not len(table):
            table = np.zeros((1, TABLE_TEXELS, 4), np.float32)
        cache["__objects__"] = upload(table, table.shape[1], table.shape[0])
    return cache["__objects__"]


def _vertex_buffer(mesh):
    """The mesh's GPU vertex buffer (pos, nor and its attribute slots), made once and kept on
    the mesh (scene/cache.MeshData.gpu) for every frame and view that draws it."""
    import gpu
    if "vbo" not in mesh.gpu:
        fmt = gpu.types.GPUVertFormat()
        arrays = {"pos": mesh.co, "nor": mesh.nor, **mesh.attributes}
        for name, kind in ATTRIBUTES:
            if name in arrays:
                fmt.attr_add(id=name, comp_type="F32", len=int(kind[-1]), fetch_mode="FLOAT")
        vbo = gpu.types.GPUVertBuf(fmt, len(mesh.co))
        for name, _ in ATTRIBUTES:
            if name in arrays:
                vbo.attr_fill(name, np.ascontiguousarray(arrays[name], np.float32))
        mesh.gpu["vbo"] = vbo
    return mesh.gpu["vbo"]


def _batch(draw):
    """The GPUBatch of one draw: a slot's index range of its mesh (kept on the mesh), or a
    subset's own triangles (``tris``, made for this draw only)."""
    import gpu
    mesh = draw["mesh"]
    if draw.get("tris") is not None:
        return gpu.types.GPUBatch(type="TRIS", buf=_vertex_buffer(mesh),
                                  elem=gpu.types.GPUIndexBuf(type="TRIS", seq=draw["tris"]))
    key = ("slot", draw["slot"])
    if key not in mesh.gpu:
        a, b = draw["range"]
        ibo = gpu.types.GPUIndexBuf(type="TRIS", seq=mesh.tris[a:b])
        mesh.gpu[key] = gpu.types.GPUBatch(type="TRIS", buf=_vertex_buffer(mesh), elem=ibo)
    return mesh.gpu[key]


def upload_geometry(geometry):
    """Make the GPU buffers of every draw now (what a cold frame uploads; a warm one finds them),
    and start the frame's ``geometry["warnings"]`` with the fallbacks already known among its
    materials (:func:`rasterize` adds those it meets): a warm frame that rasterizes no view of a
    material still says it renders flat."""
    for draw in geometry["draws"]:
        if draw.get("tris") is None:
            _batch(draw)
    keys = {draw["material"].key for draw in geometry["draws"]}
    with _LOCK:
        known = {entry.warning for key, entry in _SHADERS.items() if key[0] in keys and entry.warning}
    geometry["warnings"] = sorted(known)


def rasterize(geometry, view_proj, width, height, eye, eye_axis, ortho=False, read=True, rsm=None,
              material=False, receiver_class=0, emission=False):
    """Draw ``geometry`` (frame/drawlist.geometry) with ``view_proj``.

    ``rsm``: None for the camera, else the (diffuse, glossy) factors of the face's light (an RSM
    face writes texel weights) — and only the texels of objects whose diffuse/glossy ray
    visibility bits equal ``receiver_class`` are covered (position w = 0.25 on the others' surfaces:
    they still cast shadows). ``material``: also the raw-input targets; ``emission`` (without
    ``material``): the first pass also writes the ``emission`` target.

    Vertices are placed by their instance's object → frame-local matrix (``view_proj`` includes
    the translation to the local origin); the returned positions are in the same local frame, as is ``eye`` (camera or light position);
    ``eye_axis`` is the viewing direction, used for the direction to the eye when ``ortho``.
    Returns a dict with ``textures`` (name → GPUTexture, names in :data:`TARGETS`) and, when
    ``read``, the (h·w, 4) float32 arrays of every target plus the boolean ``covered`` mask. A
    material drawn with its flat fallback (:func:`_shader`) adds its warning to
    ``geometry["warnings"]`` (shared with the subsets made after :func:`upload_geometry`).
    """
    import gpu
    from mathutils import Matrix

    from .principled import lut_texture
    lut = geometry.setdefault("gpu_images", {}).get("__lut__")
    if lut is None:
        lut = geometry["gpu_images"]["__lut__"] = lut_texture()
    # a framebuffer takes at most 6 colour targets: the raw inputs are a second pass of their own
    emission = emission and not material
    passes = [(False, TARGETS + (("emission",) if emission else ()))] + ([(True, MATERIAL_TARGETS)] if material else [])
    objects = _object_texture(geometry)
    origin = (*map(float, geometry.get("origin", (0.0, 0.0, 0.0))), 0.0)
    warnings = geometry.setdefault("warnings", [])
    names, targets = [], []
    for raw, pass_names in passes:
        pass_targets = [gpu.types.GPUTexture((width, height), format="RGBA32F")
                        for _ in ((None,) if raw else ()) + pass_names]
        depth = gpu.types.GPUTexture((width, height), format="DEPTH_COMPONENT32F")
        fb = gpu.types.GPUFrameBuffer(color_slots=pass_targets, depth_slot=depth)
        with fb.bind():
            fb.clear(color=(0.0, 0.0, 0.0, 0.0), depth=1.0)
            if geometry["draws"]:
                gpu.state.depth_test_set("LESS")
                gpu.state.depth_mask_set(True)
                gpu.state.face_culling_set("NONE")
                for draw in geometry["draws"]:
                    entry = _shader(draw["material"], raw, emission and not raw)
                    if entry.warning and entry.warning not in warnings:
                        warnings.append(entry.warning)
                    batch = _batch(draw)
                    entry.shader.bind()
                    values = {"view_proj": Matrix(np.asarray(view_proj, np.float64).tolist()),
                              "eye": (*map(float, eye), 1.0 if ortho else 0.0),
                              "eye_axis": (*map(float, eye_axis), 0.0),
                              "flags": (float(draw["base"]), 0.0 if rsm is None else 1.0 + receiver_class,
                                        *map(float, rsm if rsm is not None else (1.0, 1.0))),
                              "origin": origin}
                    samplers = {"lut": lut, "objects": objects}
                    for i, ref in enumerate(entry.material.needs.images):     # none for a fallback
                        samplers[f"img{i}"] = _image_texture(geometry, ref.key)
                    _bind(entry, values, samplers)
                    batch.draw_instanced(entry.shader, instance_start=0, instance_count=draw["count"])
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
