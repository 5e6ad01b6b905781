"""The views that see the scene: projection matrices and the RSM faces of every VSGL-casting light.

A spot light has one face (a square frustum enclosing its cone), a point light six 90° faces, a
sun one orthographic face over the scene, an area emitter (an area light or an emissive patch,
emitters.py) a hemicube per piece (:func:`_emitter_faces`). Each face can be fitted to the geometry it sees
(:func:`fit_window`); its texel flux follows core.lights in the same units for both backends.
"""
from __future__ import annotations

import numpy as np

from .core import lights as core_lights
from .core.numerics import normalize


def translate(origin):
    t = np.eye(4)
    t[:3, 3] = origin
    return t


def look_at(eye, axis, up):
    """World → view matrix of a camera at ``eye`` looking along ``axis`` (OpenGL: view −Z)."""
    f = normalize(np.asarray(axis, float))
    up = np.asarray(up, float)
    if abs(float(np.dot(f, up))) > 0.999:
        up = np.array([0.0, 1.0, 0.0]) if abs(f[1]) < 0.9 else np.array([1.0, 0.0, 0.0])
    s = normalize(np.cross(f, up))
    u = np.cross(s, f)
    m = np.eye(4)
    m[0, :3], m[1, :3], m[2, :3] = s, u, -f
    m[:3, 3] = -m[:3, :3] @ np.asarray(eye, float)
    return m


def perspective(fov, near, far):
    """OpenGL perspective projection, square aspect, full angle ``fov``."""
    f = 1.0 / np.tan(0.5 * fov)
    p = np.zeros((4, 4))
    p[0, 0] = p[1, 1] = f
    p[2, 2] = (far + near) / (near - far)
    p[2, 3] = 2.0 * far * near / (near - far)
    p[3, 2] = -1.0
    return p


def orthographic(half, near, far):
    p = np.eye(4)
    p[0, 0] = p[1, 1] = 1.0 / half
    p[2, 2] = -2.0 / (far - near)
    p[2, 3] = -(far + near) / (far - near)
    return p


def _rsm_faces(light, lo, hi):
    """Each RSM face of one light as a dict — ``view_proj``, ``fov``, ``axis``, ``ortho``, ``radius``
    (orthographic half side), ``near``, ``eye`` (world), and for an area piece ``piece`` and
    ``front_half`` — with its depth range fitted to the scene's bounds."""
    corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
    if light["type"] == "SUN":
        centre = 0.5 * (lo + hi)
        radius = max(0.5 * float(np.linalg.norm(hi - lo)), 1e-6)
        eye = centre - light["axis"] * 2.0 * radius
        view = look_at(eye, light["axis"], light["up"])
        return [{"view_proj": orthographic(radius, radius * 1e-3, 4.0 * radius) @ view, "fov": None,
                 "axis": light["axis"], "ortho": True, "radius": radius, "near": 0.0, "eye": None}]
    if light["type"] == "AREA":
        return [dict(f, piece=piece) for piece in light["pieces"]
                for f in _emitter_faces(light, piece.get("eye", piece["position"]), corners)]
    far = max(float(np.max(np.linalg.norm(corners - light["position"], axis=1))) * 1.01, 1e-6)
    near = far * 1e-4
    if light["type"] == "SPOT":
        fov = min(light["spot_size"], np.radians(179.0))
        faces = [(light["axis"], fov)]
    else:
        faces = [(np.array(a, float), 0.5 * np.pi) for a in
                 ((1, 0, 0), (-1, 0, 0), (0, 1, 0), (0, -1, 0), (0, 0, 1), (0, 0, -1))]
    out = []
    for axis, fov in faces:
        view = look_at(light["position"], axis, light["up"] if light["type"] == "SPOT" else (0, 0, 1))
        out.append({"view_proj": perspective(fov, near, far) @ view, "fov": fov, "axis": axis, "ortho": False,
                    "radius": None, "near": near, "eye": light["position"]})
    return out


def emitter_frame(light):
    """(right, up): the unit X and Y axes of an area emitter's plane, up = normal × right."""
    right = np.asarray(light["right"], float)
    return right, np.cross(np.asarray(light["axis"], float), right)


