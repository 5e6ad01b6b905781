"""Planar VSGLs: a flat Lambertian cluster as a uniform rectangle of light, for glossy receivers.

The paper's VSGL is an isotropic Gaussian ball of positions (σ² = tr Σ/2): seen in a sharp
reflection lobe, a wall cut into k-d clusters becomes a row of separate blobs, and near the wall
the ball's lobe points at its centre, not at the wall's foot the receiver reflects (issue 15:
streaks and a reflection that fades before the foot). A diffuse cluster of one flat surface is
better described by what it is, a patch of that surface:

* **Box** (:func:`box_frames`). From the power-weighted covariance Σ of the cluster's texels
  (core/vsgl: second pass about μ) and its mean surface normal n̄: the in-plane 2 × 2 block
  ``C = [tΣt, tΣb; bΣb]`` in the Duff frame (t, b) of n̄, the axes e₁ along the cluster's RSM
  rows (VSGLSet.grid; C's principal axis without it) and e₂ = n̄ × e₁, the variances
  ``λ_i = e_iᵀΣe_i`` along them, and the uniform rectangle of the same second moments, half sides
  ``a_i = √(3λ_i + δ²/4)`` (δ² the area per texel: the texels' centres span one texel less than
  the cluster), area ``A = 4a₁a₂``. The k-d clusters are rectangles of the RSM, so for a
  uniformly lit wall the boxes tile it and their sum is the wall, without the gaps between
  Gaussians of the same variance (spaced 2√3 σ apart, those dip to 45 % between centres).
  Flatness ``f = n̄ᵀΣn̄/(λ₁ + λ₂)``: the weight of the box model, ``w = clip((F₁ − f)/(F₁ − F₀))``,
  is 1 for a flat cluster and 0 for one folded over an edge, which keeps the ball; glossy
  clusters keep it too (their light depends on direction across the box: measured on the
  bench's glossy_glossy, one lobe per box put seams into a mirror's reflection, relMSE 1.97
  against the ball's 1.40; a lobe fitted linearly across the box, 1.75).
* **Glossy receiver × box** (:func:`box_glossy`). The receiver's reflection ASG ``(x, y, z; λx,
  λy)`` (core/lobes.reflection_asg) is a Gaussian of directions with covariance
  ``diag(1/(2λx), 1/(2λy))`` about z. Its axis meets the box's plane at ``y* = x + t z``,
  ``t = h/(−z·n̄)`` with ``h = (x − μ)·n̄`` the receiver's height over the plane; the ray-plane map
  ``dy = t(δ − (δ·n̄)/(z·n̄) z)`` carries the lobe to a Gaussian on the plane about y* (exact at
  any distance for the axis, linear in the lobe's width). A Lambertian box has radiance
  ``L = Φ/(πA)``, so the light the lobe gathers is

      ∫ f cos L dω ≈ Ccoef · (π/√(λxλy)) · P_box · Φ/(πA)

  with ``P_box`` the Gaussian's mass inside the rectangle (:func:`rectangle_mass`) over its mass
  ``P_above ∈ [½, 1]`` above the receiver's horizon (whose trace on the plane is a line: at a
  wall's foot half the lobe maps below the floor, where the surface has no lobe), and Ccoef the
  paper's ``f·cos/(D/D_peak)`` (§4.6) at the box point the lobe meets. No point-light distance
  enters: a receiver at the wall's foot sees the bottom box, however close.
* **Soft edges.** The rectangle is convolved with a Gaussian of standard deviation ``β·a_i``
  (:data:`EDGE_SOFTNESS`), added to the lobe's covariance on the plane: a sum of boxes that
  tiles a plane stays a partition of unity under convolution, so a near-mirror receiver sees the
  boxes blend into each other over a seam instead of a mosaic of steps.

* **Diffuse receiver × box** (:func:`box_diffuse`). A point or ball at the cluster's mean lights
  a receiver beside a large cluster (a wall's foot by a sunlit floor) by the 1/d² and the grazing
  emission cosine of its far centre, where the receiver sees the near part of the floor under a
  wide angle: metres-wide clusters gave such pixels 0.28 of the brute force. The box's exact
  irradiance is ``E = L·F`` with ``L = Φ/(πA)`` and F its projected solid angle, Lambert's
  formula ``F = ½|Σ_j Θ_j n·(p_j × p_{j+1})/|p_j × p_{j+1}||`` (Arvo 1995, Eq. 5; core/lights
  ``polygon_irradiance``) over the rectangle clipped to the receiver's upper hemisphere, with
  ``Θ_j = atan2(|p_j × p_{j+1}|, p_j·p_{j+1})`` (float32 keeps small angles that acos loses).
  The clip is the rectangle's edges cut at the receiver's tangent plane plus the one edge along
  the horizon from where the outline leaves the hemisphere to where it comes back (a convex
  outline crosses it twice or not at all), so no variable-length polygon is formed per pair.
  It is one-sided (0 behind the plane, reached over :data:`FRONT_MIN` of the box's size in
  front of it, where rounding decides the side) and blended into the ball's Eq. 3 from
  :data:`NEAR_FULL` to :data:`NEAR_NONE` half-diagonals R from the mean (:func:`near_weight`),
  where the two agree to O(R²/d²) and the clipped sum would cancel in float32.

Float32: every quantity is formed about the cluster's own mean (the receiver's offset x − μ, a
difference of local-origin positions), and the plane's 2 × 2 covariance from products of unit
vectors and variances — no 3 × 3 eigen-decomposition per pair (the asg-asg lesson); a lobe axis
near the plane's horizon is floored so that t² and the carried axes stay finite.
gpu/shaders/shade.glsl ``box_glossy`` is the GLSL twin.
"""
from __future__ import annotations

