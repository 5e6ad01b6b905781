"""Incident flux per RSM texel (VPL) for the light types the engine rasterizes an RSM for.

The RSM stores no flux; it is reconstructed analytically per texel (vsgl-math.md §2.2):
a perspective RSM face of full angle φ (square aspect) and N×N texels sees, through a texel at
direction cosine c to its axis, the solid angle ``Δω = (2 tan(φ/2)/N)²·c³`` (image plane → solid
angle Jacobian). The texel's incident flux is ``Φ_in = I(ω)·Δω`` — the surface normal and the
distance do not enter.

Blender's units (blender-5.md §7): point and spot lights of power P have radiant intensity
``I = P/(4π)`` W/sr times colour (the spot is *not* renormalised by its cone); a sun of strength S
gives irradiance S W/m². The spot's cone and blend are applied as EEVEE applies them:
``smoothstep((cos θ − cos(size/2)) / ((1 − cos(size/2))·blend))``.
"""
from __future__ import annotations

import numpy as np

from .numerics import asf, dot, normalize


def spot_cone_falloff(cos_to_axis, spot_size, spot_blend):
    """Blender's spot mask for the cosine to the spot axis (EEVEE ``light_spot_attenuation``)."""
    c = asf(cos_to_axis)
    cos_half = np.cos(0.5 * spot_size)
    width = max((1.0 - cos_half) * spot_blend, 1e-8)
    x = np.clip((c - cos_half) / width, 0.0, 1.0)
    return x * x * (3.0 - 2.0 * x)


def perspective_texel_solid_angle(positions, light_position, face_axis, fov, resolution, window=1.0):
    """``Δω = (2 tan(φ/2)·w/N)²·c³`` per texel, c = cosine between the texel's ray and the face axis.

    ``window`` (w ≤ 1) is the side of a square sub-window of the face's image plane, as a fraction
    of the full side, that the RSM was fitted to (off-centre is fine: the formula is the image-plane
    area of a texel at unit distance along the axis times the c³ Jacobian).
    Returns ``(solid_angle, cos_to_axis)``; texels behind the light get 0.
    """
    p = asf(positions)
    ray = normalize(p - np.asarray(light_position, dtype=np.float64))
    c = dot(ray, np.asarray(face_axis, dtype=np.float64))
    plane = 2.0 * np.tan(0.5 * fov) * window / resolution
    return np.where(c > 0, plane * plane * c ** 3, 0.0), c


def local_light_texel_flux(positions, light_position, face_axis, fov, resolution, intensity_rgb,
                           spot=None, window=1.0):
    """Incident flux (RGB) of the texels of one perspective RSM face of a point or spot light.

    ``intensity_rgb`` is in W/sr; ``spot = (spot_size, spot_blend)`` applies the cone mask;
    ``window`` as in :func:`perspective_texel_solid_angle`.
    Also returns the unit direction from each texel towards the light.
    """
    omega, c = perspective_texel_solid_angle(positions, light_position, face_axis, fov, resolution, window)
    if spot is not None:
        omega = omega * spot_cone_falloff(c, *spot)
    flux = omega[..., None] * np.asarray(intensity_rgb, dtype=np.float64)
    to_light = normalize(np.asarray(light_position, dtype=np.float64) - asf(positions))
    return flux, to_light


def sun_texel_flux(n_texels, texel_size, irradiance_rgb, sun_direction):
    """Orthographic RSM of a sun: every texel intercepts ``E·texel_size²`` of the beam.

    ``sun_direction`` points from the sun into the scene; ``to_light`` is its opposite.
    """
    flux = np.broadcast_to(np.asarray(irradiance_rgb, dtype=np.float64) * texel_size ** 2,
                           (n_texels, 3)).copy()
    d = normalize(np.asarray(sun_direction, dtype=np.float64))
    to_light = np.broadcast_to(-d, (n_texels, 3)).copy()
    return flux, to_light


def hole_weight(resolution, hole):
    """Per texel (row-major, row 0 at the bottom) of an N×N face, the share of its square outside
    the rectangle ``hole = (x0, y0, x1, y1)`` in texel units: ``1 − |texel ∩ hole|``.

    A sun's whole-scene view under its camera-fitted view (frame/views.sun_views) keeps only what
    the fitted view does not hold; the overlap is measured, not tested at the texel centre, so the
    two views tile the light's beam exactly and the weight moves continuously with the hole."""
    x0, y0, x1, y1 = (float(v) for v in hole)
    t = np.arange(resolution, dtype=np.float64)
    ox = np.clip(np.minimum(t + 1.0, x1) - np.maximum(t, x0), 0.0, 1.0)
    oy = np.clip(np.minimum(t + 1.0, y1) - np.maximum(t, y0), 0.0, 1.0)
    return (1.0 - oy[:, None] * ox[None, :]).reshape(-1)


