"""A material's node tree → one GLSL function ``Bsdf vsgl_material()`` (the raster's material).

The walk starts at the socket feeding the active Material Output's Surface and emits one
statement per reachable node output, in dependency order (each output once: a value used twice
is computed once). Reroutes are followed, muted nodes pass their internal links through, node
groups are inlined with their Group Input sockets bound to the caller's expressions.

Socket values have two GLSL types: ``float`` (VALUE, INT, BOOLEAN) and ``vec3`` (RGBA, VECTOR;
the colour's alpha is not carried — the Image Texture's Alpha is an output of its own), and
SHADER is the ``Bsdf`` struct of ``shaders/node_common.glsl``. Between types Blender's implicit
conversions apply (Cycles ``svm_node_convert``): colour → float is the Rec. 709 luminance, vector
→ float the mean of the components, float → colour/vector is (f, f, f).

A node type without a handler (``registry.HANDLERS``) gives every output its default (0, or the
Bsdf of the socket's default material for a shader) and one warning naming the material and the
node type. The generated source, with the images and attributes it needs, is the cache key of
the compiled shader (gpu/raster.py): a tree that did not change is never recompiled.
"""
from __future__ import annotations

import hashlib
import math
from dataclasses import dataclass, field

from . import registry

#: socket type → GLSL type of its value
GLSL_TYPE = {"VALUE": "float", "INT": "float", "BOOLEAN": "float", "RGBA": "vec3", "VECTOR": "vec3",
             "SHADER": "Bsdf"}

#: at most this many UV maps / colour attributes per material (vertex attribute slots uv0, uv1,
#: col0, col1); a material asking for more reads the first one and is warned about
SLOTS = 2
#: image samplers per material (img0 … img7)
MAX_IMAGES = 8


def lit(v):
    """GLSL literal of a float (finite; ±inf and NaN become ±1e30 / 0)."""
    v = float(v)
    if math.isnan(v):
        v = 0.0
    v = max(-1e30, min(1e30, v))
    s = repr(v)
    return s if ("e" in s or "." in s) else s + ".0"


def vec3(v):
    v = list(v)[:3] + [0.0] * max(0, 3 - len(list(v)))
    return f"vec3({lit(v[0])}, {lit(v[1])}, {lit(v[2])})"


def convert(expr, src, dst, kind="RGBA"):
    """``expr`` of GLSL type ``src`` (from a socket of type ``kind``) as ``dst`` (Blender's
    implicit socket conversions)."""
    if src == dst or dst is None:
        return expr
    if src == "float" and dst == "vec3":
        return f"vec3({expr})"
    if src == "vec3" and dst == "float":
        return f"node_vector_mean({expr})" if kind == "VECTOR" else f"node_luminance({expr})"
    if dst == "Bsdf":          # a value plugged into a shader socket: Cycles makes it an emission
        return f"bsdf_emission({expr if src == 'vec3' else f'vec3({expr})'}, 1.0)"
    if src == "Bsdf":          # a shader plugged into a value socket: Blender gives 0
        return "0.0" if dst == "float" else "vec3(0.0)"
    return expr


@dataclass
class Needs:
    """What a material reads besides its constants: named UV maps and colour attributes (None =
    the mesh's active render one) in slot order, the UV map of its tangent space (normal maps),
    and its images in sampler order (ImageRef)."""
    uv: list = field(default_factory=list)
    color: list = field(default_factory=list)
    tangent: object = False          # False: none; None: the active render UV map; else a name
    images: list = field(default_factory=list)


@dataclass
class CompiledMaterial:
    #: the material's name (None: faces without one)
    name: str | None
    source: str
    needs: Needs
    #: approximations made, as sentences
    warnings: list
    #: node types (and modes) not evaluated: their outputs are defaults
    unknown: list = field(default_factory=list)
    #: the Bsdf GLSL of the material without its nodes (used if the generated shader fails)
    fallback: str = "bsdf_none()"

    @property
    def key(self):
        return hashlib.sha1(self.source.encode()).hexdigest()

    @property
    def emits(self):
        """Whether the material can emit light (an Emission closure or a Principled emission that
        is not constant zero): its faces are candidates for emissive patches (frame/emitters.py)."""
        return "bsdf_emission(" in self.source or ".emission = " in self.source


