"""Per-tile VSGL culling with an error bound (issue 6; vsgl-math.md §4.1, §4.4).

The image is cut into ``tile × tile`` pixel tiles. For every tile T and VSGL l an upper bound
``B_{T,l} ≥ max_{x∈T, c} L_{l,c}(x)`` of the VSGL's outgoing radiance at any pixel of the tile is
formed from the tile's bounding sphere, normal cone, smallest GGX α and n·v, and largest albedo
and specular colour. In each tile the VSGLs with the smallest bounds are dropped, a whole
threshold bucket at a time (:func:`select`), while their sum stays within ``ε·L_ref``, so at
every pixel and in every channel

    |L_all(x) − L_kept(x)| ≤ Σ_{l culled in T} B_{T,l} ≤ ε·L_ref,

where ``L_ref`` is the frame's mean indirect radiance (largest channel), estimated from a fixed
:data:`REFERENCE_GRID`² grid of pixels. The decision depends only on the frame's data, so a
static scene culls the same VSGLs every frame (no flicker).

Bounds (per unit J, before albedo; ``σ̂² = max(σ², floor)``, d ≥ d_min, ``I`` = SG integral):

* ``I(η_V)/σ̃² ≤ T₁ = min(4π/σ̂², 2π/d_min²)`` because ``I(η) ≤ min(4π, 2π/η)`` and
  ``η_V σ̃² = d²`` (§4.1).
* Overlap of the emission lobe ``G(ω; −ξ_e, η)`` with the cap ``G(ω; ω_c, η_V)``, split at
  β = θ₀/2 (θ₀ the smallest angle between the emission axis and the tile as seen from μ):
  ``∫G·G_V/σ̃² ≤ Ω = min(T₁, T₁·e^{η(cos β − 1)} + I(η)·min(1/σ̂², 1/(e(1 − cos β)d_min²)))``
  (inside the β-cone the emission lobe is at most ``e^{η(cos β − 1)}``; outside, the cap is at
  most ``e^{−η_V(1 − cos β)}`` and ``y·e^{−k d² y} ≤ 1/(e k d²)``).
* Diffuse: Eq. 3 ≤ ``T₁·e(cos θ₀)·cos⁺/π`` with ``e`` the cluster's emission
  (:func:`sg.lambert_cluster_emission`, largest at the smallest emission angle θ₀) and cos⁺ the
  largest receiver cosine towards the VSGL over the normal cone; the SG-light forms ≤ ``F_D·Ω/π``.
* Glossy (GGX): every model is ``coef × (lobe ≤ 1) × ∫G·G_V`` with ``coef ≤ D_peak G₂/(4 n·v)``;
  height-correlated Smith gives ``coef ≤ 1/(2πα²·min(s(n·v), 2 n·v))``, s(z) = √(α² + (1−α²)z²),
  largest at the tile's smallest α and n·v; so glossy ≤ ``F_G·coef_max·Ω``.
* Glossy, direction: γ, the smallest angle between the tile's mirror-direction cone and the
  product axis ξ_m, bounds the receiver lobe there — the ASG (pg2015), the reflection SG (sg),
  the filtered NDF (sg2024) — and a mirror shows at most the VSGL's radiance E·a
  (:func:`_directional_glossy`); without these every glossy receiver would keep every VSGL.
  asg-asg has no direction factor, so it culls far less.
* Planar (pg2015 plus boxes): a flat diffuse cluster's box under a smooth receiver adds at most
  ``coef·8π I(η)/A`` at any distance (:func:`box_bound`), 0 where the tile is behind its plane,
  every mirror direction points away from it or the box lies outside every pixel's lobe cone.
* Planar, diffuse: Eq. 3's emission cosine smoothed by the texels' spread s along the axis
  (sg.spread_cosine) is at most ``min(1, cos⁺θ₀ + s/(√(2π)d_min))`` (sg.spread_cosine_bound).
* Planar, diffuse: near a flat diffuse cluster the kernel blends in the box's form factor
  (core/planar.box_diffuse), at most ``(2I(η)/A)·min(1, R²/d_min²)`` (the projected solid angle
  of the box's bounding sphere of radius R over π), 0 where the tile is behind its plane or
  beyond the fade's NEAR_NONE·R (:func:`box_diffuse_bound`); a blend of two weights is below
  the larger of their bounds.
``F_D``, ``F_G`` (:data:`LOBE_FACTORS`) absorb the closed-form integrals' overshoot of the exact
ones (the capped ASG × SG form reaches 1.157·I(κ) at κ = 1; the erfc clamped-cosine form stays
within 1 + 10⁻⁹ of I(κ)/π); ``tests/core/test_culling.py`` checks every bound against the shading
kernel itself on random and adversarial pairs. Angles and ``1 − cos`` are taken in stable forms
(``2 sin²(θ/2)``), less :data:`ANGLE_SLACK` for the float32 twin.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .numerics import FLT_MAX, FLT_MIN, SHARPNESS_MAX, dot, normalize
from .principled import fresnel_ratio_bound
from .sg import lambert_cluster_emission, lambert_emission_ratio_bound, sg_integral, spread_cosine_bound
from .planar import BOX_REACH, NEAR_NONE, box_radiance
from .shading import PAPER_LOBES, planar_boxes, planar_spread
from .vsgl import DIFFUSE, VSGLSet

#: tile side in pixels (the GLSL kernel looks tiles up by ``pixel // TILE``)
TILE = 16
#: L_ref is estimated from a fixed REFERENCE_GRID × REFERENCE_GRID grid of pixels shaded in full
REFERENCE_GRID = 32
#: (diffuse, glossy) overshoot factors of each receiver model's closed forms over ∫G·G_V
LOBE_FACTORS = {"pg2015": (1.0, 1.2), "sg": (1.05, 1.0), "asg-asg": (1.05, 1.2),
                "sg2024": (1.05, 1.0), "planar": (1.0, 1.2)}
#: low float32 bits dropped to form the threshold buckets (:func:`bucket`)
BUCKET_SHIFT = 21
#: radians taken off every angular gap: covers float32 acos near ±1 in the GLSL twin
ANGLE_SLACK = 1e-3
#: frames that would shade more than this share of their pairs shade them all: walking the keep
#: bits costs the GLSL kernel 20–25 % more per kept pair on llvmpipe, so at 74–80 % kept the
#: culled frame is no faster (bench/savings.py, bench/backends.py; README)
WORTH_IT = 0.7
#: bound pairs per block (memory stays O(block) at any resolution)
BLOCK_PAIRS = 1 << 18


@dataclass
class TileCulling:
    """Which VSGLs each tile of a ``width × height`` image keeps.

    ``keep`` (n_tiles, K) bool, tiles row-major (``tiles = (tiles_x, tiles_y)``, ``tile`` pixels
    a side); ``pixels`` (n_tiles,) covered pixels per tile; ``error_bound`` (n_tiles,) the
    per-pixel bound Σ culled B of each tile; ``reference`` L_ref; ``tolerance`` ε.
    """
    keep: np.ndarray
    pixels: np.ndarray
    reference: float
    tolerance: float
    width: int
    height: int
    error_bound: np.ndarray
    tile: int = TILE

    @property
    def tiles(self):
        return -(-self.width // self.tile), -(-self.height // self.tile)

    @property
    def kept_fraction(self):
        """Share of the covered (pixel, VSGL) pairs that are shaded."""
        total = float(self.pixels.sum()) * self.keep.shape[1]
        return float(self.pixels @ self.keep.sum(1)) / total if total else 0.0

    def tile_of_pixel(self):
        """Tile id of every flat row-major pixel."""
        return tile_ids(self.width, self.height, self.tile)[0]

    def mask_words(self):
        """(n_tiles, ⌈K/64⌉, 4) float32: each tile's keep bits, 16 per value (bit b of value c of
        word q is VSGL 64q + 16c + b), exact in float32 — the mask texture the GLSL kernel reads."""
        return mask_words(self.keep)


def worth_it(tc):
    """Whether a frame's culling saves enough to be used (:data:`WORTH_IT`): a fixed function of
    the frame's data, so both backends and every frame decide alike."""
    return tc.kept_fraction <= WORTH_IT