def square_frustum_solid_angle(fov):
    """Solid angle of a square pyramid of full angle φ: ``4 asin(sin²(φ/2))`` (hard case 20)."""
    return 4.0 * np.arcsin(np.sin(0.5 * fov) ** 2)


# ---- area lights and emissive patches (viewport-and-lights.md §3, principled.md §5) ----------

def spread_normalization(spread):
    """Cycles' spread constants ``(tan(s/2), k)``, ``k = 1/(tan(s/2) − s/2)`` — the Taylor form
    ``3/(s/2)³`` below s/2 = 0.05 (``scene/light.cpp``) — or None for s ≥ π, where g ≡ 1."""
    half = 0.5 * float(spread)
    if half >= 0.5 * np.pi - 1e-6:
        return None
    half = max(half, 1e-4)
    tan_half = np.tan(half)
    k = 3.0 / half ** 3 if half <= 0.05 else 1.0 / (tan_half - half)
    return float(tan_half), float(k)


def spread_profile(cos_theta, spread):
    """Cycles' spread attenuation ``g(θ) = max((tan(s/2) − tan θ)·k, 0)`` (``area.h``
    ``area_light_spread_attenuation``), θ from the light's normal; 0 behind the light (one-sided).
    ``∫ g cos θ dω = π`` over the hemisphere for every s: the spread narrows the beam, the power
    stays P."""
    c = asf(cos_theta)
    front = c > 0.0
    norm = spread_normalization(spread)
    if norm is None:
        return front.astype(np.float64)
    tan_half, k = norm
    cc = np.where(front, c, 1.0)
    tan_t = np.sqrt(np.maximum(1.0 - cc * cc, 0.0)) / cc
    return np.where(front, np.maximum((tan_half - tan_t) * k, 0.0), 0.0)


def area_texel_flux(positions, eye, emit_axis, face_axis, fov, resolution, radiance_area, spread,
                    window=1.0, near=None):
    """Incident flux (RGB) of the texels of one perspective RSM face of an area emitter piece,
    rasterized from ``eye`` (the piece's centre unless moved, frame/emitters.py).

    Far field: the piece (area A, radiance L, normal ``emit_axis``) is a point at the eye of
    radiant intensity ``I(θ) = L·A·cos θ·g(θ)`` (viewport-and-lights.md §3.1), θ between the ray
    and the normal, ``radiance_area`` = L·A (RGB, W/sr); the texel's flux is ``I(θ)·Δω``
    (:func:`perspective_texel_solid_angle`). ``near = (normals, polygon, area, occluding)`` (spread
    π only): the flux integrated over the piece's rectangle (:func:`near_field_flux`), which holds
    from any eye. Also returns the direction from each texel to the piece: to the rectangle's
    centre with ``near``, else to the eye.
    """
    omega, _ = perspective_texel_solid_angle(positions, eye, face_axis, fov, resolution, window)
    p = asf(positions)
    if near is not None and spread_normalization(spread) is None:
        normals, polygon, area, occluding = near
        radiance = np.asarray(radiance_area, np.float64) / max(float(area), 1e-30)
        flux = near_field_flux(omega, radiance, p, normals, eye, emit_axis, polygon, occluding)
        return flux, normalize(np.asarray(polygon, np.float64).mean(0) - p)
    ray = normalize(p - np.asarray(eye, np.float64))
    ce = dot(ray, np.asarray(emit_axis, np.float64))
    intensity = np.maximum(ce, 0.0) * spread_profile(ce, spread) * omega
    return intensity[..., None] * np.asarray(radiance_area, np.float64), -ray


def disk_strata(k):
    """k² points of the unit disk, one per cell of a k×k grid of the square mapped to the disk by
    Shirley and Chiu's concentric map (equal-area: every cell maps to a region of area π/k²)."""
    t = (np.arange(k) + 0.5) / k * 2.0 - 1.0
    a, b = (x.ravel() for x in np.meshgrid(t, t, indexing="ij"))
    first = np.abs(a) > np.abs(b)
    r = np.where(first, a, b)
    safe = np.where(r == 0.0, 1.0, r)
    phi = np.where(first, 0.25 * np.pi * b / safe, 0.5 * np.pi - 0.25 * np.pi * a / safe)
    return np.stack([r * np.cos(phi), r * np.sin(phi)], -1)