class Context:
    """The state of one material's compilation; handlers call its methods (registry.py)."""

    def __init__(self, material):
        self.material = material
        self.lines = []
        #: (scope, node name) → {output identifier: expr} of every node emitted (:meth:`scope`)
        self.values = {}
        self.counter = 0
        self.needs = Needs()
        self.warned = set()
        self.warnings = []
        self.unknown = []
        #: (group node path key, {group input identifier: (expr, type, kind)}, group node)
        self.frames = [(None, None, None)]
        #: the bump offsets the current statements are evaluated at (() = the shading point)
        self.offset = ()

    # ---- emitting ------------------------------------------------------------------------
    def var(self, gtype, expr):
        """Declare ``gtype tN = expr;`` and return ``tN``."""
        self.counter += 1
        name = f"t{self.counter}"
        self.lines.append(f"  {gtype} {name} = {expr};")
        return name

    def line(self, stmt):
        self.lines.append("  " + stmt)

    def warn(self, text):
        if text not in self.warned:
            self.warned.add(text)
            self.warnings.append(text)

    def unsupported_node(self, node, what=None):
        """A node (or one mode of it) that is not evaluated: its outputs are defaults."""
        name = f"{node.bl_idname}{' (' + what + ')' if what else ''}"
        if name not in self.unknown:
            self.unknown.append(name)

    # ---- attributes ------------------------------------------------------------------------
    def _slot(self, kind, name):
        names = getattr(self.needs, kind)
        if name not in names:
            if len(names) >= SLOTS:
                self.warn(f"more than {SLOTS} {'UV maps' if kind == 'uv' else 'colour attributes'} "
                          f"('{name}' reads '{names[0]}')")
                return 0
            names.append(name)
        return names.index(name)

    def uv(self, name=None):
        """vec3 UV (z = 0) of a UV map (None or '': the active render map)."""
        i = self._slot('uv', name or None)
        return f"vec3(v_uv{i} + g_duv{i}, 0.0)"

    def color_attribute(self, name=None):
        """vec4 of a colour (or generic) attribute (None or '': the active render colour)."""
        i = self._slot('color', name or None)
        return f"(v_col{i} + g_dcol{i})"

    def tangent(self, name=None):
        """vec4 tangent (xyz, bitangent sign) of a UV map's tangent space."""
        name = name or None
        if self.needs.tangent is False:
            self.needs.tangent = name
        elif self.needs.tangent != name:
            self.warn(f"tangent spaces of two UV maps ('{name}' uses '{self.needs.tangent}')")
        return "v_tan"

    def image(self, ref):
        """Sampler name of an image (ImageRef, compared by its key)."""
        keys = [r.key for r in self.needs.images]
        if ref.key in keys:
            return f"img{keys.index(ref.key)}"
        if len(keys) >= MAX_IMAGES:
            self.warn(f"more than {MAX_IMAGES} images")
            return None
        self.needs.images.append(ref)
        return f"img{len(keys)}"

    # ---- inputs ---------------------------------------------------------------------------
    def linked(self, node, ident):
        """Whether input ``ident`` is fed by a node (through reroutes and muted nodes). Emits
        nothing: asking about an input the handler then ignores costs no code."""
        sock = _input(node, ident)
        return sock is not None and sock.is_linked and _follow(sock.links[0]) is not None

    def inp(self, node, ident, want=None):
        """GLSL expression of input ``ident`` (identifier, else name) of ``node``, in the socket's
        own type or ``want``."""
        sock = _input(node, ident)
        if sock is None:
            raise KeyError(f"{node.bl_idname} has no input {ident!r}")
        gtype = GLSL_TYPE.get(sock.type, "float")
        src = _source(self, sock)
        if src is None:
            return convert(default_literal(sock), gtype, want, sock.type)
        expr, stype, kind = src
        return convert(convert(expr, stype, gtype, kind), gtype, want, sock.type)

    def offset_input(self, node, ident, which):
        """Input ``ident`` re-evaluated at an offset shading point (Bump: ``which`` names the
        offset; the caller has moved the geometry globals): its whole subgraph is emitted again."""
        self.offset += (which,)
        try:
            return self.inp(node, ident)
        finally:
            self.offset = self.offset[:-1]

    def scope(self, name):
        """The key of ``name`` (a node, or a group node's frame) in the current group frame and at
        the current bump offset: each (frame, offset) pair evaluates a node once."""
        frame = self.frames[-1][0]
        return ((frame, self.offset) if self.offset else frame, name)

    def default(self, node, ident):
        """The Python value of an input's default (for constant parameters)."""
        v = _input(node, ident).default_value
        return tuple(v) if hasattr(v, "__len__") else float(v)


def default_literal(sock):
    gtype = GLSL_TYPE.get(sock.type, "float")
    if gtype == "Bsdf":
        return "bsdf_none()"
    v = getattr(sock, "default_value", 0.0)
    if gtype == "vec3":
        return vec3(v) if hasattr(v, "__len__") else vec3((v, v, v))
    return lit(v[0] if hasattr(v, "__len__") else v)


def _input(node, ident):
    for s in node.inputs:
        if s.identifier == ident and s.enabled:
            return s
    for s in node.inputs:
        if s.identifier == ident:
            return s
    for s in node.inputs:
        if s.name == ident and s.enabled:
            return s
    return None


def _follow(link):
    """The (node, output socket) at the far end of a link, through reroutes and muted nodes;
    None when it ends nowhere (a muted node without a matching internal link)."""
    seen = 0
    while link is not None and seen < 256:
        seen += 1
        if not link.is_valid or link.is_muted:
            return None
        node, sock = link.from_node, link.from_socket
        if node.type == "REROUTE":
            links = node.inputs[0].links
            link = links[0] if links else None
            continue
        if node.mute:
            through = [il for il in node.internal_links if il.to_socket == sock]
            if not through:
                return None
            links = through[0].from_socket.links
            link = links[0] if links else None
            if link is None:
                return ("DEFAULT", through[0].from_socket)
            continue
        return node, sock
    return None


