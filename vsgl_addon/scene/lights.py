"""Blender lights → plain dicts with radiometric quantities (core conventions, blender-5.md §7).

Point and spot: radiant intensity ``I = P/(4π)·colour`` W/sr (the spot is not renormalised by its
cone); sun: irradiance ``S·colour`` W/m². The colour is Cycles' strength colour (principled.md §5,
``blender/light.cpp``): ``color × temperature_color (if use_temperature) × 2^exposure``. Area:
radiance ``L = P·colour/(π·A)`` (``normalize`` off: ``P·colour/π``), A = su·sv or π/4·su·sv for a
disk or ellipse, the sizes scaled by the object's X and Y axes (Cycles ``light.cpp``,
principled.md §5); one-sided along −Z, with Cycles' spread. Its direct light stays EEVEE's.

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
        elif data.type == "AREA":
            entry.update(area_light(data, m))
            entry["radiance"] = float(data.energy) * color / (np.pi * (entry["area"] if data.normalize else 1.0))
        else:
            entry["intensity"] = float(data.energy) / (4.0 * np.pi) * color
        if data.type == "SPOT":
            entry["spot_size"] = float(data.spot_size)
            entry["spot_blend"] = float(data.spot_blend)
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
    return lights, warnings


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
