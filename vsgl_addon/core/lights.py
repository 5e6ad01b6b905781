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


def spot_cone(spot_size, spot_blend):
    """``(cos(size/2), (1 − cos(size/2))·blend)``: the spot mask's edge and width in cosine."""
    cos_half = float(np.cos(0.5 * spot_size))
    return cos_half, max((1.0 - cos_half) * spot_blend, 1e-8)


def cone_mask(cos_to_axis, cos_half, width):
    """``smoothstep((cos θ − cos_half)/width)`` (Cycles ``spot_light_attenuation``)."""
    x = np.clip((asf(cos_to_axis) - cos_half) / width, 0.0, 1.0)
    return x * x * (3.0 - 2.0 * x)


def spot_cone_falloff(cos_to_axis, spot_size, spot_blend):
    """Blender's spot mask for the cosine to the spot axis (EEVEE ``light_spot_attenuation``)."""
    return cone_mask(cos_to_axis, *spot_cone(spot_size, spot_blend))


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


def cap_irradiance(cos_theta, sin2_sigma):
    """``E/(π L sin²σ)``: the irradiance of a uniform cone of directions of radiance L and half
    angle σ at a point whose normal makes θ with the cone's axis, the cone clipped to the point's
    upper hemisphere, over that of the whole cone seen head on — the spherical cap's illuminance
    with horizon (Snyder 1996, "Area light sources for real-time graphics"; Lagarde & de Rousiers
    2014, "Moving Frostbite to PBR" §4.7.2). With x = cot σ, y = −x cot θ:

        cos θ ≥ sin σ:        π sin²σ cos θ                         (the cap above the horizon)
        |cos θ| < sin σ:      sin²σ (cos θ acos y − x sin θ √(1−y²)) + atan(sin θ √(1−y²) / x)
        cos θ ≤ −sin σ:       0

    It tends to ``max(cos θ, 0)`` as σ → 0 (a point light) and is exact for any emitter that fills
    such a cone with constant radiance: a sphere, or a disk facing the point."""
    c = np.clip(asf(cos_theta), -1.0, 1.0)
    s2 = np.clip(asf(sin2_sigma), 0.0, 1.0)
    sin_s = np.sqrt(s2)
    band = (np.abs(c) < sin_s) & (s2 > 1e-12)
    sin_t = np.sqrt(np.maximum(1.0 - c * c, 1e-24))
    x = np.sqrt(1.0 - s2) / np.where(band, sin_s, 1.0)
    y = np.clip(-x * c / sin_t, -1.0, 1.0)
    root = sin_t * np.sqrt(1.0 - y * y)
    clipped = s2 * (c * np.arccos(y) - x * root) + np.arctan2(root, x)
    return np.where(band, clipped / (np.pi * np.where(band, s2, 1.0)), np.maximum(c, 0.0))


def local_light_irradiance(dist2, cos_theta, radius=0.0, soft=False):
    """``E/I`` as ``(falloff, cap)``: the irradiance per unit intensity that a point or spot light of radius r gives a
    receiver at squared distance d² from its centre whose normal makes θ with the direction to
    it, as Cycles 5.0 evaluates it (``kernel/light/point.h``): radiance ``L = I/(πr²)`` (eval_fac
    ``1/(π·4πr²)`` of the power P = 4πI, ``scene/light.cpp``), over

    * a sphere of radius r (``use_soft_falloff`` off): a cap of ``sin²σ = r²/d²``, so
      ``E = I/d² · cap``; inside it (d ≤ r) the whole hemisphere, ``E = πL = I/r²``;
    * a disk of radius r facing the receiver (soft falloff, the default): ``sin²σ = r²/(r²+d²)``,
      so ``E = I/(d² + r²) · cap`` — the soft ``1/(d² + r²)`` falloff head on;

    with ``cap`` = :func:`cap_irradiance`. r = 0 is the point light, ``I·max(cos θ, 0)/d²``.
    Returns ``(falloff, cap)``, their product E/I (the falloff 1/d², 1/(d² + r²) or 1/r²; cap 1
    inside the sphere)."""
    d2 = np.maximum(asf(dist2), 1e-24)
    r2 = float(radius) ** 2
    cap = cap_irradiance(cos_theta, cap_half_angle_sin2(d2, radius, soft))
    if soft:
        return 1.0 / (d2 + r2), cap
    inside = d2 <= r2
    return np.where(inside, 1.0 / max(r2, 1e-24), 1.0 / d2), np.where(inside, 1.0, cap)


