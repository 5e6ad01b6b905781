"""Materials → compiled node trees (scene/nodes): one :class:`nodes.CompiledMaterial` per unique
material of the frame, its GLSL evaluated by the raster for the camera G-buffer and every RSM
face. A material without a node tree uses its viewport colour, metallic and roughness. Nodes the
compiler does not evaluate use their socket defaults, and every material where that happened is
named, with the node types, in one warning.
"""
from __future__ import annotations

from .nodes import compile_material
from .nodes.compiler import lit, vec3

#: the surface of a face without a material (Blender's default: a grey Principled BSDF)
DEFAULT_SURFACE = "bsdf_plain(vec3(0.8), 0.0, 0.5, 1.5, vec3(1.0), vec3(0.0))"


def viewport_surface(material):
    """The Bsdf of a material without nodes: its viewport display colour, metallic and roughness."""
    if material is None:
        return DEFAULT_SURFACE
    return (f"bsdf_plain({vec3(material.diffuse_color[:3])}, {lit(material.metallic)}, {lit(material.roughness)}, "
            "1.5, vec3(1.0), vec3(0.0))")


def compile_one(material):
    """The CompiledMaterial of one material (None: faces without one); its fallback, should the
    generated shader not compile, is the flat socket values."""
    return compile_material(material, viewport_surface(material), flat_surface(material))


def material_warnings(materials, compiled):
    """At most two warnings: the nodes left at their defaults, and the approximations, each naming
    its materials."""
    warnings = []
    unknown = sorted(f"{m.name} ({', '.join(c.unknown)})" for m, c in zip(materials, compiled)
                     if m is not None and c.unknown)
    if unknown:
        warnings.append("VSGL does not evaluate these nodes and uses their socket defaults: " + "; ".join(unknown))
    approx = sorted(f"{m.name}: {', '.join(c.warnings)}" for m, c in zip(materials, compiled)
                    if m is not None and c.warnings)
    if approx:
        warnings.append("VSGL approximates: " + "; ".join(approx))
    return warnings


def flat_surface(material):
    """The Bsdf the renderer used before node trees were compiled: the socket values of the
    material's Principled BSDF, links ignored (else its viewport colour). The baseline of
    bench/node_materials.py's accuracy and cost comparison."""
    tree = getattr(material, "node_tree", None) if material is not None else None
    node = None
    if tree is not None:
        node = next((n for n in tree.nodes if n.bl_idname == "ShaderNodeBsdfPrincipled"), None)
    if node is None:
        return viewport_surface(material)

    def v(name):
        x = node.inputs[name].default_value
        return vec3(x) if hasattr(x, "__len__") else lit(x)
    return (f"bsdf_principled({v('Base Color')}, {v('Metallic')}, {v('Roughness')}, {v('IOR')}, "
            f"{v('Specular IOR Level')}, {v('Specular Tint')}, {v('Coat Weight')}, {v('Coat Roughness')}, "
            f"{v('Coat IOR')}, {v('Coat Tint')}, vec3(0.0))")

