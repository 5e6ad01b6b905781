"""The kinds of VSGL light source, one class each: what a frame asks of a light, in one place.

A light is a plain dict (scene/lights.py, frame/emitters.py: core.lights units); its kind —
:func:`kind_of` — says how it is seen and how it lights:

* ``rsm_faces``: the views its RSM is rasterized from (before fitting, frame/views.py);
* ``texel_flux``: the flux each RSM texel receives and the direction to the light (core.lights);
* ``flux_terms``: the same terms as plain data for the GLSL VPL kernel (gpu/generate.light_uniforms);
* ``direct_samples``: its samples in the VSGL direct path (core/direct.Samples rows);
* ``power``: its emitted power, for the weak-emitter rule (frame/emitters.py);
* ``pieces``: how an area emitter is cut (area lights, emissive patches).

As pbrt-v4's ``base/light.h`` gives each light type one interface, a new light shape is one
class here, not edits in the views, the emitters and the direct path.
"""
from __future__ import annotations

import numpy as np

from ..core import lights as core_lights
from ..core.direct import ELEMENT, POINT, SUN
from ..scene.export import box_corners
from ..scene.world import LUMINANCE
from .projection import emitter_faces, emitter_frame, look_at, orthographic, perspective

CUBE_AXES = ((1, 0, 0), (-1, 0, 0), (0, 1, 0), (0, -1, 0), (0, 0, 1), (0, 0, -1))


def _texel_plane(face):
    """2 tan(φ/2)·window/N: a perspective face's texel side on the plane at distance 1."""
    return 2.0 * np.tan(0.5 * face["fov"]) * face["window"] / face["resolution"] if face["fov"] else 0.0


def texel_size(face):
    """A face's texel side: in world units on an orthographic face (a sun's), on the plane at
    distance 1 on a perspective one."""
    return SunKind._texel(face) if face["ortho"] else _texel_plane(face)


class LightKind:
    """The interface (module docstring). Faces are dicts: ``view_proj``, ``fov``, ``axis``,
    ``ortho``, ``radius`` (orthographic half side), ``near``, ``eye`` (world), and for an area piece
    ``piece`` and ``front_half``."""

    #: whether its RSM faces double as the direct path's shadow maps (it has direct samples)
    shadow_maps = True

    def rsm_faces(self, light, lo, hi):
        raise NotImplementedError

    def texel_flux(self, face, pos, nor=None):
        raise NotImplementedError

    def flux_terms(self, face):
        raise NotImplementedError

    def direct_samples(self, light, faces_of, origin, side):
        raise NotImplementedError

    def power(self, light, snapshot):
        raise NotImplementedError


def shape_of(light):
    """``(radius, soft)`` of a point or spot light: Cycles' sphere of that radius, or with soft
    falloff its disk facing the receiver (core.lights.local_light_irradiance); radius 0: a point."""
    return float(light.get("radius", 0.0)), bool(light.get("soft_falloff", False))


class PointKind(LightKind):
    """A point light: radiant intensity I (W/sr), six 90° faces of a cube at its position (its
    centre: the RSM does not see the part of its sphere past a wall within its radius)."""

    def _axes(self, light):
        return [(np.array(a, float), 0.5 * np.pi, (0, 0, 1)) for a in CUBE_AXES]

    def rsm_faces(self, light, lo, hi):
        corners = box_corners(lo, hi)
        far = max(float(np.max(np.linalg.norm(corners - light["position"], axis=1))) * 1.01, 1e-6)
        near = far * 1e-4
        return [{"view_proj": perspective(fov, near, far) @ look_at(light["position"], axis, up), "fov": fov,
                 "axis": axis, "ortho": False, "radius": None, "near": near, "eye": light["position"]}
                for axis, fov, up in self._axes(light)]

    def _spot(self, light):
        return None

    def texel_flux(self, face, pos, nor=None):
        """The texels' flux; with ``nor``, from the light's sphere or disk (core.lights.local_light_texel_flux)."""
        light = face["light"]
        return core_lights.local_light_texel_flux(pos, face["eye"], face["axis"], face["fov"], face["resolution"],
                                                  light["intensity"], self._spot(light), face["window"], nor,
                                                  *shape_of(light))

    def flux_terms(self, face):
        spot = self._spot(face["light"])
        return ("spot" if spot else "point", face["eye"], face["axis"], face["light"]["intensity"],
                _texel_plane(face), spot), {"shape": shape_of(face["light"])}

    def direct_samples(self, light, faces_of, origin, side):
        return [{"kind": POINT, "position": np.asarray(light["position"], float) - origin, "axis": light["axis"],
                 "power": light["intensity"], "components": light.get("components", (1.0, 1.0)),
                 "faces": faces_of(), "shape": shape_of(light)}]

    def power(self, light, snapshot):
        """4πI (the spot as if uncut)."""
        return float(LUMINANCE @ light["intensity"]) * 4.0 * np.pi