def _emitter_faces(light, eye, corners):
    """The faces of one area-emitter piece at ``eye``: what it lights is the hemisphere along its
    normal (one-sided, −Z of a Blender area light), or the cone of a narrower spread.

    Spread ≤ 90°: one face of full angle = the spread. Otherwise a hemicube: the 90° face along the
    normal and the four side faces, each looking sideways with the normal as its image's up, so
    that only its upper half (NDC y ≥ 0, ``front_half``) is in front of the emitter — the side
    faces' windows are fitted to that half (:func:`fit_window`). Every direction of the
    hemisphere falls in exactly one face."""
    axis = np.asarray(light["axis"], float)
    right, up = emitter_frame(light)
    far = max(float(np.max(np.linalg.norm(corners - eye, axis=1))) * 1.01, 1e-6)
    near = far * 1e-4
    face = {"ortho": False, "radius": None, "near": near, "eye": eye}
    spread = float(light.get("spread", np.pi))
    if spread <= 0.5 * np.pi:
        fov = max(spread, np.radians(1.0))
        return [dict(face, view_proj=perspective(fov, near, far) @ look_at(eye, axis, up), fov=fov, axis=axis)]
    out = [dict(face, view_proj=perspective(0.5 * np.pi, near, far) @ look_at(eye, axis, up), fov=0.5 * np.pi,
                axis=axis)]
    for side in (right, -right, up, -up):
        out.append(dict(face, view_proj=perspective(0.5 * np.pi, near, far) @ look_at(eye, side, axis),
                        fov=0.5 * np.pi, axis=side, front_half=True))
    return out


def fit_window(view_proj, positions, ortho, resolution, near=0.0, front_half=False):
    """Square sub-window of a face's image plane that holds every triangle it sees, or None if it
    sees none (the face is culled). ``(matrix, window)``: the clip-space map onto the window and its
    side as a fraction of the full side. With ``front_half`` (an area emitter's side face) only the
    upper half of the image (NDC y ≥ 0) counts and the window is a rectangle; ``window`` is then
    √(wx·wy), the side of the square of the same texel area (all the texel solid angle needs).

    Conservative: triangles are clipped at the near plane (w = ``near``) and the window holds the
    bounds of the projected vertices and clip points — the projection of a clipped triangle lies in
    the convex hull of those. It never leaves the face (a cube face must not overlap its
    neighbours) and is at least 16 texels wide.
    """
    tri = (positions @ view_proj[:, :3].T + view_proj[:, 3]).reshape(-1, 3, 4)
    if ortho:
        pts = tri.reshape(-1, 4)
    else:
        w = tri[..., 3]
        front = w > near
        pts = [tri[front]]
        for i, j in ((0, 1), (1, 2), (2, 0)):
            cross = front[:, i] != front[:, j]
            if cross.any():
                a, b = tri[cross, i], tri[cross, j]
                t = (near - a[:, 3]) / (b[:, 3] - a[:, 3])
                pts.append(a + t[:, None] * (b - a))
        pts = np.concatenate(pts)
        if pts.shape[0] == 0:
            return None
    ndc = pts[:, :2] / np.maximum(pts[:, 3:4], 1e-30)
    floor = np.array([-1.0, 0.0 if front_half else -1.0])
    if np.any(ndc.max(0) < floor) or np.any(ndc.min(0) > 1.0):
        return None
    lo = np.clip(ndc.min(0), floor, 1.0)
    hi = np.clip(ndc.max(0), floor, 1.0)
    if front_half:       # a rectangle: x and y fitted apart
        side = np.minimum(1.0 - floor, np.maximum(hi - lo, 16.0 / resolution))
    else:
        side = np.full(2, min(2.0, max(float(np.max(hi - lo)), 16.0 / resolution)))
    centre = np.clip(0.5 * (lo + hi), floor + 0.5 * side, 1.0 - 0.5 * side)
    m = np.eye(4)
    m[0, 0], m[1, 1] = 2.0 / side
    m[0, 3], m[1, 3] = -2.0 * centre / side
    return m, float(np.sqrt(side[0] * side[1])) / 2.0


def rsm_faces(snapshot, origin, resolution, fit=True):
    """Every RSM face of every VSGL-casting light, in the frame's local coordinates.

    Each face is a dict: ``view_proj`` (including the translation to the local frame), ``eye``,
    ``axis``, ``ortho``, ``window`` and the light data its texel flux needs (core.lights units).
    With ``fit``, faces that see no geometry are dropped and the others fitted to what they see
    (:func:`fit_window` over the scene's window proxy, scene/export.SceneSnapshot.window_proxy),
    so all N² texels land on lit geometry.
    """
    return [f for light in snapshot.lights for f in light_faces(light, snapshot, origin, resolution, fit)]