def mask_words(keep):
    """:meth:`TileCulling.mask_words` of a (n_tiles, K) keep mask."""
    n, k = keep.shape
    q = max(1, -(-k // 64))
    bits = np.zeros((n, q * 64), bool)
    bits[:, :k] = keep
    weights = (1 << np.arange(16)).astype(np.float64)
    return (bits.reshape(n, q, 4, 16) * weights).sum(-1).astype(np.float32)


def tile_ids(width, height, tile=TILE):
    """Tile id of each flat row-major pixel, and (tiles_x, tiles_y)."""
    tx, ty = -(-int(width) // tile), -(-int(height) // tile)
    y, x = np.divmod(np.arange(int(width) * int(height)), int(width))
    return ((y // tile) * tx + x // tile).astype(np.int64), (tx, ty)


def _angle(cos):
    return np.arccos(np.clip(cos, -1.0, 1.0))


class _TileReducer:
    """Per-tile reductions of per-pixel values: pixels sorted by tile once, then ``reduceat``
    (``ufunc.at`` is an order of magnitude slower)."""

    def __init__(self, t, n_tiles):
        self.order = np.argsort(t, kind="stable")
        ts = t[self.order]
        self.starts = np.flatnonzero(np.r_[True, ts[1:] != ts[:-1]]) if ts.size else np.zeros(0, int)
        self.tiles = ts[self.starts]
        self.n_tiles = n_tiles

    def __call__(self, ufunc, values, fill, mask=None):
        values = np.asarray(values, np.float64)
        out = np.full((self.n_tiles,) + values.shape[1:], float(fill))
        if mask is not None:                       # excluded pixels take the neutral value
            values = np.where(mask.reshape(mask.shape + (1,) * (values.ndim - 1)), values, fill)
        if self.starts.size:
            out[self.tiles] = ufunc.reduceat(values[self.order], self.starts, axis=0)
        return out


def tile_stats(gbuffer, origin, ids, n_tiles):
    """Per-tile bounding sphere, normal and mirror-direction cones, α and n·v range, largest
    colours (float64). Only covered pixels count; a tile without any has ``count`` 0. Positions
    are about ``origin``."""
    valid = gbuffer.valid
    t = ids[valid]
    red = _TileReducer(t, n_tiles)
    x = gbuffer.position[valid] - origin
    n = normalize(gbuffer.normal[valid])
    v = normalize(gbuffer.view[valid])
    count = np.bincount(t, minlength=n_tiles)
    used = count > 0
    lo = np.where(used[:, None], red(np.minimum, x, np.inf), 0.0)
    hi = np.where(used[:, None], red(np.maximum, x, -np.inf), 0.0)
    centre = 0.5 * (lo + hi)
    radius = 0.5 * np.sqrt(dot(hi - lo, hi - lo))

    def cone(d, mask=None):
        """(axis, half-angle) of unit vectors d; a degenerate mean (opposed vectors) spans all."""
        total = red(np.add, d, 0.0, mask)
        axis = normalize(total)
        mincos = red(np.minimum, dot(d, axis[t]), 1.0, mask)
        k = count if mask is None else np.bincount(t[mask], minlength=n_tiles)
        return axis, np.where(np.sqrt(dot(total, total)) > 1e-6 * np.maximum(k, 1), _angle(mincos), np.pi)

    axis, half = cone(n)
    nv = dot(n, v)
    front = nv > 0
    # cone of the mirror directions z = reflect(−v, n) of the front-facing pixels (the ASG axis)
    z_axis, z_half = cone(normalize(2.0 * nv[:, None] * n - v), front)
    nv_min = red(np.minimum, nv, 1.0, front)
    alpha = np.clip(gbuffer.alpha[valid], 2.0 ** -31, 1.0)
    # a coat lobe widens the tile's α range and adds its factor to the specular bound: each lobe
    # is bounded at the tile's smallest α with the sum of the lobes' largest factors
    coat = np.maximum(gbuffer.coat[valid], 0.0)
    alpha_c = np.where(coat > 0, np.clip(gbuffer.coat_alpha[valid], 2.0 ** -31, 1.0), alpha)
    # the base lobe's per-light Fresnel is at most fresnel_ratio_bound × its lobe average
    r_max = 1.0 if gbuffer.fresnel is None else fresnel_ratio_bound(gbuffer.fresnel[valid])
    return {"count": count, "centre": centre, "radius": radius, "axis": axis, "half": half,
            "z_axis": z_axis, "z_half": z_half, "nv_min": nv_min,
            "alpha_min": red(np.minimum, np.minimum(alpha, alpha_c), 1.0),
            "alpha_max": red(np.maximum, np.maximum(alpha, alpha_c), 2.0 ** -31),
            "rho_d": red(np.maximum, np.max(np.maximum(gbuffer.albedo[valid], 0.0), -1), 0.0),
            "rho_s": red(np.maximum, np.max(np.maximum(gbuffer.specular[valid], 0.0), -1) * r_max + coat, 0.0)}


def glossy_coefficient_bound(alpha, nv):
    """``max coef = 1/(2πα²·min(s(n·v), 2·max(n·v, 10⁻⁶)))`` over every glossy model (module
    docstring): the ASG/SG models' ``s`` takes n·v as it is, the sg2024 kernel floors it at 1e-6."""
    a = np.clip(alpha, 2.0 ** -31, 1.0)
    z = np.maximum(nv, 0.0)
    s = np.sqrt(a * a + (1.0 - a * a) * z * z)
    return 1.0 / (2.0 * np.pi * a * a * np.minimum(s, 2.0 * np.maximum(z, 1e-6)))


def asg_direction_bound(gap, mu_c):
    """``cos γ·e^{−μ_c sin²γ}`` (0 beyond γ = π/2) ≥ the ASG of the pg2015 product at an axis at
    least γ from the ASG's z (its smallest bandwidth is μ_c); decreasing in γ."""
    g = np.clip(gap, 0.0, 0.5 * np.pi)
    return np.cos(g) * np.exp(-mu_c * np.sin(g) ** 2)


def box_bound(coef, stats, sel, vsgls, rough_cutoff, u, theta_t, d_min):
    """The planar model's glossy weight of a flat Lambertian cluster (core/planar.box_glossy, ×
    its box weight) at any pixel of the tiles ``sel``: the mass in the box ≤ 1 over the lobe's
    share above the horizon ≥ ½, the ASG's integral ≤ 2π and Ccoef ≤ ``coef`` (tiles,) give
    ``coef·4π·(2I(η)/A)`` (:func:`planar.box_radiance`, as the kernel takes it). It is 0 where no pixel can see the box: the tile's sphere behind its
    plane; every mirror direction of the tile's cone pointing away from it (``z·n̄ ≥ 0``); or the
    box outside every pixel's lobe cone — box_glossy keeps a box only within ``A + B`` of the
    lobe axis (A = asin(R/d) its bounding sphere, B = √2·BOX_REACH·σ at most, σ² = 2α²/(1 − α²)
    the lobe's wider variance, largest at the tile's largest α), and every pixel's axis is at
    least ``∠(z̄, −u) − θ_z − θ_t`` from the direction to the box's centre (``u``, ``θ_t`` and
    ``d_min`` as in :func:`pair_bounds`). Tiles whose receivers all take the rough shortcut get
    0 (it has no box)."""
    normal, _, _, half, weight = planar_boxes(vsgls, np.float64)
    b = coef[:, None] * (4.0 * np.pi * box_radiance(np.asarray(vsgls.sharpness, np.float64), half) * weight)[None, :]
    height = dot(stats["centre"][sel][:, None, :] - np.asarray(vsgls.mean, np.float64)[None], normal[None])
    behind = height + stats["radius"][sel][:, None] <= 0.0
    z_axis, z_half = stats["z_axis"][sel][:, None, :], stats["z_half"][sel][:, None]
    away = _angle(dot(z_axis, normal[None])) + z_half + ANGLE_SLACK <= 0.5 * np.pi
    a2 = np.minimum(stats["alpha_max"][sel] ** 2, 1.0 - 1e-12)
    cone_b = np.minimum(np.sqrt(2.0) * BOX_REACH * np.sqrt(2.0 * a2 / (1.0 - a2)), 0.5 * np.pi)[:, None]
    r_box = np.hypot(half[:, 0], half[:, 1])[None, :]
    with np.errstate(divide="ignore"):
        cone_a = np.where(d_min > r_box, np.arcsin(np.clip(r_box / np.maximum(d_min, 1e-300), 0.0, 1.0)), np.pi)
    outside = _angle(-dot(u, z_axis)) - z_half - theta_t - cone_a - cone_b - ANGLE_SLACK > 0.0
    b = np.where(behind | away | outside, 0.0, b)
    if rough_cutoff is not None:
        b = np.where((stats["alpha_min"][sel] >= rough_cutoff)[:, None], 0.0, b)
    return b


def box_diffuse_bound(stats, sel, vsgls, d_min):
    """The planar model's diffuse weight of a flat Lambertian cluster's box (core/planar.box_diffuse
    × 2I(η)/A × its weight, as core/shading.near_diffuse blends it in) at any pixel of the tiles
    ``sel``: F/π ≤ min(1, R²/d_min²) with R the box's half-diagonal; 0 where the tile's sphere is
    behind the box's plane or at least NEAR_NONE·R from its mean (no pixel takes the box there)."""
    normal, _, _, half, weight = planar_boxes(vsgls, np.float64)
    r2 = (half[:, 0] ** 2 + half[:, 1] ** 2)[None, :]
    dm2 = d_min * d_min
    cover = np.where(dm2 > r2, r2 / np.where(dm2 > r2, dm2, 1.0), 1.0)
    b = (box_radiance(np.asarray(vsgls.sharpness, np.float64), half) * weight)[None, :] * cover
    height = dot(stats["centre"][sel][:, None, :] - np.asarray(vsgls.mean, np.float64)[None], normal[None])
    behind = height + stats["radius"][sel][:, None] <= 0.0
    return np.where(behind | (dm2 >= NEAR_NONE * NEAR_NONE * r2), 0.0, b)


def pair_bounds(stats, vsgls: VSGLSet, floor, model="pg2015", tiles=None, rough_cutoff=None):
    """``B`` (n_tiles, K): upper bound of VSGL l's radiance (largest channel) at any covered
    pixel of each tile, module docstring. ``tiles`` restricts to those tile ids;
    ``rough_cutoff`` is the shading's (its shortcut has no ASG, so no direction factor)."""
    sel = np.arange(len(stats["count"])) if tiles is None else np.asarray(tiles)
    fd, fg = LOBE_FACTORS[model]
    mu = np.asarray(vsgls.mean, np.float64)
    axis = normalize(np.asarray(vsgls.axis, np.float64))
    eta = np.asarray(vsgls.sharpness, np.float64)
    s2 = np.maximum(np.asarray(vsgls.variance, np.float64), floor)
    jmax = np.max(np.maximum(vsgls.intensity, 0.0), -1)
    diffuse_vsgl = np.asarray(vsgls.component) == DIFFUSE
    i_eta = sg_integral(eta)

    c = stats["centre"][sel]
    r = stats["radius"][sel]
    ell = c[:, None, :] - mu[None, :, :]                       # μ → tile centre
    dist = np.sqrt(dot(ell, ell))
    u = ell / np.maximum(dist, 1e-300)[..., None]
    d_min = np.maximum(dist - r[:, None], 0.0)
    # within the kernel's near radius ω_c is n, anything: float32's floor is the larger one
    inside = d_min * d_min <= max(floor, FLT_MIN * 1e8)
    theta_t = np.where(dist > r[:, None], np.arcsin(np.clip(r[:, None] / np.maximum(dist, 1e-300), 0, 1)),
                       np.pi)
    theta0 = np.where(inside, 0.0, np.maximum(_angle(dot(u, axis[None])) - theta_t - ANGLE_SLACK, 0.0))
    theta_r = np.maximum(_angle(-dot(u, stats["axis"][sel][:, None, :])) - theta_t
                         - stats["half"][sel][:, None] - ANGLE_SLACK, 0.0)
    cos_r = np.where(inside, 1.0, np.cos(np.minimum(theta_r, np.pi)))

    # 1 − cos θ = 2 sin²(θ/2): no cancellation for sharp lobes at small angles
    half2 = 2.0 * np.sin(0.25 * theta0) ** 2                   # 1 − cos β, β = θ₀/2
    with np.errstate(divide="ignore", over="ignore"):
        t1 = np.minimum(4.0 * np.pi / s2[None, :], 2.0 * np.pi / (d_min * d_min))
        tail = np.minimum(1.0 / s2[None, :], 1.0 / (np.e * half2 * d_min * d_min))
    omega = np.minimum(t1, t1 * np.exp(-eta * half2) + i_eta * tail)
    if model in PAPER_LOBES:
        clamped = None
        spread = planar_spread(vsgls, np.float64) if model == "planar" else None
        if spread is not None:
            # the planar model's smoothed emission cosine (sg.spread_cosine) at r ≤ s/d_min
            with np.errstate(divide="ignore"):
                r_max = np.where(d_min > 0.0, spread[None, :] / np.where(d_min > 0.0, d_min, 1.0), np.inf)
            clamped = spread_cosine_bound(np.cos(theta0), r_max)
        eq3 = t1 * lambert_cluster_emission(np.cos(theta0), eta, clamped) * np.maximum(cos_r, 0.0) / np.pi
        b_d = np.where(diffuse_vsgl[None, :], eq3, omega / np.pi)
    else:
        b_d = fd * omega / np.pi
    coef = glossy_coefficient_bound(stats["alpha_min"][sel], stats["nv_min"][sel])
    b_g = fg * coef[:, None] * omega
    if model != "asg-asg":
        b_g = _directional_glossy(model, b_g, omega, coef, stats, sel, vsgls, u, theta_t, theta0, dist,
                                  r, d_min, floor, eta, s2, rough_cutoff)
    # a diffuse VSGL's SG-light forms carry its clamped-cosine emission factor (≤ the ratio bound)
    em = np.where(diffuse_vsgl[None, :], lambert_emission_ratio_bound(eta, np.cos(theta0)), 1.0)
    b_g = b_g * em
    if model == "planar" and vsgls.covariance is not None:
        b_g = np.maximum(b_g, box_bound(coef, stats, sel, vsgls, rough_cutoff, u, theta_t, d_min))
        b_d = np.maximum(b_d, box_diffuse_bound(stats, sel, vsgls, d_min))
    if model not in PAPER_LOBES:
        b_d = b_d * em
    b = jmax[None, :] * (stats["rho_d"][sel][:, None] * b_d + stats["rho_s"][sel][:, None] * b_g)
    b = np.where((stats["count"][sel] > 0)[:, None], b, 0.0)
    return np.where(np.isfinite(b), b, np.inf)


def _directional_glossy(model, b_g, omega, coef, stats, sel, vsgls, u, theta_t, theta0, dist, r, d_min,
                        floor, eta, s2, rough_cutoff):
    """Glossy bounds that know where the receiver's lobe points (all but asg-asg).

    Common: the product axis ξ_m lies within δ = asin(η/η_V) of ω_c (the cap is η_V ω_c plus a
    vector of length η), ω_c within θ_t of −u, and the mirror direction z within the tile's cone
    θ_z, so the angle γ between ξ_m and z is at least ``∠(z̄, −u) − θ_t − δ − θ_z``; η_V, κ ≥ η_V − η
    and the lobe bandwidths are taken at their smallest over the tile. The mirror limit: Eq. 2's
    ``π·ASG/√((λ+ν)(μ+ν)) ≤ π/√(λμ)`` and ``coef·π/√(λμ) ≤ 2n·v/((1 − α²)s(n·v)) ≤ 2/(1 − α²)``
    (the cap ratio turns clamped bandwidths back into the true ``λ_h/(4n·v²)``, ``λ_h/4``), so
    glossy ≤ E·a·2/(1 − α²) — a mirror shows the VSGL's radiance, no more — with
    ``a ≤ exp(−2 sin²(θ₀/2)·ηη_V/(η + η_V))`` from Eq. 1's ``log a = −ηη_V|ξ − ω_c|²/(κ + η + η_V)``.

    * pg2015: × the ASG at ξ_m, ``≤ cos γ·e^{−μ_c sin²γ}`` (its smallest bandwidth
      μ_c = μν/(μ + ν), μ = λ_h/4, ν = κ/2), and ≤ the mirror limit;
    * sg: the reflection SG (z, η_r) against the light SG, split at γ/2:
      ``∫G_r G_m ≤ I(κ)e^{−η_r k} + e^{−κ k}I(η_r)``, k = 2 sin²(γ/4), where ``coef·I(η_r)`` obeys the
      mirror limit × 2 (η_r = 2√(λμ) may be clamped to 2^41 from up to 2^42);
    * sg2024: the filtered NDF ``1/(π√det A_f q²)`` with ``q ≥ cos²(γ/2) + sin²(γ/2)/Λ``, since the
      half vector is at least γ/2 from n and A_f's eigenvalues are at most
      ``Λ = f(β + 1/(2κ w_z²))``, f(a) = a/(1 + a) (M's eigenvalues are 1/4 and 1/(4w_z²)).
    None holds for the rough shortcut, so tiles that take it keep ``b_g``.
    """
    var_hi = np.maximum(np.maximum(np.asarray(vsgls.variance, np.float64), max(floor, FLT_MIN * 1e8))[None, :],
                        (dist + r[:, None]) ** 2 * 2.0 ** -41)
    eta_v = d_min * d_min / var_hi
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        delta = np.where(eta_v > eta, np.arcsin(np.clip(eta / eta_v, 0.0, 1.0)), np.pi)
        a_e = np.exp(-2.0 * np.sin(0.5 * theta0) ** 2 * np.where(eta_v > 0, eta * eta_v / (eta + eta_v), 0.0))
    gamma = np.clip(_angle(-dot(u, stats["z_axis"][sel][:, None, :])) - theta_t - delta
                    - stats["z_half"][sel][:, None] - ANGLE_SLACK, 0.0, np.pi)
    a_max = stats["alpha_max"][sel]
    lam_h = np.clip(1.0 / (a_max * a_max) - 1.0, 0.0, 0.5 * SHARPNESS_MAX)[:, None]   # the kernel's clamps
    kappa = np.minimum(np.maximum(eta_v - eta, 0.0), SHARPNESS_MAX)
    with np.errstate(divide="ignore"):
        mirror = a_e * 2.0 / (np.maximum(1.0 - a_max * a_max, 0.0)[:, None] * s2[None, :])
    if model in PAPER_LOBES:
        mu, nu = lam_h / 4.0, 0.5 * kappa
        with np.errstate(invalid="ignore"):
            mu_c = np.where(mu + nu > 0, mu * nu / np.where(mu + nu > 0, mu + nu, 1.0), 0.0)
        bound = asg_direction_bound(gamma, np.minimum(mu_c, 1e30)) * np.minimum(b_g, mirror)
    elif model == "sg":
        k = 2.0 * np.sin(0.25 * gamma) ** 2
        eta_r = np.minimum(0.5 * lam_h, SHARPNESS_MAX)
        split = b_g * np.exp(-eta_r * k) + 2.0 * mirror * np.exp(-kappa * k)
        bound = np.minimum(np.minimum(b_g, 2.0 * mirror), split)
    else:
        a2 = a_max * a_max
        beta = np.where(a2 < 1.0, a2 / np.maximum(1.0 - a2, FLT_MIN), np.inf)[:, None]
        wz = np.maximum(stats["nv_min"][sel], 1e-6)[:, None]
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            lam = beta + 1.0 / (2.0 * kappa * wz * wz)
            big = np.where(np.isfinite(lam), lam / (1.0 + lam), 1.0)
        q = np.cos(0.5 * gamma) ** 2 + np.sin(0.5 * gamma) ** 2 / np.maximum(big, FLT_MIN)
        bound = b_g / np.maximum(q, 1.0) ** 2
    if rough_cutoff is not None:
        bound = np.where((a_max >= rough_cutoff)[:, None], b_g, bound)
    return bound


def sample_pixels(width, height, grid=REFERENCE_GRID):
    """Flat indices of the fixed ``grid × grid`` sample pixels (cell centres, row-major) that
    estimate L_ref — the same pixels on both backends."""
    gx, gy = reference_grid(width, height, grid)
    xs = ((2 * np.arange(gx) + 1) * int(width)) // (2 * gx)      # integer: the GLSL gather's rule
    ys = ((2 * np.arange(gy) + 1) * int(height)) // (2 * gy)
    return (ys[:, None] * int(width) + xs[None, :]).reshape(-1)


def reference_grid(width, height, grid=REFERENCE_GRID):
    """(columns, rows) of the L_ref sample grid."""
    return min(grid, int(width)), min(grid, int(height))


def reference_from_samples(total, covered):
    """``L_ref``: mean over the covered sample pixels of the largest channel of their indirect
    radiance (0 when none is covered: then only pairs bounded by exactly 0 are culled)."""
    total = np.asarray(total, np.float64).reshape(-1, 3)
    covered = np.asarray(covered, bool).reshape(-1)
    if not covered.any():
        return 0.0
    return float(np.mean(np.max(np.where(np.isfinite(total[covered]), total[covered], 0.0), -1)))


def reference_level(gbuffer, width, height, vsgls, model, shade):
    """``L_ref`` of a frame from :func:`sample_pixels`, shaded in full (``shade`` is
    :func:`shading.shade`, float32 as the product path)."""
    if len(vsgls) == 0:
        return 0.0
    idx = sample_pixels(width, height)
    sub = gbuffer.take(idx)
    return reference_from_samples(shade(sub, vsgls, model, dtype=np.float32).total, sub.valid)


def bucket(bounds):
    """Threshold bucket of each bound: its float32 bit pattern without the low
    :data:`BUCKET_SHIFT` bits (the order of non-negative floats is that of their bits, so buckets
    are ordered; 2 mantissa bits leave 4 per octave). Bounds past float32 go to FLT_MAX's."""
    b32 = np.minimum(np.where(np.isfinite(bounds), bounds, np.inf), FLT_MAX).astype(np.float32)
    return (b32.view(np.uint32) >> BUCKET_SHIFT).astype(np.int64)


def select(bounds, budget):
    """Keep mask and per-row error bound (Σ of the culled bounds): drop every pair whose
    :func:`bucket` is at most b*, the largest bucket whose running sum of bounds stays within
    ``budget``. Whole buckets go together, so the choice does not depend on the order of the
    VSGLs, and the GLSL twin needs one pass over a histogram instead of a sort."""
    if bounds.shape[1] == 0:
        return np.zeros(bounds.shape, bool), np.zeros(bounds.shape[0])
    bk = bucket(bounds)
    order = np.argsort(bk, axis=1, kind="stable")
    sb = np.take_along_axis(bk, order, 1)
    cs = np.cumsum(np.take_along_axis(bounds, order, 1), axis=1)
    last = np.ones(sb.shape, bool)
    last[:, :-1] = sb[:, :-1] != sb[:, 1:]            # a bucket's sum is the sum up to its last entry
    best = np.where(last & (cs <= budget), sb, -1).max(1)
    keep = bk > best[:, None]
    return keep, np.where(keep, 0.0, bounds).sum(1)


def cull(gbuffer, width, height, vsgls: VSGLSet, floor, model, tolerance, shade, tile=TILE,
         reference=None, rough_cutoff=None):
    """:class:`TileCulling` for a ``width × height`` G-buffer (flat, row-major) at tolerance ε.

    ``floor`` is the float64 shading σ² floor (the smaller one); ``shade`` the numpy shading
    function used for L_ref (or pass ``reference``). ε = 0 drops only pairs bounded by exactly 0.
    """
    ids, tiles = tile_ids(width, height, tile)
    n_tiles = tiles[0] * tiles[1]
    k = len(vsgls)
    if reference is None:
        reference = reference_level(gbuffer, width, height, vsgls, model, shade)
    budget = max(float(tolerance), 0.0) * reference
    keep = np.zeros((n_tiles, k), bool)
    err = np.zeros(n_tiles)
    stats = tile_stats(gbuffer, vsgls.origin, ids, n_tiles)
    if k:
        block = max(1, BLOCK_PAIRS // k)
        for start in range(0, n_tiles, block):
            rows = np.arange(start, min(n_tiles, start + block))
            keep[rows], err[rows] = select(pair_bounds(stats, vsgls, floor, model, rows, rough_cutoff),
                                            budget)
    pixels = stats["count"]
    keep[pixels == 0] = False
    err[pixels == 0] = 0.0
    return TileCulling(keep, pixels, float(reference), float(tolerance), int(width), int(height),
                       err, tile)
