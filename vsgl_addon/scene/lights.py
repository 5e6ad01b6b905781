"""Blender lights → plain dicts with radiometric quantities (core conventions, blender-5.md §7).

Point and spot: radiant intensity ``I = P/(4π)·colour`` W/sr (the spot is not renormalised by its
cone), from a sphere of ``radius`` (``shadow_soft_size``) or, with ``soft_falloff``, a disk of that
radius facing the receiver (Cycles ``kernel/light/point.h``); sun: irradiance ``S·colour`` W/m².
The colour is Cycles' strength colour (principled.md §5, ``blender/light.cpp``):
``color × temperature_color (if use_temperature) × 2^exposure``. Area:
radiance ``L = P·colour/(π·A)`` (``normalize`` off: ``P·colour/π``), A = su·sv or π/4·su·sv for a
disk or ellipse, the sizes scaled by the object's X and Y axes (Cycles ``light.cpp``,
principled.md §5); one-sided along −Z, with Cycles' spread. Its direct light stays EEVEE's.

A light's node tree (``use_nodes`` and ``node_tree``, as Cycles reads them: ``blender/shader.cpp``
``sync_lights`` builds the light's shader from the tree only when both are set, else an Emission of
Strength 1 and white) scales the colour by its emission: :func:`node_tree_factor` evaluates it where
it is constant. EEVEE ignores light node trees.

Ray visibility, as Cycles applies it to next-event estimation (``light_object_shader_flags``,
``_surface_shader_exclude``): a light invisible to diffuse rays lights no diffuse closure, one
invisible to glossy rays no glossy closure — so an RSM texel's diffuse or glossy VPL component
gets no flux from it (``components``: diffuse, glossy factors 0/1).
"""
from __future__ import annotations

import numpy as np

SUPPORTED = {"SPOT", "POINT", "SUN", "AREA"}


def light_colour(data):
    """Cycles' strength per watt: ``color · temperature_color · 2^exposure`` (blender/light.cpp)."""
    color = np.array(data.color[:3], float)
    if getattr(data, "use_temperature", False):
        color = color * np.array(data.temperature_color[:3], float)
    return color * 2.0 ** float(getattr(data, "exposure", 0.0))


def light_output(tree):
    """The Light Output Cycles renders: the active one of those for All or Cycles, else the first."""
    outs = [n for n in tree.nodes if n.bl_idname == "ShaderNodeOutputLight" and n.target in ("ALL", "CYCLES")]
    return next((n for n in outs if n.is_active_output), outs[0] if outs else None)


def node_tree_factor(data):
    """``(factor RGB, constant)``: what a light's node tree multiplies its strength by, as Cycles'
    shader gives it — Strength·Color of an Emission node into the Light Output's Surface, both
    unlinked; no output, or a Surface fed by nothing, is black (``scene/shader.cpp``: an unconnected
    Surface emits zero), and so is a muted Emission node (it passes nothing through: measured with
    Cycles 5.0.1, a muted Emission leaves its light black). Without nodes (``use_nodes`` off or no
    tree) 1. Anything else (a linked socket, a texture, another node) is not constant here: factor
    1 and ``constant`` False, so the light is lit as if without nodes."""
    one = np.ones(3)
    tree = getattr(data, "node_tree", None)
    if not getattr(data, "use_nodes", False) or tree is None:
        return one, True
    out = light_output(tree)
    links = [k for k in out.inputs["Surface"].links if not k.is_muted] if out is not None else []
    if not links:
        return np.zeros(3), True
    node = links[0].from_node
    if node.mute and not node.internal_links:
        return np.zeros(3), True       # muted with nothing to pass through (an Emission): black in Cycles
    if node.bl_idname != "ShaderNodeEmission" or node.mute:
        return one, False
    color, strength = node.inputs["Color"], node.inputs["Strength"]
    if color.is_linked or strength.is_linked:
        return one, False
    return np.array(color.default_value[:3], float) * float(strength.default_value), True