def _source(ctx, sock):
    """(expr, GLSL type, socket type of the source) feeding an input socket, or None when it is
    unlinked."""
    if not sock.is_linked:
        return None
    got = _follow(sock.links[0])
    if got is None:
        return None
    node, out = got
    if node == "DEFAULT":
        return default_literal(out), GLSL_TYPE.get(out.type, "float"), out.type
    return output_value(ctx, node, out)


def output_value(ctx, node, out):
    """(expr, GLSL type, socket type) of one output of a node, emitting the node on first use."""
    bindings, group = ctx.frames[-1][1:]
    gtype = GLSL_TYPE.get(out.type, "float")
    if node.type == "GROUP_INPUT":
        bound = bindings.get(out.identifier) if bindings else None
        if bound is not None and ctx.offset and group is not None and bound[1] != "Bsdf":
            # at a bump offset the caller's value is re-evaluated there, in the caller's frame
            top = ctx.frames.pop()
            try:
                bound = (ctx.inp(group, out.identifier), bound[1], bound[2])
            finally:
                ctx.frames.append(top)
        return bound if bound is not None else (_zero(gtype), gtype, out.type)
    key = ctx.scope(node.name)
    if key not in ctx.values:
        ctx.values[key] = _emit(ctx, node)
    outs = ctx.values[key]
    return (outs[out.identifier] if out.identifier in outs else _zero(gtype)), gtype, out.type


def _zero(gtype):
    return "bsdf_none()" if gtype == "Bsdf" else ("vec3(0.0)" if gtype == "vec3" else "0.0")


def _emit(ctx, node):
    """{output identifier: expr} of a node (its handler's, a group's, or defaults)."""
    if node.type == "GROUP":
        return _emit_group(ctx, node)
    fn = registry.HANDLERS.get(node.bl_idname) or registry.HANDLERS.get(node.type)
    if fn is not None:
        return fn(ctx, node)
    ctx.unsupported_node(node)
    if any(out.type == "SHADER" for out in node.outputs):
        from .closures import unknown_shader
        return unknown_shader(ctx, node)
    return {}


def _emit_group(ctx, node):
    tree = node.node_tree
    if tree is None:
        return {}
    bindings = {}
    for sock in node.inputs:
        gtype = GLSL_TYPE.get(sock.type, "float")
        # bind the caller's value as a variable, so the group body uses it as often as it likes
        expr = ctx.inp(node, sock.identifier)
        bindings[sock.identifier] = (expr if gtype == "Bsdf" else ctx.var(gtype, expr), gtype, sock.type)
    frame_key = ctx.scope(node.name)
    outputs = [n for n in tree.nodes if n.type == "GROUP_OUTPUT" and n.is_active_output] or \
              [n for n in tree.nodes if n.type == "GROUP_OUTPUT"]
    ctx.frames.append((frame_key, bindings, node))
    try:
        result = {}
        if outputs:
            for sock in outputs[0].inputs:
                if sock.type == "CUSTOM":
                    continue
                gtype = GLSL_TYPE.get(sock.type, "float")
                src = _source(ctx, sock)
                expr = default_literal(sock) if src is None else convert(src[0], src[1], gtype, src[2])
                result[sock.identifier] = expr
    finally:
        ctx.frames.pop()
    # the group node's outputs carry the Group Output's socket identifiers
    return {out.identifier: result[out.identifier] for out in node.outputs if out.identifier in result}


def active_output(tree):
    """The Material Output a render uses: the active one targeting All or Cycles/EEVEE."""
    outs = [n for n in tree.nodes if n.type == "OUTPUT_MATERIAL"]
    for n in outs:
        if n.is_active_output:
            return n
    return outs[0] if outs else None


def compile_material(material, surface, fallback=None):
    """The :class:`CompiledMaterial` of a bpy Material. ``surface``: the Bsdf GLSL expression of
    a material without a node tree or output (its viewport colour and roughness); ``fallback``:
    the one used should the generated shader not compile (default: ``surface``)."""
    ctx = Context(material)
    body = None
    tree = getattr(material, "node_tree", None) if material is not None else None
    if tree is not None:
        out = active_output(tree)
        if out is not None:
            sock = out.inputs.get("Surface")
            src = _source(ctx, sock) if sock is not None else None
            body = "bsdf_none()" if src is None else convert(src[0], src[1], "Bsdf")
    if body is None:
        body = surface
    src = "Bsdf vsgl_material()\n{\n" + "\n".join(ctx.lines) + f"\n  return {body};\n}}\n"
    # what the source does not show but the shader depends on: the images' layouts
    sig = "".join(f"// img{i}: {r.signature}\n" for i, r in enumerate(ctx.needs.images))
    return CompiledMaterial(material.name if material is not None else None, sig + src, ctx.needs,
                            list(ctx.warnings), list(ctx.unknown), surface if fallback is None else fallback)
