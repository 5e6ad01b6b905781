"""Principled BSDF parameters → the VSGL material table (diffuse albedo, specular colour, roughness).

Mapping (Fresnel = 1 in the VSGL model, vsgl-math.md §4.9): the dielectric specular colour is
Blender's F0 ``((ior − 1)/(ior + 1))² · 2·specular_ior_level · specular_tint``, blended to the base
colour by ``metallic``; the diffuse albedo is ``base · (1 − metallic)``. Inputs driven by other
nodes use the socket's default value, and every such material is named in one warning.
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


def principled_parameters(material):
    """(albedo, specular, roughness, exact) of one material; exact is False on any fallback."""
    if material is None:
        return DEFAULT["albedo"], DEFAULT["specular"], DEFAULT["roughness"], True
    node = _principled(material)
    if node is None:
        base = tuple(material.diffuse_color[:3])
        return base, DEFAULT["specular"], float(material.roughness), False
    exact = True

    def value(name, default):
        nonlocal exact
        sock = node.inputs.get(name)
        if sock is None:
            return default
        if sock.is_linked:
            exact = False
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
    return tuple(albedo), tuple(spec), rough, exact


def material_table(materials):
    """Unique materials → (table of arrays, index_of(material), warnings)."""
    uniq = []
    for m in materials:
        if m not in uniq:
            uniq.append(m)
    if None not in uniq:
        uniq.insert(0, None)
    rows = [principled_parameters(m) for m in uniq]
    table = {"albedo": np.array([r[0] for r in rows], float),
             "specular": np.array([r[1] for r in rows], float),
             "roughness": np.array([r[2] for r in rows], float)}
    approx = sorted(m.name for m, r in zip(uniq, rows) if m is not None and not r[3])
    warnings = []
    if approx:
        warnings.append("VSGL reads Principled BSDF socket values only; using them (or the viewport "
                        "colour) for: " + ", ".join(approx))

    def index_of(m):
        return uniq.index(m)
    return table, index_of, warnings