def light_faces(light, snapshot, origin, resolution, fit=True):
    """The RSM faces of one light (:func:`rsm_faces`)."""
    lo, hi = snapshot.bounds()
    faces = []
    for f in _rsm_faces(light, lo, hi):
        vp, window, ortho = f["view_proj"], 1.0, f["ortho"]
        res = resolution
        if "piece" in f:       # an emitter cut into k×k pieces: each face N/k, as many texels in all
            res = max(32, int(round(resolution / f["piece"]["k"])))
        if fit and snapshot.instances:
            fitted = fit_window(vp, snapshot.window_proxy(), ortho, res, f["near"], f.get("front_half", False))
            if fitted is None:
                continue
            vp = fitted[0] @ vp
            window = fitted[1]
        face = {"view_proj": vp @ translate(origin), "axis": np.asarray(f["axis"], float),
                "ortho": ortho, "light": light, "fov": f["fov"], "radius": f["radius"],
                "resolution": res, "window": window}
        face["eye"] = (np.zeros(3) if ortho else np.asarray(f["eye"], float) - origin)
        if "piece" in f:
            face["piece"] = f["piece"]
            face["centre"] = np.asarray(f["piece"]["position"], float) - origin
            face["budget_share"] = 1.0 / f["piece"]["k"] ** 2
        elif "budget_share" in light:          # the world's suns share one light's budget
            face["budget_share"] = light["budget_share"]
        faces.append(face)
    return faces


def _face_terms(face):
    """(sun texel side or None, spot (size, blend) or None) of one RSM face."""
    light = face["light"]
    texel = 2.0 * face["radius"] * face["window"] / face["resolution"] if face["ortho"] else None
    spot = (light["spot_size"], light["spot_blend"]) if light["type"] == "SPOT" else None
    return texel, spot


def face_light_uniforms(face):
    """The GLSL VPL kernel's light constants for one face (same units as :func:`face_flux`)."""
    from .gpu.generate import light_uniforms
    light = face["light"]
    plane = 2.0 * np.tan(0.5 * face["fov"]) * face["window"] / face["resolution"] if face["fov"] else 0.0
    if "piece" in face:
        half = core_lights.rectangle_half_sides(face["piece"]["area"], _piece_aspect(light))
        return light_uniforms("area", face["eye"], face["axis"], face["piece"]["radiance_area"], plane,
                              emitter=(light["axis"], light.get("spread", np.pi), light["right"], half,
                                       face.get("emitter_occludes", False), face["centre"]))
    texel, spot = _face_terms(face)
    if texel is not None:
        return light_uniforms("sun", (0, 0, 0), light["axis"], np.asarray(light["irradiance"]) * texel ** 2)
    return light_uniforms("spot" if spot else "point", face["eye"], face["axis"], light["intensity"],
                          plane, spot)


def _piece_aspect(light):
    """The side ratio u/v of an emitter's pieces: its own."""
    su, sv = light["size"]
    return max(su, 1e-9) / max(sv, 1e-9)


def piece_polygon(face):
    """(corners, area) of the rectangle an area piece's near-field flux is integrated over, in the
    frame's local coordinates (core.lights.piece_rectangle)."""
    light, area = face["light"], face["piece"]["area"]
    return core_lights.piece_rectangle(face["centre"], *emitter_frame(light), area, _piece_aspect(light)), area


def face_flux(face, pos, nor=None):
    """Incident flux and direction to the light of the texels of one face (core.lights); ``nor``
    (the texels' normals) integrates an area piece's flux over its extent."""
    light = face["light"]
    if "piece" in face:
        near = None if nor is None else (nor, *piece_polygon(face), face.get("emitter_occludes", False))
        return core_lights.area_texel_flux(pos, face["eye"], light["axis"], face["axis"], face["fov"],
                                           face["resolution"], face["piece"]["radiance_area"],
                                           light.get("spread", np.pi), face["window"], near)
    texel, spot = _face_terms(face)
    if texel is not None:
        return core_lights.sun_texel_flux(pos.shape[0], texel, light["irradiance"], light["axis"])
    return core_lights.local_light_texel_flux(pos, face["eye"], face["axis"], face["fov"], face["resolution"],
                                              light["intensity"], spot, face["window"])