#: nodes of the quadrature of a spot's cone mask over its light's cap (spot_cap_mask)
CAP_MASK_NODES = 32


def cap_half_angle_sin2(dist2, radius, soft):
    """sin²σ of the cone of directions a point or spot light of radius r fills seen from squared
    distance d²: r²/(d² + r²) for the facing disk (soft falloff), r²/d² for the sphere (1 inside)."""
    d2 = np.maximum(asf(dist2), 1e-24)
    r2 = float(radius) ** 2
    return r2 / (d2 + r2) if soft else np.minimum(r2 / d2, 1.0)


def spot_cap_mask(to_light, normals, sin2_sigma, spot_axis, cos_half, width, nodes=CAP_MASK_NODES):
    """A spot's cone mask averaged over its light's cap, as Cycles applies it per light sample
    (``kernel/light/spot.h``: the mask of the direction from each point of the disk or sphere to
    the receiver): ``∫ m(−ω) n·ω dω / ∫ n·ω dω`` over the cap of half angle σ about ``to_light``;
    ``(cos_half, width)`` from :func:`spot_cone`.

    The mask depends only on the angle t of ω to b = −axis, so the cap is cut into the arcs of the
    circles about b: at t the arc within σ of the cap's centre (at β from b) spans azimuths
    |ψ| ≤ ψ₀, ``cos ψ₀ = (cos σ − cos t cos β)/(sin t sin β)``, and ``∫ n·ω dψ`` over it is
    ``2ψ₀ cos t (n·b) + 2 sin ψ₀ sin t (n·e)``, e the unit direction of the centre across b (the
    horizon is not clipped: each arc's weight floored at 0). t runs over [β − σ, β + σ], by a
    ``nodes``-point midpoint rule on t = t₀ + (t₁ − t₀)(1 − cos πu)/2 (denser at the ends, where
    ψ₀ has its square roots). Where that range is all inside the cone's full strength (or all
    outside it) the mask is 1 (or 0) exactly; σ = 0 gives the mask of the centre's direction."""
    l = normalize(asf(to_light))
    b = -np.asarray(spot_axis, np.float64)
    s2 = np.broadcast_to(np.clip(asf(sin2_sigma), 0.0, 1.0), l.shape[:-1])
    beta = np.arccos(np.clip(dot(l, b), -1.0, 1.0))
    sigma = np.arcsin(np.sqrt(s2))
    out = np.where(np.cos(np.minimum(beta + sigma, np.pi)) >= cos_half + width, 1.0, 0.0)
    mixed = (out == 0.0) & (np.cos(np.maximum(beta - sigma, 0.0)) > cos_half) & (sigma > 0.0)
    point = (out == 0.0) & (sigma <= 0.0)
    out = np.where(point, cone_mask(dot(l, b), cos_half, width), out)
    if not mixed.any():
        return out
    l, beta, sigma = l[mixed], beta[mixed], sigma[mixed]
    nrm = np.broadcast_to(asf(normals), mixed.shape + (3,))[mixed]
    e = normalize(l - dot(l, b)[:, None] * b, fallback=normalize(np.cross(b, [1.0, 0.0, 0.0] if abs(b[0]) < 0.9
                                                                               else [0.0, 1.0, 0.0])))
    nb, ne = nrm @ b, dot(nrm, e)
    t0, t1 = np.maximum(beta - sigma, 0.0), np.minimum(beta + sigma, np.pi)
    num = np.zeros(l.shape[0])
    den = np.zeros(l.shape[0])
    for k in range(nodes):
        u = (k + 0.5) / nodes
        t = t0 + (t1 - t0) * 0.5 * (1.0 - np.cos(np.pi * u))
        dt = (t1 - t0) * 0.5 * np.pi * np.sin(np.pi * u) / nodes
        st, ct = np.sin(t), np.cos(t)
        q = st * np.sin(beta)
        c = (np.cos(sigma) - ct * np.cos(beta)) / np.where(q > 1e-12, q, 1.0)
        c = np.where(q > 1e-12, c, np.where(np.cos(sigma) - ct * np.cos(beta) > 0.0, 2.0, -2.0))
        psi = np.arccos(np.clip(c, -1.0, 1.0))
        arc = np.maximum(2.0 * psi * ct * nb + 2.0 * np.sin(psi) * st * ne, 0.0) * st * dt
        num += cone_mask(ct, cos_half, width) * arc
        den += arc
    centre = cone_mask(dot(l, b), cos_half, width)
    out = out.copy()
    out[mixed] = np.where(den > 0.0, num / np.where(den > 0.0, den, 1.0), centre)
    return out