class SpotKind(PointKind):
    """A spot light: a point light cut by EEVEE's smoothstep cone, one face enclosing the cone."""

    def _axes(self, light):
        return [(light["axis"], min(light["spot_size"], np.radians(179.0)), light["up"])]

    def _spot(self, light):
        return light["spot_size"], light["spot_blend"]

    def direct_samples(self, light, faces_of, origin, side):
        rows = super().direct_samples(light, faces_of, origin, side)
        cos_half = np.cos(0.5 * light["spot_size"])
        rows[0]["cone"] = (cos_half, max((1.0 - cos_half) * light["spot_blend"], 1e-8))
        return rows


class SunKind(LightKind):
    """A sun: irradiance E (W/m²) along its axis, one orthographic face over the scene (fitted to
    the camera's receivers in frame/views.sun_views, the whole scene behind it)."""

    def rsm_faces(self, light, lo, hi):
        centre = 0.5 * (lo + hi)
        radius = max(0.5 * float(np.linalg.norm(hi - lo)), 1e-6)
        eye = centre - light["axis"] * 2.0 * radius
        view = look_at(eye, light["axis"], light["up"])
        return [{"view_proj": orthographic(radius, radius * 1e-3, 4.0 * radius) @ view, "fov": None,
                 "axis": light["axis"], "ortho": True, "radius": radius, "near": 0.0, "eye": None}]

    @staticmethod
    def _texel(face):
        return 2.0 * face["radius"] * face["window"] / face["resolution"]

    def texel_flux(self, face, pos, nor=None):
        """E·t² per texel; the whole-scene view behind a camera-fitted one keeps the share of each
        texel outside the fitted view's window (``hole``: frame/views.sun_views)."""
        light = face["light"]
        flux, to_light = core_lights.sun_texel_flux(pos.shape[0], self._texel(face), light["irradiance"],
                                                    light["axis"])
        if "hole" in face:
            flux *= core_lights.hole_weight(face["resolution"], face["hole"])[:, None]
        return flux, to_light

    def flux_terms(self, face):
        light = face["light"]
        return ("sun", (0, 0, 0), light["axis"], np.asarray(light["irradiance"]) * self._texel(face) ** 2), \
            {"hole": face.get("hole")}

    def direct_samples(self, light, faces_of, origin, side):
        return [{"kind": SUN, "axis": light["axis"], "power": light["irradiance"],
                 "components": light.get("components", (1.0, 1.0)), "faces": faces_of()}]

    def power(self, light, snapshot):
        """E·πR² over the scene's bounding sphere."""
        lo, hi = snapshot.bounds()
        r = 0.5 * float(np.linalg.norm(hi - lo))
        return float(LUMINANCE @ light["irradiance"]) * np.pi * r * r


class WorldSunKind(SunKind):
    """One of the world's bounce suns (scene/world.world_suns): a sun for the RSM, but the world
    lights receivers directly as ambient light (core/direct.ambient), so no direct samples."""

    shadow_maps = False

    def direct_samples(self, light, faces_of, origin, side):
        return []


