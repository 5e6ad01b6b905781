"""Blender lights → plain dicts with radiometric quantities (core conventions, blender-5.md §7).

Point and spot: radiant intensity ``I = P/(4π)·colour`` W/sr (the spot is not renormalised by its
cone); sun: irradiance ``S·colour`` W/m². The colour is Cycles' strength colour (principled.md §5,
``blender/light.cpp``): ``color × temperature_color (if use_temperature) × 2^exposure``. Area lights
are not VSGL casters yet: they are skipped with a warning (their direct light still comes from
EEVEE).

Ray visibility, as Cycles applies it to next-event estimation (``light_object_shader_flags``,
``_surface_shader_exclude``): a light invisible to diffuse rays lights no diffuse closure, one
invisible to glossy rays no glossy closure — so an RSM texel's diffuse or glossy VPL component
gets no flux from it (``components``: diffuse, glossy factors 0/1).
"""
from __future__ import annotations

import numpy as np

SUPPORTED = {"SPOT", "POINT", "SUN"}


def light_colour(data):
    """Cycles' strength per watt: ``color · temperature_color · 2^exposure`` (blender/light.cpp)."""
    color = np.array(data.color[:3], float)
    if getattr(data, "use_temperature", False):
        color = color * np.array(data.temperature_color[:3], float)
    return color * 2.0 ** float(getattr(data, "exposure", 0.0))


def export_lights(depsgraph):
    lights, skipped = [], []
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
        color = light_colour(data)
        entry = {"name": obj.name, "type": data.type, "position": m[:3, 3].copy(), "axis": axis,
                 "up": m[:3, 1] / max(np.linalg.norm(m[:3, 1]), 1e-30)}
        if data.type == "SUN":
            entry["irradiance"] = float(data.energy) * color
        else:
            entry["intensity"] = float(data.energy) / (4.0 * np.pi) * color
        if data.type == "SPOT":
            entry["spot_size"] = float(data.spot_size)
            entry["spot_blend"] = float(data.spot_blend)
        entry["components"] = (float(obj.visible_diffuse), float(obj.visible_glossy))
        if np.all(entry.get("intensity", entry.get("irradiance")) <= 0) or not any(entry["components"]):
            continue
        lights.append(entry)
    warnings = []
    if skipped:
        warnings.append("VSGL indirect light is cast by spot, point and sun lights only; skipped: "
                        + ", ".join(skipped))
    return lights, warnings