import numpy as np

from .numerics import FLT_MAX, FLT_MIN, cross, dot, erfc, normalize, onb_duff
from .sg import sg_integral

#: flatness n̄ᵀΣn̄/(λ₁ + λ₂) at or below which a cluster is all box, and at or above which all ball
FLAT_FULL, FLAT_NONE = 0.01, 0.04
#: the rectangle's edge blur, as a fraction of each half side
EDGE_SOFTNESS = 0.25
#: a receiver lights from a box only this far in front of its plane, in units of its larger half side
FRONT_MIN = 1e-4
#: |z·n̄| floor of a lobe axis meeting the plane, and the bandwidth floor of its covariance
PARALLEL_MIN, BANDWIDTH_MIN = 1e-6, 1e-8
#: a half side is never below this fraction of the other, and a box's narrower side's variance
#: never below its square of the wider's; a box has at least MIN_TEXELS texels
MIN_ASPECT, MIN_TEXELS = 1e-3, 4

#: a diffuse receiver takes the box's form factor up to NEAR_FULL half-diagonals from its mean,
#: blended into the ball's Eq. 3 by NEAR_NONE (bench/near_field.py)
NEAR_FULL, NEAR_NONE = 4.0, 8.0

#: deviations of the lobe's footprint beyond a box's edge from which the box adds nothing
BOX_REACH = 4.0
#: |x| beyond which erf(x) = ±1 and erfc(x) = 0 or 2 in float32 and float64 alike
ERF_CLIP = 6.0
_SQRT2 = np.sqrt(2.0)
_SQRT2PI = np.sqrt(2.0 * np.pi)


def _symmetric(cov):
    """(K, 6) covariances ``(xx, yy, zz, xy, xz, yz)`` → (K, 3, 3)."""
    c = np.asarray(cov, np.float64)
    xx, yy, zz, xy, xz, yz = (c[:, i] for i in range(6))
    return np.stack([np.stack([xx, xy, xz], -1), np.stack([xy, yy, yz], -1),
                     np.stack([xz, yz, zz], -1)], -2)


