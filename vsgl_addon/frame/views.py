"""The views that see the scene: the RSM faces of every VSGL-casting light, fitted to what they see.

A spot light has one face (a square frustum enclosing its cone), a point light six 90° faces, a
sun one orthographic face over the scene, an area emitter (an area light or an emissive patch,
frame/emitters.py) a hemicube per piece (projection.emitter_faces) — each kind's ``rsm_faces``
(frame/lights.py). Each face can be fitted to the geometry it sees (:func:`fit_window`); its texel
flux follows core.lights in the same units for both backends (lights.face_flux).
"""
from __future__ import annotations

import numpy as np

from .lights import kind_of
from .projection import translate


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
    for f in kind_of(light).rsm_faces(light, lo, hi):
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
        faces.append(face)
    # "VSGL Count" is per light: its faces (a point light's six, every piece's hemicube) share it
    # in proportion to the image area each keeps after fitting (window²: 1 for a whole face, ½
    # for a hemicube's side face), and the world's suns share one light's count (budget_share)
    area = sum(f["window"] ** 2 for f in faces)
    for f in faces:
        f["budget_share"] = light.get("budget_share", 1.0) * f["window"] ** 2 / area
    return faces