def area_light_pieces(shape, size_u, size_v, k):
    """The k×k stratified pieces of a Blender area light: offsets ``(k², 2)`` from its centre along
    its local X and Y, and the area of each (the light's area A / k²: A = su·sv, or π/4·su·sv for
    DISK and ELLIPSE, principled.md §5). Rectangles are cut into a k×k grid, ellipses into k²
    equal-area cells of the concentric map."""
    if shape in ("DISK", "ELLIPSE"):
        area = 0.25 * np.pi * size_u * size_v
        off = disk_strata(k) * 0.5 * np.array([size_u, size_v])
    else:
        area = size_u * size_v
        t = ((np.arange(k) + 0.5) / k - 0.5)
        a, b = (x.ravel() for x in np.meshgrid(t, t, indexing="ij"))
        off = np.stack([a * size_u, b * size_v], -1)
    return off, area / (k * k)


#: pieces rule for a narrow spread: a piece no wider than NEAR_FIELD_RATIO × the beam's width at the
#: distance within which NEAR_FIELD_QUANTILE of the flux lands; at most NEAR_FIELD_MAX per side
NEAR_FIELD_RATIO = 1.0
NEAR_FIELD_QUANTILE = 0.1
NEAR_FIELD_MAX = 4


def weighted_quantile(values, weights, q):
    """The q-quantile of ``values`` under non-negative ``weights`` (0 if they sum to 0)."""
    v, w = np.asarray(values, np.float64).ravel(), np.asarray(weights, np.float64).ravel()
    keep = w > 0
    if not keep.any():
        return 0.0
    order = np.argsort(v[keep])
    c = np.cumsum(w[keep][order])
    return float(v[keep][order][min(int(np.searchsorted(c, q * c[-1])), c.size - 1)])


def near_field_splits(size, spread, distances, weights, ratio=NEAR_FIELD_RATIO, quantile=NEAR_FIELD_QUANTILE,
                      k_max=NEAR_FIELD_MAX):
    """Pieces per side k of an emitter of largest side ``size``.

    Spread π (a Lambertian emitter): 1 — :func:`near_field_flux` integrates each texel's flux over
    the emitter's rectangle, exact at any distance, so the far-field error pieces would fix is not
    there (measured in docs/area_lights.md: 3×3 pieces leave VSGL's near-field error where it is
    at 2.5× the frame time, each piece's RSM and VSGL budget a ninth). A narrower spread s is a beam as wide as the light itself near it, not a
    cone from its centre, and has no such closed form: the smallest k with
    ``size/k ≤ ratio·d_q·2 tan(s/2)``, d_q the flux-weighted ``quantile`` of the distances from
    its centre to the texels it lights (its far-field RSM), clamped to [1, k_max].
    """
    norm = spread_normalization(spread)
    if norm is None or size <= 0.0:
        return 1
    limit = ratio * weighted_quantile(distances, weights, quantile) * 2.0 * norm[0]
    if not (limit > 0.0):
        return k_max
    return int(min(max(np.ceil(size / limit - 1e-9), 1), k_max))


