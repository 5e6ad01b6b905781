"""Principled BSDF sockets → the VSGL material table: one row of Principled inputs per material
(:class:`core.principled.Principled`, packed as the raster's vertex attributes), evaluated as
Cycles evaluates them by core/principled and its GLSL twin. An Image Texture node
feeding Base Color (its Color) or Roughness (Color as luminance, or Alpha) is sampled in the raster
shader (:class:`TextureRef`); inputs driven by any other node use the socket's default value, and
every such material is named in one warning.
"""
from __future__ import annotations

import numpy as np

from ..core import principled

DEFAULT = {"albedo": (0.8, 0.8, 0.8), "specular": (0.04, 0.04, 0.04), "roughness": 0.5}


def _principled(material):
    tree = getattr(material, "node_tree", None)
    if tree is None:
        return None
    outputs = [n for n in tree.nodes if n.type == "OUTPUT_MATERIAL" and n.is_active_output]
    for out in outputs:
        link = out.inputs["Surface"].links
        if link and link[0].from_node.type == "BSDF_PRINCIPLED":
            return link[0].from_node
    for n in tree.nodes:
        if n.type == "BSDF_PRINCIPLED":
            return n
    return None


#: Rec. 709 luminance: Blender's implicit colour → float socket conversion in scene-linear sRGB
LUMINANCE = (0.2126, 0.7152, 0.0722)


class TextureRef:
    """An Image Texture node feeding a Principled input: the image, the output used and the UV map
    (None = the mesh's active render UV map)."""

    def __init__(self, image, output, uv_map):
        self.image, self.output, self.uv_map = image, output, uv_map

    @property
    def key(self):
        return (self.image.name, self.output)


def _image_link(sock):
    """TextureRef if ``sock`` is fed straight by an Image Texture node (optionally through a UV
    Map node), else None."""
    link = sock.links[0]
    node = link.from_node
    if node.type != "TEX_IMAGE" or node.image is None or link.from_socket.name not in ("Color", "Alpha"):
        return None
    uv_map = None
    vec = node.inputs.get("Vector")
    if vec is not None and vec.is_linked:
        src = vec.links[0].from_node
        if src.type != "UVMAP":
            return None
        uv_map = src.uv_map or None
    return TextureRef(node.image, link.from_socket.name, uv_map)


#: Principled inputs VSGL does not model; a material using them is named in a warning
UNMODELLED = (("Transmission Weight", 0.0), ("Subsurface Weight", 0.0), ("Sheen Weight", 0.0))


def principled_parameters(material):
    """Parameters of one material: dict with the Principled inputs of
    :class:`core.principled.Principled` (``inputs``: base, metallic, roughness, ior (adjusted by
    Specular IOR Level), tint, coat weight/roughness/ior/tint), the TextureRefs
    ``base_tex``/``rough_tex`` (or None), ``exact`` (False on any fallback) and ``unmodelled``
    (the names of non-zero inputs VSGL ignores)."""
    base = np.array(DEFAULT["albedo"], float)
    out = {"inputs": _inputs(base, 0.0, DEFAULT["roughness"], 0.5, 1.5, (1.0, 1.0, 1.0), 0.0, 0.03, 1.5,
                             (1.0, 1.0, 1.0)),
           "base_tex": None, "rough_tex": None, "exact": True, "unmodelled": ()}
    if material is None:
        return out
    node = _principled(material)
    if node is None:
        out["inputs"] = _inputs(np.array(material.diffuse_color[:3], float), 0.0, float(material.roughness),
                                0.5, 1.5, (1.0, 1.0, 1.0), 0.0, 0.03, 1.5, (1.0, 1.0, 1.0))
        out["exact"] = False
        return out
    exact = True
    textures = {}

    def value(name, default):
        nonlocal exact
        sock = node.inputs.get(name)
        if sock is None:
            return default
        if sock.is_linked:
            ref = _image_link(sock) if name in ("Base Color", "Roughness") else None
            if ref is None:
                exact = False
            else:
                textures[name] = ref
        v = sock.default_value
        return tuple(v) if hasattr(v, "__len__") else float(v)

    out["inputs"] = _inputs(np.array(value("Base Color", (0.8, 0.8, 0.8, 1.0))[:3], float),
                            value("Metallic", 0.0), value("Roughness", 0.5), value("Specular IOR Level", 0.5),
                            value("IOR", 1.5), value("Specular Tint", (1.0, 1.0, 1.0, 1.0))[:3],
                            value("Coat Weight", 0.0), value("Coat Roughness", 0.03), value("Coat IOR", 1.5),
                            value("Coat Tint", (1.0, 1.0, 1.0, 1.0))[:3])
    out.update(base_tex=textures.get("Base Color"), rough_tex=textures.get("Roughness"), exact=exact,
               unmodelled=tuple(n for n, zero in UNMODELLED if float(value(n, zero)) > zero))
    return out


def _inputs(base, metallic, roughness, level, ior, tint, coat_weight, coat_roughness, coat_ior, coat_tint):
    """One material's row of :class:`core.principled.Principled` inputs (clamped as Cycles
    clamps them; the dielectric IOR adjusted by Specular IOR Level, closure.h 411–420)."""
    return {"base": tuple(np.maximum(base, 0.0)), "metallic": float(np.clip(metallic, 0, 1)),
            "roughness": float(np.clip(roughness, 0, 1)),
            "ior": float(principled.adjusted_ior(max(float(ior), 1.0), float(level))),
            "tint": tuple(np.maximum(np.asarray(tint, float), 0.0)),
            "coat_weight": float(np.clip(coat_weight, 0, 1)), "coat_roughness": float(np.clip(coat_roughness, 0, 1)),
            "coat_ior": float(max(coat_ior, 1.0)), "coat_tint": tuple(np.maximum(np.asarray(coat_tint, float), 0.0))}


def material_table(materials):
    """Unique materials → (table of arrays and per-row parameters, index_of(material), warnings)."""
    uniq = []
    for m in materials:
        if m not in uniq:
            uniq.append(m)
    if None not in uniq:
        uniq.insert(0, None)
    rows = [principled_parameters(m) for m in uniq]
    packed = principled.Principled(**{f: np.array([r["inputs"][f] for r in rows], float)
                                      for f in principled.FIELDS}).packed()
    table = {"packed": packed, "params": rows}
    approx = sorted(m.name for m, r in zip(uniq, rows) if m is not None and not r["exact"])
    warnings = []
    if approx:
        warnings.append("VSGL reads Principled BSDF socket values and Image Textures on Base Color/"
                        "Roughness only; using the socket values (or the viewport colour) for: "
                        + ", ".join(approx))
    ignored = sorted(f"{m.name} ({', '.join(r['unmodelled'])})" for m, r in zip(uniq, rows)
                     if m is not None and r["unmodelled"])
    if ignored:
        warnings.append("VSGL does not model Principled transmission, subsurface or sheen; ignored for: "
                        + ", ".join(ignored))

    def index_of(m):
        return uniq.index(m)
    return table, index_of, warnings