def box_frames(covariance, normal, lambertian, texels, grid=None):
    """Per VSGL ``(e1, e2, (a1, a2), weight)``: the rectangle's axes (K, 3), half sides (K, 2) and
    box weight (K,) from the (K, 6) power-weighted covariance and the (K, 3) mean normal (module
    docstring); ``lambertian`` (K,) marks the diffuse clusters, the only ones with a box,
    ``texels`` (K,) counts each cluster's texels and ``grid`` (K, 3) (VSGLSet.grid) is the
    direction its RSM rows run along, which orients the box (else the covariance's principal
    axes: a square cell has none, and a box turned off its cell's edges leaves gaps and overlaps
    along the seams). Float64; a cluster without extent gets weight 0."""
    n = normalize(np.asarray(normal, np.float64))
    sig = _symmetric(covariance)
    t, b = onb_duff(n)
    quad = lambda u, w: np.einsum("ki,kij,kj->k", u, sig, w)   # noqa: E731
    cxx, cyy, cxy, cnn = quad(t, t), quad(b, b), quad(t, b), quad(n, n)
    theta = 0.5 * np.arctan2(2.0 * cxy, cxx - cyy)
    e1 = np.cos(theta)[:, None] * t + np.sin(theta)[:, None] * b
    if grid is not None:
        g = np.asarray(grid, np.float64)
        g = g - dot(g, n)[:, None] * n
        gl = np.sqrt(dot(g, g))
        e1 = np.where((gl > 1e-12 * np.sqrt(np.maximum(cxx + cyy, 0.0)))[:, None], g / np.maximum(gl, 1e-300)[:, None], e1)
    e2 = cross(n, e1)
    l1, l2 = np.maximum(quad(e1, e1), 0.0), np.maximum(quad(e2, e2), 0.0)
    # texel centres spaced δ over a side nδ have variance (n² − 1)δ²/12, the side's (nδ)²/12 less
    # δ²/12: without it neighbouring boxes leave a gap of δ/(2n) each, seen by a sharp lobe
    # (δ² ≈ the cluster's area over its texel count, from the first estimate)
    texel2 = 12.0 * np.sqrt(l1 * l2) / np.maximum(np.asarray(texels, np.float64), 1.0)
    a1 = np.sqrt(3.0 * (l1 + texel2 / 12.0))
    a2 = np.sqrt(3.0 * (l2 + texel2 / 12.0))
    big = np.maximum(a1, a2)
    a1, a2 = np.maximum(a1, MIN_ASPECT * big), np.maximum(a2, MIN_ASPECT * big)
    total = l1 + l2
    flat = np.where(total > 0, np.maximum(cnn, 0.0) / np.where(total > 0, total, 1.0), np.inf)
    weight = np.clip((FLAT_NONE - flat) / (FLAT_NONE - FLAT_FULL), 0.0, 1.0)
    # a cluster of under MIN_TEXELS texels, or one only a row wide, has no rectangle its moments
    # can tell (a single texel's covariance is 0 or rounding, whose ratios are anything)
    sized = (np.asarray(texels) >= MIN_TEXELS) & (l2 >= MIN_ASPECT * MIN_ASPECT * l1) & (big > 0)
    weight = np.where(sized & np.asarray(lambertian, bool), weight, 0.0)
    return e1, e2, np.stack([a1, a2], -1), weight


def axial_deviation(covariance, axis):
    """Per VSGL the deviation ``s = √(aᵀΣa)`` of its texels' positions along its (unit) axis a
    from the (K, 6) power-weighted covariance, float64: the spread of the emission cosine that
    core/sg.spread_cosine smooths the clamp by (0 for a flat cluster; a cluster folded over an
    edge or spanning two floors at different heights has its height's spread)."""
    a = normalize(np.asarray(axis, np.float64))
    return np.sqrt(np.maximum(np.einsum("ki,kij,kj->k", a, _symmetric(covariance), a), 0.0))


def box_radiance(eta, half):
    """``2I(η)/A``: a Lambertian box's radiance Φ/(πA) in units of its VSGL's J = Φ/(2π I(η));
    0 for a box of no area (its weight is 0) or one whose radiance float32 cannot hold."""
    area = 4.0 * half[..., 0] * half[..., 1]
    num = 2.0 * sg_integral(eta)
    ok = area * FLT_MAX > num
    return np.where(ok, num / np.where(ok, area, 1.0), 0.0)


#: Abramowitz & Stegun 7.1.28: erf x ≈ 1 − (1 + Σ a_k x^k)^−16, |error| ≤ 3e-7 for x ≥ 0
_AS_ERF = (0.0705230784, 0.0422820123, 0.0092705272, 0.0001520143, 0.0002765672, 0.0000430638)