def spot_shape_mask(to_light, normals, dist2, radius, soft, spot_axis, cos_half, width):
    """A spot light of radius r's cone mask at receivers at squared distance d² with ``normals``:
    :func:`spot_cap_mask` over the cap the light fills (:func:`cap_half_angle_sin2`), and 1 inside
    its sphere (soft falloff off), where Cycles applies no cone (``kernel/light/spot.h``)."""
    mask = spot_cap_mask(to_light, normals, cap_half_angle_sin2(dist2, radius, soft), spot_axis, cos_half, width)
    return mask if soft else np.where(asf(dist2) <= float(radius) ** 2, 1.0, mask)


def local_light_texel_flux(positions, light_position, face_axis, fov, resolution, intensity_rgb,
                           spot=None, window=1.0, normals=None, radius=0.0, soft=False):
    """Incident flux (RGB) of the texels of one perspective RSM face of a point or spot light.

    ``intensity_rgb`` is in W/sr; ``spot = (spot_size, spot_blend)`` applies the cone mask (the
    face's axis is the spot's; with a radius averaged over the light's cap, :func:`spot_cap_mask`);
    ``window`` as in :func:`perspective_texel_solid_angle`.
    A point light: ``Φ = I·Δω``. A light of ``radius`` r > 0 (a sphere, or with ``soft`` the
    facing disk): the texel's irradiance times its area, ``Φ = E(x)·dA``, E from
    :func:`local_light_irradiance` at the texel's normal (turned to face the light: the RSM sees
    the side it lights) and ``dA = Δω·d²/|cos θ_x|`` — I·Δω again as r → 0. Where the light is
    partly below the texel's horizon (cap > cos θ_x) cos θ_x is floored at the texel's angular size
    √Δω, where its footprint stops growing.
    Also returns the unit direction from each texel towards the light('s centre).
    """
    omega, c = perspective_texel_solid_angle(positions, light_position, face_axis, fov, resolution, window)
    p = asf(positions)
    mask = 1.0 if spot is None else spot_cone_falloff(c, *spot)
    d = np.asarray(light_position, np.float64) - p
    to_light = normalize(d)
    if radius > 0.0 and normals is not None:
        d2 = np.einsum("...k,...k->...", d, d)
        nrm = normalize(asf(normals))
        facing = np.where(dot(nrm, to_light)[..., None] < 0.0, -nrm, nrm)
        cos_x = dot(facing, to_light)
        if spot is not None:
            mask = spot_shape_mask(to_light, facing, d2, radius, soft, face_axis, *spot_cone(*spot))
        falloff, cap = local_light_irradiance(d2, cos_x, radius, soft)
        # cap/cos θ_x is 1 where the whole light is above the texel's horizon (cap = cos θ_x)
        grazing = np.maximum(cos_x, np.minimum(np.sqrt(omega), cap))
        omega = omega * falloff * d2 * np.where(cap > 0.0, cap / np.maximum(grazing, 1e-30), 0.0)
    flux = (omega * mask)[..., None] * np.asarray(intensity_rgb, dtype=np.float64)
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


# ---- lights whose radius reaches past nearby geometry ----------------------------------------