def polygon_irradiance(x, n, verts):
    """Irradiance per unit radiance at points ``x`` (N, 3) with normals ``n`` from a uniform
    Lambertian convex polygon ``verts`` (V, 3), unoccluded: Lambert's formula
    ``E/L = ½ Σ_j acos(R̂_j·R̂_{j+1}) · n·(R̂_j × R̂_{j+1})/|R̂_j × R̂_{j+1}|`` (Arvo 1995, Eq. 5)
    over the polygon clipped to the points' upper hemisphere (Sutherland–Hodgman against the
    tangent plane); R̂_j the unit vectors from x to the clipped vertices."""
    x, n = asf(x), asf(n)
    v = np.asarray(verts, np.float64)
    nv = v.shape[0]
    rel = v[None, :, :] - x[:, None, :]                        # (N, V, 3)
    s = np.einsum("nvk,nk->nv", rel, n)
    cand, keep = [], []
    for i in range(nv):
        j = (i + 1) % nv
        si, sj = s[:, i], s[:, j]
        cand.append(rel[:, i])
        keep.append(si > 0.0)
        t = si / np.where(si != sj, si - sj, 1.0)
        cand.append(rel[:, i] + t[:, None] * (rel[:, j] - rel[:, i]))
        keep.append((si > 0.0) != (sj > 0.0))
    cand, keep = np.stack(cand, 1), np.stack(keep, 1)           # (N, 2V, 3) in polygon order
    order = np.argsort(~keep, axis=1, kind="stable")             # the kept ones first, in order
    pts = np.take_along_axis(cand, order[:, :, None], 1)
    count = keep.sum(1)
    r = normalize(pts)
    m = pts.shape[1]
    idx = np.arange(m)[None, :]
    nxt = np.where(idx + 1 < count[:, None], idx + 1, 0)
    r1 = np.take_along_axis(r, nxt[:, :, None], 1)
    cr = np.cross(r, r1)
    ln = np.linalg.norm(cr, axis=-1)
    ang = np.arccos(np.clip(np.einsum("nmk,nmk->nm", r, r1), -1.0, 1.0))
    term = np.where(ln > 1e-12, ang * np.einsum("nmk,nk->nm", cr, n) / np.where(ln > 1e-12, ln, 1.0), 0.0)
    term = np.where(idx < count[:, None], term, 0.0)
    return np.where(count >= 3, 0.5 * np.abs(term.sum(1)), 0.0)


def rectangle_half_sides(area, aspect):
    """(hu, hv): the half sides of a rectangle of ``area`` and side ratio ``aspect`` (u/v)."""
    return 0.5 * np.sqrt(area * aspect), 0.5 * np.sqrt(area / aspect)


def piece_rectangle(centre, right, up, area, aspect):
    """The corners of a rectangle of ``area`` and side ratio ``aspect`` (u/v) about ``centre`` in the
    plane (right, up): the polygon a piece's near-field flux is integrated over."""
    hu, hv = rectangle_half_sides(area, aspect)
    c, r, u = (np.asarray(a, np.float64) for a in (centre, right, up))
    return np.array([c - hu * r - hv * u, c + hu * r - hv * u, c + hu * r + hv * u, c - hu * r + hv * u])


#: an emissive surface's contact shadow reaches this fraction of its size off its plane
CONTACT_SHADOW = 0.25


def near_field_flux(omega, radiance, positions, normals, eye, emit_axis, polygon, occluding=False,
                    cos_floor=1e-3):
    """A texel's flux from a Lambertian piece integrated over its rectangle: ``L·E·dA``, E the
    rectangle's irradiance per unit radiance at the texel (:func:`polygon_irradiance`) and dA =
    Δω·d²/cos θ_x the texel's area seen from ``eye`` through its solid angle ``omega`` — exact at
    any distance, unoccluded, from any eye; far away it is the far-field ``L·A·cos θ_e·Δω``.
    Behind the rectangle's plane: 0 (one-sided).

    ``occluding`` (an emissive surface, opaque, unlike a light): a texel within
    :data:`CONTACT_SHADOW` × the piece's size of its plane has its bounce scaled by
    ``1 − w·E``/π, w = 1 up to half that distance, falling to 0 there — E/π is the share of its
    cosine-weighted hemisphere the emitter covers: the emitter's shadow on what it lights at
    contact (a ceiling just above a lamp panel bounces nothing past it), which visibility maps at
    cluster centres lifted off the surface cannot resolve; farther out the maps see the emitter
    themselves. The ray-cast brute force needs none of it."""
    p, nrm = asf(positions), normalize(asf(normals))
    poly = np.asarray(polygon, np.float64)
    axis = np.asarray(emit_axis, np.float64)
    d_vec = p - np.asarray(eye, np.float64)
    d2 = np.maximum(np.einsum("nk,nk->n", d_vec, d_vec), 1e-30)
    cos_x = np.maximum(-np.einsum("nk,nk->n", d_vec, nrm) / np.sqrt(d2), cos_floor)
    height = (p - poly.mean(0)) @ axis
    e_poly = np.where(height > 0.0, polygon_irradiance(p, nrm, poly), 0.0)
    weight = e_poly * np.asarray(omega, np.float64) * d2 / cos_x
    if occluding:
        size = max(float(np.linalg.norm(poly[1] - poly[0])), float(np.linalg.norm(poly[3] - poly[0])))
        w = np.clip(2.0 - 2.0 * np.abs(height) / (CONTACT_SHADOW * size), 0.0, 1.0)
        weight = weight * np.clip(1.0 - w * e_poly / np.pi, 0.0, 1.0)
    return weight[:, None] * np.asarray(radiance, np.float64)