def box_erf(x):
    """erf by Abramowitz & Stegun 7.1.28 (odd extension; absolute error ≤ 3e-7): no exponential,
    so the four per pair of :func:`rectangle_mass` cost a polynomial and four squarings each —
    the GLSL twin's per-pair cost (gpu/shaders/shade.glsl ``box_erf``), to the same formula."""
    x = np.asarray(x)
    ax = np.minimum(np.abs(x), ERF_CLIP)
    p = np.zeros_like(ax)
    for c in _AS_ERF[::-1]:
        p = (p + c) * ax
    q = 1.0 + p
    q = q * q
    q = q * q
    q = q * q
    q = q * q
    return np.sign(x) * (1.0 - 1.0 / q)


def interval_mass(m, var, a):
    """Mass of N(m, var) in [−a, a], ``½[erf((a − m)/√(2var)) + erf((a + m)/√(2var))]``; 1 when
    the interval holds the Gaussian's BOX_REACH deviations (the GLSL twin takes no erf there)."""
    sd = np.sqrt(np.maximum(var, FLT_MIN))
    s = _SQRT2 * sd
    mass = np.clip(0.5 * (box_erf((a - m) / s) + box_erf((a + m) / s)), 0.0, 1.0)
    return np.where(a - np.abs(m) >= BOX_REACH * sd, 1.0, mass).astype(mass.dtype, copy=False)


def rectangle_mass(u0, v0, cuu, cvv, cuv, a1, a2):
    """Mass of the 2D Gaussian N((u0, v0), [[cuu, cuv], [cuv, cvv]]) in [−a1, a1] × [−a2, a2].

    Exact without correlation; with it, v's conditional Gaussian given u is taken at u's mean
    inside the interval (the truncated normal's mean, ``m + s(φ(α) − φ(β))/Z``): one 1D mass per
    axis, four erf in all.
    """
    dt = np.asarray(u0).dtype
    cuu = np.maximum(cuu, FLT_MIN)
    su = np.sqrt(cuu)
    pu = interval_mass(u0, cuu, a1)
    al = np.clip((-a1 - u0) / su, -ERF_CLIP * _SQRT2, ERF_CLIP * _SQRT2)
    be = np.clip((a1 - u0) / su, -ERF_CLIP * _SQRT2, ERF_CLIP * _SQRT2)
    phi = (np.exp(-0.5 * al * al) - np.exp(-0.5 * be * be)) / _SQRT2PI
    ut = np.where(a1 - np.abs(u0) >= BOX_REACH * su, u0, np.clip(u0 + su * phi / np.maximum(pu, 1e-30), -a1, a1))
    slope = cuv / cuu                  # |slope| ≤ √(cvv/cuu): no product of two covariances
    vc = v0 + slope * (ut - u0)
    var_c = np.maximum(cvv - cuv * slope, 0.0)
    return (pu * interval_mass(vc, var_c, a2)).astype(dt, copy=False)