#: a point or spot light of radius r is cut when geometry comes within CUT_REACH·r of its centre
CUT_REACH = 1.5
#: the pieces of a cut light: ± its three local axes
CUT_PIECES = 6
#: a triangle the light's centre is in front of counts as this many times its height farther
#: (cut_distance)
CUT_FRONT = 4.0


def point_triangle_distance(p, tri):
    """Distance (T,) from point ``p`` (3,) to each triangle of ``tri`` (T, 3, 3): to its plane where
    p projects inside it, else to the nearest of its three edges (segment distance; Ericson,
    *Real-Time Collision Detection* §5.1.5, taken region by region). Degenerate triangles fall back
    to their edges."""
    p = np.asarray(p, np.float64)
    a, b, c = (np.asarray(tri, np.float64)[:, i] for i in range(3))
    n = np.cross(b - a, c - a)
    nn = np.einsum("ij,ij->i", n, n)
    ok = nn > 1e-30
    unit = n / np.sqrt(np.where(ok, nn, 1.0))[:, None]
    h = np.einsum("ij,ij->i", p - a, unit)
    q = p - h[:, None] * unit                         # p projected onto each plane
    inside = ok.copy()
    for u, v in ((a, b), (b, c), (c, a)):             # q on the inner side of every edge
        inside &= np.einsum("ij,ij->i", np.cross(v - u, q - u), n) >= 0.0
    best = np.where(inside, np.abs(h), np.inf)
    for u, v in ((a, b), (b, c), (c, a)):
        e = v - u
        t = np.clip(np.einsum("ij,ij->i", p - u, e) / np.maximum(np.einsum("ij,ij->i", e, e), 1e-30), 0.0, 1.0)
        best = np.minimum(best, np.linalg.norm(p - (u + t[:, None] * e), axis=1))
    return best


def cut_distance(p, tri, front=CUT_FRONT):
    """How near each triangle (T, 3, 3) comes to hiding a light at ``p``: its distance d
    (:func:`point_triangle_distance`) where p is behind it (its face normal turned away: the
    inside of a fixture, the back of a wall), ``d + front·h`` where p is at height h in front of it.
    A surface the light faces hides nothing of it from the receivers it faces that its own shape
    does not (a floor across its sphere: :func:`cap_irradiance` clips the sphere at each receiver's
    horizon, exact uncut), so only a surface close to its plane on the light's side counts, and
    the measure is continuous as the light crosses a surface's plane (h = 0 on both sides)."""
    tri = np.asarray(tri, np.float64)
    n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    h = np.einsum("ij,ij->i", np.asarray(p, np.float64) - tri[:, 0], n) / np.maximum(np.linalg.norm(n, axis=1), 1e-30)
    return point_triangle_distance(p, tri) + front * np.maximum(h, 0.0)


def cut_spread(nearest, radius, reach=CUT_REACH):
    """How far a point or spot light of radius r is cut, 0…1, from the distance of the geometry
    nearest its centre: 0 (whole) at ``reach·r`` and beyond, rising linearly to 1 at r (the geometry
    touching its sphere) and held there closer in — continuous in the distance, so the pieces'
    offsets (:func:`cut_offsets`) grow from 0 as geometry comes near."""
    r = float(radius)
    if not r > 0.0 or not np.isfinite(nearest):
        return 0.0
    return float(np.clip((reach * r - float(nearest)) / ((reach - 1.0) * r), 0.0, 1.0))


def cut_offsets(radius, spread, frame):
    """(offsets (CUT_PIECES, 3), piece radius) of a light of radius r cut ``spread`` (0…1) of the
    way: one piece along each of ± the light's three local axes (``frame`` rows), at
    ``spread·r/√2`` from the centre — a disk's rms radius, where a sixth of a sphere's visible disk
    sits on average — each of the light's radius r (a smaller one lights the fixture's own outside,
    right by a piece, far more than the part of the sphere past it does: the bounce doubles). At
    spread 0 the six pieces coincide with the light: each a sixth of it, together exactly the light."""
    axes = np.asarray(frame, np.float64)
    dirs = np.concatenate([axes, -axes])[[0, 3, 1, 4, 2, 5]]
    return dirs * (spread * float(radius) / np.sqrt(2.0)), float(radius)
