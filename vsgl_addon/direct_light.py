"""The frame's lights as direct-light samples and its RSM faces as their shadow maps (plain data
for core/direct.py and gpu/direct.py).

Point, spot and sun lights are one sample each. An area emitter (an area light or an emissive
patch, emitters.py) is cut into its pieces, and each piece into ``side × side`` elements on a grid
of its rectangle (core.lights.rectangle_half_sides), so a big light gives soft light and
highlights of its shape; an element is shadowed through its piece's faces (rasterized from the
piece's eye). The world's suns are not direct samples: the world lights receivers as ambient light
(core/direct.ambient). A light with shadows off (Blender's ``use_shadow``) gets no shadow faces.
A face rasterized once per receiver class is one shadow map.
"""
from __future__ import annotations

import numpy as np

from .core import lights as core_lights
from .core.direct import ELEMENT, POINT, SUN, Samples, ShadowFaces
from .light_views import emitter_frame


def shadow_faces(faces):
    """The indices of ``faces`` that serve as shadow maps — one per (light, piece, view) — and, per
    light and piece, the range of those among them: ``(indices, {(id(light), id(piece)): (first,
    count)})``."""
    picked, ranges, seen = [], {}, set()
    for i, f in enumerate(faces):
        light = f["light"]
        if light.get("world"):
            continue
        key = (id(light), id(f.get("piece")))
        view = (key, np.asarray(f["view_proj"]).tobytes())
        if view in seen:
            continue
        seen.add(view)
        first, count = ranges.get(key, (len(picked), 0))
        if count and first + count != len(picked):     # faces of one light are contiguous
            raise ValueError("RSM faces of one light are not contiguous")
        ranges[key] = (first, count + 1)
        picked.append(i)
    return picked, ranges


def shadow_maps(faces, picked, depth):
    """:class:`core.direct.ShadowFaces` of the picked faces with their depths (tile textures)."""
    n = len(picked)
    vp = np.zeros((n, 4, 4))
    eye, axis = np.zeros((n, 3)), np.zeros((n, 3))
    texel, ortho, front = np.zeros(n), np.zeros(n, bool), np.zeros(n, bool)
    for j, i in enumerate(picked):
        f = faces[i]
        vp[j] = f["view_proj"]
        eye[j] = f["eye"]
        axis[j] = f["axis"]
        ortho[j] = f["ortho"]
        front[j] = f.get("front_half", False)
        if f["ortho"]:
            texel[j] = 2.0 * f["radius"] * f["window"] / f["resolution"]
        else:
            texel[j] = 2.0 * np.tan(0.5 * f["fov"]) * f["window"] / f["resolution"]
    return ShadowFaces(vp, eye, ortho, axis, texel, front, list(depth))


def samples(lights, ranges, origin, side):
    """:class:`core.direct.Samples` of the lights (module docstring), frame-local; ``ranges`` from
    :func:`shadow_faces`, ``side`` the elements per side of each area piece."""
    rows = []
    for light in lights:
        if light.get("world"):
            continue
        comp = light.get("components", (1.0, 1.0))
        shadowed = light.get("shadow", True)

        def faces_of(piece=None):
            first, count = ranges.get((id(light), id(piece)), (0, 0))
            return (first, count if shadowed else 0)
        if light["type"] == "SUN":
            rows.append({"kind": SUN, "axis": light["axis"], "power": light["irradiance"], "components": comp,
                         "faces": faces_of()})
        elif light["type"] in ("POINT", "SPOT"):
            row = {"kind": POINT, "position": np.asarray(light["position"], float) - origin, "axis": light["axis"],
                   "power": light["intensity"], "components": comp, "faces": faces_of()}
            if light["type"] == "SPOT":
                cos_half = np.cos(0.5 * light["spot_size"])
                row["cone"] = (cos_half, max((1.0 - cos_half) * light["spot_blend"], 1e-8))
            rows.append(row)
        else:
            right, up = emitter_frame(light)
            su, sv = light["size"]
            aspect = max(su, 1e-9) / max(sv, 1e-9)
            norm = core_lights.spread_normalization(light.get("spread", np.pi))
            cone = (0.0, 0.0) if norm is None else norm
            t = (np.arange(side) + 0.5) / side - 0.5
            for piece in light["pieces"]:
                hu, hv = core_lights.rectangle_half_sides(piece["area"], aspect)
                centre = np.asarray(piece["position"], float) - origin
                power = np.asarray(piece["radiance_area"], float) / (side * side)
                for a in t:
                    for b in t:
                        rows.append({"kind": ELEMENT, "position": centre + 2.0 * (a * hu * right + b * hv * up),
                                     "axis": light["axis"], "power": power, "cone": cone,
                                     "area": piece["area"] / (side * side), "components": comp,
                                     "faces": faces_of(piece)})
    return Samples.of(rows)
