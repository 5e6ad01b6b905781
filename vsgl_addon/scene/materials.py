"""Principled BSDF parameters → the VSGL material table (diffuse albedo, specular colour, roughness).

Mapping (Fresnel = 1 in the VSGL model, vsgl-math.md §4.9): the dielectric specular colour is
Blender's F0 ``((ior − 1)/(ior + 1))² · 2·specular_ior_level · specular_tint``, blended to the base
colour by ``metallic``; the diffuse albedo is ``base · (1 − metallic)``. An Image Texture node
feeding Base Color (its Color) or Roughness (Color as luminance, or Alpha) is sampled in the raster
shader (:class:`TextureRef`); inputs driven by any other node use the socket's default value, and
every such material is named in one warning.
"""
from __future__ import annotations

import numpy as np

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


def principled_parameters(material):
    """Parameters of one material: dict with albedo, specular, roughness, metallic, f0, the
    TextureRefs ``base_tex``/``rough_tex`` (or None) and ``exact`` (False on any fallback)."""
    out = {"albedo": DEFAULT["albedo"], "specular": DEFAULT["specular"], "roughness": DEFAULT["roughness"],
           "metallic": 0.0, "f0": DEFAULT["specular"], "base_tex": None, "rough_tex": None, "exact": True}
    if material is None:
        return out
    node = _principled(material)
    if node is None:
        out.update(albedo=tuple(material.diffuse_color[:3]), roughness=float(material.roughness), exact=False)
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

    base = np.array(value("Base Color", (0.8, 0.8, 0.8, 1.0))[:3], float)
    metallic = float(np.clip(value("Metallic", 0.0), 0, 1))
    rough = float(np.clip(value("Roughness", 0.5), 0, 1))
    level = float(max(value("Specular IOR Level", 0.5), 0.0))
    tint = np.array(value("Specular Tint", (1.0, 1.0, 1.0, 1.0))[:3], float)
    ior = float(max(value("IOR", 1.5), 1.0))
    f0 = ((ior - 1.0) / (ior + 1.0)) ** 2 * 2.0 * level * tint
    spec = np.clip((1.0 - metallic) * f0 + metallic * base, 0.0, 1.0)
    albedo = np.clip(base * (1.0 - metallic), 0.0, 1.0)
    out.update(albedo=tuple(albedo), specular=tuple(spec), roughness=rough, metallic=metallic,
               f0=tuple(np.clip(f0, 0.0, 1.0)), base_tex=textures.get("Base Color"),
               rough_tex=textures.get("Roughness"), exact=exact)
    return out


def material_table(materials):
    """Unique materials → (table of arrays and per-row parameters, index_of(material), warnings)."""
    uniq = []
    for m in materials:
        if m not in uniq:
            uniq.append(m)
    if None not in uniq:
        uniq.insert(0, None)
    rows = [principled_parameters(m) for m in uniq]
    table = {"albedo": np.array([r["albedo"] for r in rows], float),
             "specular": np.array([r["specular"] for r in rows], float),
             "roughness": np.array([r["roughness"] for r in rows], float),
             "params": rows}
    approx = sorted(m.name for m, r in zip(uniq, rows) if m is not None and not r["exact"])
    warnings = []
    if approx:
        warnings.append("VSGL reads Principled BSDF socket values and Image Textures on Base Color/"
                        "Roughness only; using the socket values (or the viewport colour) for: "
                        + ", ".join(approx))

    def index_of(m):
        return uniq.index(m)
    return table, index_of, warnings