class AreaKind(LightKind):
    """An area light: radiance L·g(θ) from one side of its area, cut into pieces
    (frame/emitters.py), each a hemicube (or one cone face of a narrow spread) at its eye."""

    def pieces(self, light, k):
        """The k×k stratified cells of its shape (core.lights.area_light_pieces)."""
        if k == 1:
            return [far_field_piece(light)]
        right, up = emitter_frame(light)
        off, area = core_lights.area_light_pieces(light["shape"], *light["size"], k)
        la = np.asarray(light["radiance"], float) * area
        return [{"position": light["position"] + o[0] * right + o[1] * up, "radiance_area": la, "k": k,
                 "area": area} for o in off]

    def rsm_faces(self, light, lo, hi):
        corners = box_corners(lo, hi)
        return [dict(f, piece=piece) for piece in light["pieces"]
                for f in emitter_faces(light, piece.get("eye", piece["position"]), corners)]

    def texel_flux(self, face, pos, nor=None):
        light = face["light"]
        near = None if nor is None else (nor, *piece_polygon(face), face.get("emitter_occludes", False))
        return core_lights.area_texel_flux(pos, face["eye"], light["axis"], face["axis"], face["fov"],
                                           face["resolution"], face["piece"]["radiance_area"],
                                           light.get("spread", np.pi), face["window"], near)

    def flux_terms(self, face):
        light = face["light"]
        half = core_lights.rectangle_half_sides(face["piece"]["area"], piece_aspect(light))
        return ("area", face["eye"], face["axis"], face["piece"]["radiance_area"], _texel_plane(face)), \
            {"emitter": (light["axis"], light.get("spread", np.pi), light["right"], half,
                         face.get("emitter_occludes", False), face["centre"])}

    def direct_samples(self, light, faces_of, origin, side):
        """Each piece cut into ``side × side`` elements on a grid of its rectangle."""
        comp = light.get("components", (1.0, 1.0))
        right, up = emitter_frame(light)
        aspect = piece_aspect(light)
        norm = core_lights.spread_normalization(light.get("spread", np.pi))
        cone = (0.0, 0.0) if norm is None else norm
        t = (np.arange(side) + 0.5) / side - 0.5
        rows = []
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
        return rows

    def power(self, light, snapshot):
        """πLA."""
        return float(LUMINANCE @ light["radiance"]) * np.pi * light["area"]


class PatchKind(AreaKind):
    """An emissive patch (frame/emitters.measure_patch): a flat emitter of its vector area whose
    pieces are its measured texels binned into a k×k grid of its plane."""

    def pieces(self, light, k):
        right, up = emitter_frame(light)
        uv, emitted, lift, texel_area = light["texels"]    # plane coords, L·texel area, eye height
        lo, hi = uv.min(0), uv.max(0)
        cell = np.clip(((uv - lo) / np.maximum(hi - lo, 1e-12) * k).astype(int), 0, k - 1)
        ids = cell[:, 0] * k + cell[:, 1]
        out = []
        for i in np.unique(ids):
            sel = ids == i
            c = uv[sel].mean(0)
            out.append({"position": light["plane_origin"] + c[0] * right + c[1] * up + lift * light["axis"],
                        "radiance_area": emitted[sel].sum(0), "k": k, "area": int(sel.sum()) * texel_area})
        return out


KINDS = {"POINT": PointKind(), "SPOT": SpotKind(), "SUN": SunKind(), "WORLD_SUN": WorldSunKind(),
         "AREA": AreaKind(), "PATCH": PatchKind()}


def kind_of(light):
    """The :class:`LightKind` of a light dict."""
    if light["type"] == "SUN":
        return KINDS["WORLD_SUN" if light.get("world") else "SUN"]
    if light["type"] == "AREA":
        return KINDS["PATCH" if light.get("shape") == "PATCH" else "AREA"]
    return KINDS[light["type"]]


def far_field_piece(light):
    """An emitter whole, as one piece at its centre."""
    return {"position": np.asarray(light["position"], float), "k": 1, "area": light["area"],
            "radiance_area": np.asarray(light["radiance"], float) * light["area"]}


def piece_aspect(light):
    """The side ratio u/v of an emitter's pieces: its own."""
    su, sv = light["size"]
    return max(su, 1e-9) / max(sv, 1e-9)


def piece_polygon(face):
    """(corners, area) of the rectangle an area piece's near-field flux is integrated over, in the
    frame's local coordinates (core.lights.piece_rectangle)."""
    light, area = face["light"], face["piece"]["area"]
    return core_lights.piece_rectangle(face["centre"], *emitter_frame(light), area, piece_aspect(light)), area


def face_flux(face, pos, nor=None):
    """Incident flux and direction to the light of the texels of one face (its kind's
    ``texel_flux``); ``nor`` (the texels' normals) integrates an area piece's flux over its extent."""
    return kind_of(face["light"]).texel_flux(face, pos, nor)