def box_glossy(x, n, asg, mu, normal, e1, e2, half, eta):
    """Glossy weights (C, K) of receivers ``x`` (C, 3) with reflection ASGs ``asg = ((ax, ay, az),
    (λx, λy))`` (C, ·) and normals ``n`` from the Lambertian boxes of K VSGLs (module docstring),
    before × Ccoef and × J: with Φ = 2π I(η)·J, ``2I(η)·(π/√(λxλy))·P_box/(A·P_above)``. Also the direction to the box point
    nearest the lobe's hit (C, K, 3), where the caller takes Ccoef and the Fresnel. Zero where
    the receiver is behind the plane or its lobe axis points away from it."""
    (ax, ay, az), (lx, ly) = asg
    dt = x.dtype
    rel = x[:, None, :] - mu[None, :, :]                         # (C, K, 3): about the cluster
    nn = normal[None, :, :]
    h = dot(rel, nn)
    zn = dot(az[:, None, :], nn)
    # in front of the plane by more than rounding: a receiver on the plane itself (a floor's top
    # under its own underside, lit from below) would flip with the last bit of h
    ok = (h > FRONT_MIN * np.maximum(half[None, :, 0], half[None, :, 1])) & (zn < 0)
    # the box's bounding sphere (radius R) outside the lobe's cone of √2·BOX_REACH deviations
    # (the seams' blur at most doubles its variance): nothing, decided from cosines alone
    # (the GLSL twin skips the pair there before anything else)
    d = np.sqrt(np.maximum(dot(rel, rel), FLT_MIN))
    sin_a = np.minimum(np.sqrt(half[None, :, 0] ** 2 + half[None, :, 1] ** 2) / d, 1.0)
    sigma = np.sqrt(np.maximum(0.5 / np.maximum(lx, BANDWIDTH_MIN), 0.5 / np.maximum(ly, BANDWIDTH_MIN)))
    b = np.minimum(_SQRT2 * BOX_REACH * sigma, 0.5 * np.pi)[:, None]
    ok &= -dot(az[:, None, :], rel) / d >= np.sqrt(1.0 - sin_a * sin_a) * np.cos(b) - sin_a * np.sin(b)
    # a lobe axis within 1e-6 of the plane's horizon meets it 1e6 heights away: float32's
    # products below stay finite (t² ≤ 1e12·h², 1/(2λ) ≤ 5e7, the carried axes ≤ 1e6)
    zs = np.where(ok, np.minimum(zn, -PARALLEL_MIN), -1.0)
    t = np.where(ok, h / -zs, 0.0)
    e1_, e2_ = e1[None, :, :], e2[None, :, :]
    az_1, az_2 = dot(az[:, None, :], e1_), dot(az[:, None, :], e2_)
    u0 = dot(rel, e1_) + t * az_1
    v0 = dot(rel, e2_) + t * az_2
    # the lobe's axes carried onto the plane: δ − (δ·n̄)/(z·n̄) z
    xn, yn = dot(ax[:, None, :], nn) / zs, dot(ay[:, None, :], nn) / zs
    jx1 = dot(ax[:, None, :], e1_) - xn * az_1
    jx2 = dot(ax[:, None, :], e2_) - xn * az_2
    jy1 = dot(ay[:, None, :], e1_) - yn * az_1
    jy2 = dot(ay[:, None, :], e2_) - yn * az_2
    cx = (0.5 / np.maximum(lx, BANDWIDTH_MIN))[:, None] * t * t
    cy = (0.5 / np.maximum(ly, BANDWIDTH_MIN))[:, None] * t * t
    a1, a2 = half[None, :, 0], half[None, :, 1]
    soft1, soft2 = (EDGE_SOFTNESS * a1) ** 2, (EDGE_SOFTNESS * a2) ** 2
    cuu, cvv, cuv = cx * jx1 * jx1 + cy * jy1 * jy1, cx * jx2 * jx2 + cy * jy2 * jy2, cx * jx1 * jx2 + cy * jy1 * jy2
    # the seams' blur never exceeds the lobe's own footprint: where that is sharp (a receiver at
    # a wall's foot) the surface's outer edge stays where it is
    cuu_s, cvv_s = cuu + np.minimum(soft1, cuu), cvv + np.minimum(soft2, cvv)
    mass = rectangle_mass(u0, v0, cuu_s, cvv_s, cuv, a1, a2)
    # a hit more than BOX_REACH deviations off the box adds < 3.2e-5 of it: none (the GLSL twin
    # skips those pairs before any erf, most of a wall's boxes for a sharp lobe)
    ok &= (np.abs(u0) - a1 <= BOX_REACH * np.sqrt(cuu_s)) & (np.abs(v0) - a2 <= BOX_REACH * np.sqrt(cvv_s))
    # the lobe's share above the receiver's horizon, whose trace on the plane is the line
    # (y − x)·n = 0: the ASG's integral counts the whole Gaussian, the surface only that share
    # (at a wall's foot half the mapped lobe falls below the floor line: without this the
    # reflection would halve there, where quadrature shows the full wall)
    g1, g2 = dot(n[:, None, :], e1_), dot(n[:, None, :], e2_)
    s0 = t * dot(az, n)[:, None]                                 # > 0: the mirror axis is above it
    var_s = np.maximum(g1 * g1 * cuu + 2.0 * g1 * g2 * cuv + g2 * g2 * cvv, FLT_MIN)
    above = np.maximum(0.5 * erfc(np.clip(-s0 / np.sqrt(2.0 * var_s), -ERF_CLIP, ERF_CLIP)), 0.5)
    lobe = np.minimum(np.pi / np.sqrt(np.maximum(lx * ly, FLT_MIN)), 2.0 * np.pi)[:, None]
    w = np.where(ok, box_radiance(eta, half)[None, :] * lobe * mass / above, 0.0)
    uc, vc = np.clip(u0, -a1, a1), np.clip(v0, -a2, a2)          # the hit clamped into the box
    y = uc[..., None] * e1_ + vc[..., None] * e2_ - rel          # box point − x
    return w.astype(dt, copy=False), normalize(y, fallback=(0.0, 0.0, 1.0)).astype(dt, copy=False)


