"""Blender lights → plain dicts with radiometric quantities (core conventions, blender-5.md §7).

Point and spot: radiant intensity ``I = P/(4π)·colour`` W/sr (the spot is not renormalised by its
cone); sun: irradiance ``S·colour`` W/m². Area lights are not VSGL casters yet: they are skipped
with a warning (their direct light still comes from EEVEE).
"""
from __future__ import annotations

import numpy as np

SUPPORTED = {"SPOT", "POINT", "SUN"}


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
        color = np.array(data.color[:3], float)
        entry = {"name": obj.name, "type": data.type, "position": m[:3, 3].copy(), "axis": axis,
                 "up": m[:3, 1] / max(np.linalg.norm(m[:3, 1]), 1e-30)}
        if data.type == "SUN":
            entry["irradiance"] = float(data.energy) * color
        else:
            entry["intensity"] = float(data.energy) / (4.0 * np.pi) * color
        if data.type == "SPOT":
            entry["spot_size"] = float(data.spot_size)
            entry["spot_blend"] = float(data.spot_blend)
        if np.all(entry.get("intensity", entry.get("irradiance")) <= 0):
            continue
        lights.append(entry)
    warnings = []
    if skipped:
        warnings.append("VSGL indirect light is cast by spot, point and sun lights only; skipped: "
                        + ", ".join(skipped))
    return lights, warnings