def export_lights(depsgraph):
    lights, skipped, noded = [], [], []
    for inst in depsgraph.object_instances:
        obj = inst.object
        if obj.type != "LIGHT":
            continue
        data = obj.data
        settings = getattr(data, "vsgl", None)
        if settings is not None and not settings.cast_indirect:
            continue
        if data.type not in SUPPORTED:
            skipped.append(f"{obj.name} ({data.type.lower()})")
            continue
        m = np.array(inst.matrix_world, dtype=np.float64)
        axis = -m[:3, 2]
        axis = axis / max(np.linalg.norm(axis), 1e-30)
        factor, constant = node_tree_factor(data)
        if not constant:
            noded.append(obj.name)
        color = light_colour(data) * factor
        entry = {"name": obj.name, "type": data.type, "position": m[:3, 3].copy(), "axis": axis,
                 "up": m[:3, 1] / max(np.linalg.norm(m[:3, 1]), 1e-30)}
        if data.type == "SUN":
            entry["irradiance"] = float(data.energy) * color
        elif data.type == "AREA":
            entry.update(area_light(data, m))
            entry["radiance"] = float(data.energy) * color / (np.pi * (entry["area"] if data.normalize else 1.0))
        else:
            entry["intensity"] = float(data.energy) / (4.0 * np.pi) * color
        if data.type in ("POINT", "SPOT"):
            # Cycles' sphere (soft falloff off) or facing disk of this radius, not scaled by the object
            entry["radius"] = max(float(getattr(data, "shadow_soft_size", 0.0)), 0.0)
            entry["soft_falloff"] = bool(getattr(data, "use_soft_falloff", True))
        if data.type == "SPOT":
            entry["spot_size"] = float(data.spot_size)
            entry["spot_blend"] = float(data.spot_blend)
        entry["node_factor"] = factor    # what EEVEE, which ignores light nodes, leaves out
        entry["components"] = (float(obj.visible_diffuse), float(obj.visible_glossy))
        entry["shadow"] = bool(getattr(data, "use_shadow", True))   # the VSGL direct path's shadow
        power = entry.get("intensity", entry.get("irradiance", entry.get("radiance")))
        if np.all(power <= 0) or entry.get("area", 1.0) <= 0 or not any(entry["components"]):
            continue
        lights.append(entry)
    warnings = []
    if skipped:
        warnings.append("VSGL indirect light is cast by spot, point, sun and area lights only; skipped: "
                        + ", ".join(skipped))
    if noded:
        warnings.append("VSGL reads a light's node tree only as an Emission node of constant Strength and Color "
                        "into the Light Output; lit as if without nodes: " + ", ".join(noded))
    return lights, warnings


def eevee_node_mismatch(lights):
    """The message for a frame whose direct light is EEVEE's, which ignores light node trees, where a
    light's tree scales it (VSGL's and Cycles' light do follow the tree), else None."""
    names = [e["name"] for e in lights if not np.allclose(e.get("node_factor", 1.0), 1.0)]
    if not names:
        return None
    return ("EEVEE ignores light node trees: the EEVEE twin's direct light from " + ", ".join(names)
            + " is not scaled by its Emission node as Cycles' and VSGL's indirect light are, so direct and "
            "indirect light will not match (Direct Light: VSGL follows the node trees)")


def area_light(data, matrix):
    """Shape, world sizes along the light's X and Y (scaled by the object), its area, the unit X
    and Y axes and the spread of an area light (Cycles ``blender/light.cpp``: DISK has sv = su)."""
    m = np.asarray(matrix, np.float64)
    sx, sy = float(np.linalg.norm(m[:3, 0])), float(np.linalg.norm(m[:3, 1]))
    shape = data.shape
    su = float(data.size) * sx
    sv = (float(data.size_y) if shape in ("RECTANGLE", "ELLIPSE") else float(data.size)) * sy
    area = su * sv * (0.25 * np.pi if shape in ("DISK", "ELLIPSE") else 1.0)
    return {"shape": shape, "size": (su, sv), "area": area, "spread": float(getattr(data, "spread", np.pi)),
            "right": m[:3, 0] / max(sx, 1e-30)}
