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
    box = fit_box(view_proj, positions, ortho, resolution, near, front_half)
    return None if box is None else window_matrix(*box)


def fit_box(view_proj, positions, ortho, resolution, near=0.0, front_half=False):
    """The NDC rectangle ``(lo, hi)`` of :func:`fit_window`, or None."""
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
    return square_in(lo, hi, side, floor, np.ones(2))


def square_in(lo, hi, side, floor, ceiling):
    """The rectangle of sides ``side`` centred on the box ``lo``–``hi`` as nearly as it stays
    within ``floor``–``ceiling``."""
    centre = np.clip(0.5 * (lo + hi), floor + 0.5 * side, ceiling - 0.5 * side)
    return centre - 0.5 * side, centre + 0.5 * side


def window_matrix(lo, hi):
    """``(matrix, window)`` of the NDC rectangle ``lo``–``hi`` (:func:`fit_window`)."""
    side, centre = hi - lo, 0.5 * (lo + hi)
    m = np.eye(4)
    m[0, 0], m[1, 1] = 2.0 / side
    m[0, 3], m[1, 3] = -2.0 * centre / side
    return m, float(np.sqrt(side[0] * side[1])) / 2.0


#: A sun's camera-fitted view holds these quantiles of its visible receivers' light-space
#: coordinates (a few pixels seeing far ground through a window move it little) ...
RECEIVER_QUANTILES = (0.02, 0.98)
#: ... grown on every side by the reach of their bounce: this many times the diagonal of the
#: receivers' light-space box. bench/light_views.py measures what the reach leaves to the whole
#: view behind it: in the window room 3.7 % of the ray-cast bounce (17 % unshadowed, where the
#: ground's light leaks through the walls) at 1, 6.6 % (42 %) at ¼, 1.2 % (5 %) at 2
REACH = 1.0
#: the VSGL share of the whole-scene view behind it where the fitted view is a point (it falls
#: with the share of the whole view's area the fitted one leaves it, to 0 where it holds it all)
FAR_SHARE = 0.25


def sun_views(view_proj, whole, receivers, axis, radius, resolution):
    """A sun's views over the camera's visible ``receivers`` (world positions, or None): the
    whole-scene window ``whole`` (NDC ``(lo, hi)``, :func:`fit_box`) alone, or a window fitted to
    the receivers' region of influence first and ``whole`` behind it with that window as its hole.

    As cascaded and sample-distribution shadow maps fit the view (Lauritzen et al., I3D 2011), the
    fitted window holds the :data:`RECEIVER_QUANTILES` of the receivers' light-space positions,
    grown by the bounce's reach r = :data:`REACH` × the box's diagonal — a diffuse sender at
    distance d lights a receiver ∝ cos·cos/d², so most of a receiver's bounce comes from within a
    few of its surroundings' sizes — and clipped to ``whole``. Nothing is cut: the whole view keeps,
    per texel, the share outside the hole (core.lights.hole_weight), with fewer VSGLs. The window is
    a continuous function of the receivers and becomes ``whole`` where they fill it (the camera
    sees most of the scene). Returns ``[(lo, hi, budget share, hole in texel units or None)]``."""
    lo_w, hi_w = whole
    side_w = float(hi_w[0] - lo_w[0])
    if receivers is None or len(receivers) == 0:
        return [(lo_w, hi_w, 1.0, None)]
    ndc = receivers @ view_proj[:2, :3].T + view_proj[:2, 3]
    depth = receivers @ np.asarray(axis, float)
    q = np.quantile(np.column_stack([ndc, depth]), RECEIVER_QUANTILES, axis=0)
    size = (q[1] - q[0]) * np.array([radius, radius, 1.0])
    grow = REACH * float(np.linalg.norm(size)) / radius
    lo = np.maximum(q[0, :2] - grow, lo_w)
    hi = np.minimum(q[1, :2] + grow, hi_w)
    side = min(side_w, max(float(np.max(hi - lo)), 16.0 / resolution * side_w))
    if side >= side_w * (1.0 - 1e-9):
        return [(lo_w, hi_w, 1.0, None)]
    lo, hi = square_in(lo, hi, np.full(2, side), lo_w, hi_w)
    hole = np.concatenate([(lo - lo_w), (hi - lo_w)]) / side_w * resolution
    far = FAR_SHARE * (1.0 - (side / side_w) ** 2)
    return [(lo, hi, 1.0 - far, None), (lo_w, hi_w, far, tuple(float(v) for v in hole))]


def rsm_faces(snapshot, origin, resolution, fit=True, receivers=None):
    """Every RSM face of every VSGL-casting light, in the frame's local coordinates.

    Each face is a dict: ``view_proj`` (including the translation to the local frame), ``eye``,
    ``axis``, ``ortho``, ``window`` and the light data its texel flux needs (core.lights units).
    With ``fit``, faces that see no geometry are dropped and the others fitted to what they see
    (:func:`fit_window` over the scene's window proxy, scene/export.SceneSnapshot.window_proxy),
    so all N² texels land on lit geometry; a sun's (a world sun's) view is also fitted to where
    the bounce reaches the camera's visible ``receivers`` (frame-local positions, or None:
    :func:`sun_views`).
    """
    world = None if receivers is None else np.asarray(receivers, float) + origin
    return [f for light in snapshot.lights for f in light_faces(light, snapshot, origin, resolution, fit, world)]


def light_faces(light, snapshot, origin, resolution, fit=True, receivers=None):
    """The RSM faces of one light (:func:`rsm_faces`; ``receivers`` in world coordinates)."""
    lo, hi = snapshot.bounds()
    faces = []
    for f in kind_of(light).rsm_faces(light, lo, hi):
        vp, ortho = f["view_proj"], f["ortho"]
        res = resolution
        if "piece" in f:       # an emitter cut into k×k pieces: each face N/k, as many texels in all
            res = max(32, int(round(resolution / f["piece"]["k"])))
        views, area = [(None, 1.0, None)], 1.0
        if fit and snapshot.instances:
            box = fit_box(vp, snapshot.window_proxy(), ortho, res, f["near"], f.get("front_half", False))
            if box is None:
                continue
            area = window_matrix(*box)[1] ** 2
            if ortho:
                views = [(window_matrix(a, b), share, hole)
                         for a, b, share, hole in sun_views(vp, box, receivers, f["axis"], f["radius"], res)]
            else:
                views = [(window_matrix(*box), 1.0, None)]
        for fitted, share, hole in views:
            face = {"view_proj": (vp if fitted is None else fitted[0] @ vp) @ translate(origin),
                    "axis": np.asarray(f["axis"], float), "ortho": ortho, "light": light, "fov": f["fov"],
                    "radius": f["radius"], "resolution": res, "window": 1.0 if fitted is None else fitted[1],
                    "weight": share * area}
            face["eye"] = (np.zeros(3) if ortho else np.asarray(f["eye"], float) - origin)
            if hole is not None:
                face["hole"] = hole
            if "piece" in f:
                face["piece"] = f["piece"]
                face["centre"] = np.asarray(f["piece"]["position"], float) - origin
            faces.append(face)
    # "VSGL Count" is per light: its faces (a point light's six, every piece's hemicube) share it
    # in proportion to the image area each keeps after fitting (window²: 1 for a whole face, ½
    # for a hemicube's side face), a sun's two views that area as sun_views splits it, and the
    # world's suns share one light's count (budget_share)
    total = sum(f["weight"] for f in faces)
    for f in faces:
        f["budget_share"] = light.get("budget_share", 1.0) * f.pop("weight") / total
    return faces