def near_weight(d, half):
    """The box diffuse's share at distance ``d`` from a box's mean: 1 within NEAR_FULL of its
    half-diagonals R = √(a₁² + a₂²), 0 beyond NEAR_NONE, a smoothstep of d/R between."""
    r = np.sqrt(half[..., 0] ** 2 + half[..., 1] ** 2)
    num = NEAR_NONE * r - d
    ok = num > 0.0                                  # then r > 0 and the quotient ≤ NEAR_NONE/4
    t = np.minimum(np.where(ok, num / np.where(ok, (NEAR_NONE - NEAR_FULL) * r, 1.0), 0.0), 1.0)
    return t * t * (3.0 - 2.0 * t)


def _edge_term(p, q, n):
    """Lambert's term of the edge p → q seen from the origin: ``Θ·n·(p × q)/|p × q|`` with the
    angle ``Θ = atan2(|p × q|, p·q)`` (neither need be unit); 0 for a degenerate edge."""
    c = cross(p, q)
    s = np.sqrt(dot(c, c))
    ok = s > 0.0
    return np.where(ok, np.arctan2(s, dot(p, q)) * dot(n, c) / np.where(ok, s, 1.0), 0.0)


def box_diffuse(rel, n, normal, e1, e2, half):
    """``F/π`` (…,): the projected solid angle over π that receivers at ``rel = x − μ`` with
    normals ``n`` see of the rectangles ``(normal, e1, e2, half)`` about their means, clipped to
    the receivers' upper hemispheres (module docstring; every argument broadcasts over the
    leading axes). Times the box's radiance 2I(η)/A (:func:`box_radiance`) it is the diffuse
    weight E/π per unit J. 0 behind the plane, ramping up over FRONT_MIN·max(a₁, a₂) in front."""
    a1, a2 = half[..., 0:1], half[..., 1:2]
    corners = [s1 * a1 * e1 + s2 * a2 * e2 - rel for s1, s2 in ((-1, -1), (1, -1), (1, 1), (-1, 1))]
    heights = [dot(p, n) for p in corners]
    total = np.zeros(heights[0].shape, heights[0].dtype)
    exit_ = entry = None
    for i in range(4):
        p, q, sp, sq = corners[i], corners[(i + 1) % 4], heights[i], heights[(i + 1) % 4]
        up_p, up_q = sp > 0.0, sq > 0.0
        den = sp - sq
        t = np.where(up_p != up_q, sp / np.where(den != 0.0, den, 1.0), 0.0)
        cut = p + t[..., None] * (q - p)                          # where the edge meets the horizon
        start = np.where(up_p[..., None], p, cut)
        end = np.where(up_q[..., None], q, cut)
        total = total + np.where(up_p | up_q, _edge_term(start, end, n), 0.0)
        leaves, enters = (up_p & ~up_q)[..., None], (~up_p & up_q)[..., None]
        exit_ = np.where(leaves, cut, 0.0 if exit_ is None else exit_)
        entry = np.where(enters, cut, 0.0 if entry is None else entry)
    crossed = np.any([h > 0.0 for h in heights], 0) & ~np.all([h > 0.0 for h in heights], 0)
    total = total + np.where(crossed, _edge_term(exit_, entry, n), 0.0)
    h = dot(rel, normal)
    front = np.clip(h / (FRONT_MIN * np.maximum(np.maximum(a1[..., 0], a2[..., 0]), FLT_MIN)), 0.0, 1.0)
    return (np.minimum(0.5 * np.abs(total) / np.pi, 1.0) * front).astype(heights[0].dtype, copy=False)
