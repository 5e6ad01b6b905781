"""Spherical Gaussian (SG) and von Mises–Fisher (vMF) toolbox.

``G(ω; ξ, η) = exp(η(ω·ξ − 1))`` with unit axis ξ and sharpness η ≥ 0 (peak value 1).
All sharpness inputs are clamped to ``[0, SHARPNESS_MAX]``; amplitudes of products are returned as
logarithms so that large sharpness never overflows ``exp`` (vsgl-math.md H1).
"""
from __future__ import annotations

import numpy as np

from .numerics import (FLT_MIN, SHARPNESS_MAX, asf, dot, erf, erfc, expm1_over_x, normalize)

FOUR_PI = 4.0 * np.pi
TWO_PI = 2.0 * np.pi

#: vMF sharpness L2-fitted to the Lambert PDF cos⁺/π (vsgl-math.md §2.3).
LAMBERT_VMF_SHARPNESS = 2.292504


def clamp_sharpness(eta):
    eta = asf(eta)
    return np.clip(np.where(np.isfinite(eta), eta, SHARPNESS_MAX), 0.0, SHARPNESS_MAX)


def sg_eval(omega, axis, sharpness):
    """``G(ω; ξ, η)`` in the stable form ``exp(−η/2 |ω − ξ|²)`` (vsgl-math.md §3.1, H2)."""
    d = omega - axis
    return np.exp(-0.5 * clamp_sharpness(sharpness) * dot(d, d))


def sg_integral(sharpness):
    """``I(η) = ∫_{S²} G = 2π(1 − e^{−2η})/η = 4π·E(−2η)``, exact as η → 0 (§3.1, H4)."""
    eta = clamp_sharpness(sharpness)
    return FOUR_PI * expm1_over_x(-2.0 * eta)


def sg_approx_integral(sharpness):
    """Large-η approximation ``2π/η`` (§3.1); valid for η ≳ 0.5, guarded at η = 0."""
    eta = clamp_sharpness(sharpness)
    return TWO_PI / np.maximum(eta, FLT_MIN)


def vmf_normalization(sharpness):
    """``1 / I(η)``: the vMF density is ``G / I(η)`` (§3.1)."""
    return 1.0 / sg_integral(sharpness)


def sg_product(axis1, sharpness1, axis2, sharpness2):
    """Product of two SGs, ``G1·G2 = a·G(ω; ξ_m, κ)`` (supplement Eq. 1; vsgl-math.md §3.2).

    Returns ``(axis, kappa, log_a)`` with ``u = η1ξ1 + η2ξ2``, ``κ = |u|``, ``ξ_m = u/κ`` and the
    cancellation-free ``log a = −η1η2|ξ1 − ξ2|² / (κ + η1 + η2)`` (= κ − η1 − η2, H3).
    When κ = 0 (opposite axes of equal sharpness) the axis falls back to ξ1 (H5).
    """
    e1 = clamp_sharpness(sharpness1)[..., None]
    e2 = clamp_sharpness(sharpness2)[..., None]
    u = e1 * axis1 + e2 * axis2
    kappa = np.sqrt(dot(u, u))
    diff = axis1 - axis2
    e1 = e1[..., 0]
    e2 = e2[..., 0]
    log_a = -e1 * e2 * dot(diff, diff) / np.maximum(kappa + e1 + e2, FLT_MIN)
    axis = normalize(u, fallback=(0.0, 0.0, 1.0))
    axis = np.where((kappa > FLT_MIN)[..., None], axis, np.broadcast_to(axis1, axis.shape))
    return axis, np.minimum(kappa, SHARPNESS_MAX), log_a


def sg_product_integral(axis1, sharpness1, axis2, sharpness2):
    """Exact ``∫ G1 G2 dω = a·I(κ)`` (Tsai & Shih 2006; vsgl-math.md §3.3)."""
    _, kappa, log_a = sg_product(axis1, sharpness1, axis2, sharpness2)
    return np.exp(log_a) * sg_integral(kappa)


def sg_approx_product_integral(axis1, sharpness1, axis2, sharpness2):
    """Iwasaki et al. 2012: ``∫ G1G2 ≈ 2π/(η1+η2) · G(ξ1; ξ2, η1η2/(η1+η2))`` (§3.3)."""
    e1 = clamp_sharpness(sharpness1)
    e2 = clamp_sharpness(sharpness2)
    s = np.maximum(e1 + e2, FLT_MIN)
    return TWO_PI / s * sg_eval(axis1, axis2, e1 * e2 / s)


# --- hemispherical integrals (Tokuyoshi 2022, "Accurate diffuse lighting from SG lights") -----------
_H_A, _H_B, _H_C = 0.65173288269070562, 1.34182800331412877, 7.22166877989567091


def _hemi_sigmoid(z, eta):
    """``s(z, η) = ½ + ½ erf(t z)/erf(t)``, ``t = η sqrt((η/2 + A)/(η² + Bη + C))`` (§3.4)."""
    t = eta * np.sqrt((0.5 * eta + _H_A) / (eta * eta + _H_B * eta + _H_C))
    z = np.clip(z, -1.0, 1.0)
    # erf(tz)/erf(t) → z as t → 0; erf is precise in the relative sense near 0 (numerics.erf).
    ratio = np.where(t > 1e-4, erf(t * z) / np.maximum(erf(t), FLT_MIN), z)
    return np.clip(0.5 + 0.5 * ratio, 0.0, 1.0)


def sg_hemispherical_integral(cos_axis_pole, sharpness):
    """``H(z, η) = ∫_{n·ω>0} G(ω; ξ, η) dω`` with z = n·ξ (Tokuyoshi 2022 sigmoid; §3.4).

    Exact at z = ±1: ``2π(1−e^{−η})/η`` and ``2π e^{−η}(1−e^{−η})/η``.
    """
    eta = clamp_sharpness(sharpness)
    e = np.exp(-eta)
    s = _hemi_sigmoid(asf(cos_axis_pole), eta)
    return TWO_PI * (e + (1.0 - e) * s) * expm1_over_x(-eta)


def vmf_hemispherical_integral(cos_axis_pole, sharpness):
    """Fraction of a vMF above the horizon, ``[e^{−η} + (1−e^{−η}) s]/(1 + e^{−η})`` (§3.4,
    Tokuyoshi et al. 2024 suppl. Listing 4)."""
    eta = clamp_sharpness(sharpness)
    e = np.exp(-eta)
    s = _hemi_sigmoid(asf(cos_axis_pole), eta)
    return (e + (1.0 - e) * s) / (1.0 + e)


# --- SG × clamped cosine (Tokuyoshi et al. 2024, diffuse; vsgl-math.md §3.5a) ---------------------
_C_A, _C_B = 2.7360831611272558, 17.021297781741875
_C_C, _C_D, _C_E = 4.0100826728510421, 15.219156263147211, 76.087896272360737
_TAYLOR_SWITCH = 0.5
# Taylor coefficients derived here (not copied): U(η) = Σ (−η)^k/(k+2)!,
# Lw(η) = e^{−η} Σ (−1)^k (k+1)/(k+2)! η^k; 12 terms keep the truncation < 1e-13 at η = 0.5.
_FACT = [1.0]
for _k in range(1, 16):
    _FACT.append(_FACT[-1] * _k)
_U_TAYLOR = [(-1.0) ** k / _FACT[k + 2] for k in range(12)]
_L_TAYLOR = [(-1.0) ** k * (k + 1) / _FACT[k + 2] for k in range(12)]


def _horner(coeffs, x):
    acc = np.zeros_like(x) + coeffs[-1]
    for c in coeffs[-2::-1]:
        acc = acc * x + c
    return acc


def clamped_cosine_pole(sharpness):
    """``U(η) = (1/2π)∫ cos⁺ G`` with the axis at the pole = (η − 1 + e^{−η})/η² (§3.5a)."""
    eta = clamp_sharpness(sharpness)
    small = eta <= _TAYLOR_SWITCH
    big = np.where(small, 1.0, eta)
    closed = (big - 1.0 + np.exp(-big)) / (big * big)
    return np.where(small, _horner(_U_TAYLOR, np.where(small, eta, 0.0)), closed)


def clamped_cosine_antipole(sharpness):
    """``Lw(η)`` with the axis at the anti-pole = e^{−η}(E(−η) − e^{−η})/η (§3.5a)."""
    eta = clamp_sharpness(sharpness)
    small = eta <= _TAYLOR_SWITCH
    big = np.where(small, 1.0, eta)
    e = np.exp(-big)
    closed = e * (expm1_over_x(-big) - e) / big
    es = np.where(small, eta, 0.0)
    return np.where(small, np.exp(-es) * _horner(_L_TAYLOR, es), closed)


def sg_clamped_cosine_integral(cos_axis_normal, sharpness):
    """``C(z, η) ≈ (1/π)∫ max(0, n·ω) G(ω; ξ, η) dω`` with z = n·ξ (Tokuyoshi et al. 2024; §3.5a).

    ``C = 2[Lw + (U − Lw)·s(z)]`` with the erfc interpolant
    ``s(z) = ½(z·erfc(−tz) + erfc(t)) − e^{−t²z²}·expm1(t²(z²−1))/(2√π t)``.
    Uses the precise erfc (H13) so no ε clamp is needed; t is guarded at 0 (H5), where
    ``s → (1+z)/2`` and ``C(z, 0) = 1``. The result is ≥ 0 and > 0 wherever e^{−η} is representable.
    """
    eta = clamp_sharpness(sharpness)
    z = np.clip(asf(cos_axis_normal), -1.0, 1.0)
    t = eta * np.sqrt(0.5 * (eta * eta + _C_A * eta + _C_B)
                      / (eta * (eta * eta + _C_C * eta) + _C_D * eta + _C_E))
    tiny = t < 1e-6
    ts = np.where(tiny, 1.0, t)
    s = (0.5 * (z * erfc(-ts * z) + erfc(ts))
         - np.exp(-ts * ts * z * z) * np.expm1(ts * ts * (z * z - 1.0)) / (2.0 * np.sqrt(np.pi) * ts))
    s = np.where(tiny, 0.5 * (1.0 + z), np.clip(s, 0.0, 1.0))
    u = clamped_cosine_pole(eta)
    lw = clamped_cosine_antipole(eta)
    return 2.0 * (lw + (u - lw) * s)


# --- vMF sharpness ↔ mean resultant length (vsgl-math.md §3.6) --------------------------------------
def banerjee_sharpness(mean_length):
    """Banerjee et al. 2005 (d = 3): ``η = B(r) = r(3 − r²)/(1 − r²)``, clamped to 2^41 (H9).

    ``1 − r²`` is formed as ``(1 − r)(1 + r)``: exact near r = 1 in both precisions.
    """
    r = np.clip(asf(mean_length), 0.0, 1.0)
    den = (1.0 - r) * (1.0 + r)
    eta = r * (3.0 - r * r) / np.maximum(den, FLT_MIN)
    return np.where(den > 0, np.minimum(eta, SHARPNESS_MAX), SHARPNESS_MAX).astype(r.dtype)


def banerjee_mean_length(sharpness):
    """Inverse ``B⁻¹(η)``: the root in [0, 1] of ``x³ − ηx² − 3x + η = 0`` (§3.6, H10).

    Small η: Peters' trigonometric closed form. Large η, where that form cancels (float32 from
    η ≈ 16, float64 from η ≈ 1e3): the asymptote derived from ``B = 1/e + ½ − 5e/4 + O(e²)``,
    ``e = 1 − r ≈ 1/(η − ½ + 1.25/(η − ½))``. Worst relative error on 1 − r: 1e-5 (float32),
    2e-10 (float64), measured against a float64 bisection in the tests.
    """
    eta = clamp_sharpness(sharpness)
    switch = 16.0 if eta.dtype == np.float32 else 1.0e3
    big = eta > switch
    es = np.where(big, 1.0, eta)
    a = es / 3.0
    c = np.sqrt(1.0 + 3.0 * a * a * (1.0 + a * a))
    theta = np.arctan2(c, a * a * a) / 3.0
    trig = np.sqrt(1.0 + a * a) * (-2.0 * np.sin(np.pi / 6.0 - theta)) + a
    e0 = np.where(big, eta, switch + 1.0) - 0.5
    asym = 1.0 - 1.0 / (e0 + 1.25 / e0)
    return np.clip(np.where(big, asym, trig), 0.0, 1.0).astype(eta.dtype)


def toksvig_sharpness(mean_length):
    """Toksvig-style map used in the PG2015 era: ``η = r/(1 − r)`` (§3.6)."""
    r = np.clip(asf(mean_length), 0.0, 1.0)
    return np.minimum(r / np.maximum(1.0 - r, FLT_MIN), SHARPNESS_MAX)


def toksvig_mean_length(sharpness):
    """Inverse of :func:`toksvig_sharpness`: ``r = η/(1 + η)``."""
    eta = clamp_sharpness(sharpness)
    return eta / (1.0 + eta)


#: Mean resultant length of the diffuse VPL lobe, ``B⁻¹(2.292504) = 0.5749255543539332`` (§2.3).
LAMBERT_MEAN_LENGTH = float(banerjee_mean_length(np.float64(LAMBERT_VMF_SHARPNESS)))



def lambert_coherence(sharpness):
    """``ρ = B⁻¹(η)/B⁻¹(2.2925)`` ∈ [0, 1]: 1 for a diffuse cluster of coplanar texels, → 0 as
    its normals spread (the diffuse VPL lobe's mean length is B⁻¹(2.2925), §2.3)."""
    return np.clip(banerjee_mean_length(asf(sharpness)) / LAMBERT_MEAN_LENGTH, 0.0, 1.0)


def _lambert_sharpness(sharpness):
    """η as the emission correction sees it: a diffuse cluster is never sharper than one texel's
    lobe (2.2925) — only rounding or synthetic input make it so, and the correction must stay
    bounded there."""
    return np.minimum(asf(sharpness), asf(LAMBERT_VMF_SHARPNESS, asf(sharpness).dtype))


#: spreads r below which :func:`spread_cosine` is the clamp; |t/r| beyond which Φ, φ are exact
SPREAD_MIN, SPREAD_U_MAX = 1e-20, 40.0


def spread_cosine(cos_e, spread):
    """``E[clamp(c + rZ, 0, 1)]`` for Z ~ N(0, 1): the emission cosine ``n·(x − y)/d`` of a
    cluster's texels y spread with deviation s about its mean along its axis, at r = s/d
    (issue 27). ``clamp(X, 0, 1) = X⁺ − (X − 1)⁺`` and ``E[(t + rZ)⁺] = tΦ(t/r) + rφ(t/r)``
    (the Gaussian's partial expectation), so it is ``g(c) − g(c − 1)``; a smooth clamp that is
    ``max(0, c)`` at r = 0, never above 1, rising with r where c < ½. A cluster folded over an
    edge or spanning floors at two heights lights the receivers below its mean, as its lower
    texels do, instead of the clamped cosine's 0 there.

    Divided by :func:`spread_norm` so that the cluster emits its power whatever r: the smoothing
    spreads emission into directions behind the axis, and unnormalised it emitted up to twice the
    clamped cosine's power (measured: a sky-lit exterior at 1.375 of Cycles against its brute
    force's 1.156, 1.235 normalised)."""
    c = asf(cos_e)
    r = asf(spread, c.dtype)
    ok = r > SPREAD_MIN                     # below it the smoothing is under 1e-20: the clamp
    rr = np.where(ok, r, 1.0)

    def g(t):
        u = np.clip(t / rr, -SPREAD_U_MAX, SPREAD_U_MAX)      # Φ is 0 or 1 and φ 0 beyond it
        return 0.5 * t * erfc(-u * np.sqrt(0.5)) + rr * np.exp(-0.5 * u * u) / np.sqrt(2.0 * np.pi)
    soft = np.clip(g(c) - g(c - 1.0), 0.0, 1.0) / spread_norm(rr)
    return np.where(ok, soft, np.clip(c, 0.0, 1.0)).astype(c.dtype, copy=False)


def spread_norm(spread):
    """``N(r) = 2∫₋₁¹ E[clamp(c + rZ, 0, 1)] dc``, the smoothed cosine's power relative to the
    clamped cosine's (``∫₋₁¹ max(0, c) dc = ½``; dω = 2π dc): 1 at r = 0, → 2 as r → ∞. With
    ``G(t) = ½(t² + r²)Φ(t/r) + ½ r t φ(t/r)``, the antiderivative of ``g`` of :func:`spread_cosine`,
    ``N = 2[G(1) − G(−1) − G(0) + G(−2)]``."""
    r = np.maximum(asf(spread), SPREAD_MIN)

    def big_g(t):
        u = np.clip(t / r, -SPREAD_U_MAX, SPREAD_U_MAX)
        return 0.25 * (t * t + r * r) * erfc(-u * np.sqrt(0.5)) \
            + 0.5 * r * t * np.exp(-0.5 * u * u) / np.sqrt(2.0 * np.pi)
    return np.maximum(2.0 * (big_g(1.0) - big_g(-1.0) - big_g(0.0) + big_g(-2.0)), 1.0)


def spread_cosine_bound(cos_max, spread_max):
    """An upper bound of :func:`spread_cosine` over cosines ≤ ``cos_max`` and spreads ≤
    ``spread_max`` (tile culling): ``min(1, c⁺ + r/√(2π))``, as ``(t + rZ)⁺ ≤ t⁺ + (rZ)⁺``."""
    return np.minimum(np.maximum(cos_max, 0.0) + spread_max / np.sqrt(2.0 * np.pi), 1.0)


def lambert_cluster_emission(cos_e, sharpness, clamped=None):
    """A diffuse VSGL's emission towards a direction at cosine ``cos_e`` from its axis, relative
    to its SG's normalisation (the stand-in for ``G(ω; −ξ_e, η)``):
    ``ρ·I(η)·max(0, cos θ)/π + (1 − ρ)·G(θ)`` with ρ :func:`lambert_coherence` — same power.

    Each diffuse texel emits ``Φ·cos⁺θ/π``; its vMF stand-in ``G(θ; η = 2.29)`` (§2.3) is 16 % too
    strong along the normal and 16–25 % too weak at 45–70°, where a wall lights the floor beside it
    (measured: VSGL diffuse 0.90 of the brute force on a wall and floor at one VSGL per texel).
    A coherent cluster keeps the exact clamped cosine; as its normals spread it returns to the vMF
    of their mean. Eq. 3 takes it directly, the SG-light forms as the amplitude factor
    :func:`lambert_emission_ratio` at the cap's axis. ``clamped`` replaces ``max(0, cos θ)``
    (the planar model's :func:`spread_cosine`, or a bound of it).
    """
    eta = asf(sharpness)
    c = asf(cos_e)
    rho = lambert_coherence(eta)
    clamped = np.maximum(c, 0.0) if clamped is None else clamped
    return rho * sg_integral(_lambert_sharpness(eta)) * clamped / np.pi \
        + (1.0 - rho) * np.exp(eta * (c - 1.0))


def lambert_emission_constants(sharpness):
    """Per diffuse VSGL, the constants of :func:`lambert_emission_ratio`: ``(ρ, ρ·I(η')/π, η')``
    with η' the sharpness clamped to the diffuse lobe's (a cluster is never sharper; only
    rounding or synthetic input make it so), computed once per VSGL."""
    eta = _lambert_sharpness(sharpness)
    rho = lambert_coherence(eta)
    return rho, rho * sg_integral(eta) / np.pi, eta


def lambert_emission_ratio(cos_e, constants):
    """:func:`lambert_cluster_emission` over the vMF's ``G(θ)`` at cosine ``cos_e``:
    ``ρI/π·c⁺·e^{η'(1 − c)} + 1 − ρ`` (``constants`` from :func:`lambert_emission_constants`),
    bounded by η' ≤ 2.2925 (≤ 86): the SG-light forms' amplitude factor at the cap's axis."""
    rho, r_i, eta = constants
    c = asf(cos_e)
    return r_i * np.maximum(c, 0.0) * np.exp(eta * (1.0 - c)) + (1.0 - rho)


def lambert_emission_ratio_bound(sharpness, cos_max=1.0):
    """max of :func:`lambert_emission_ratio` over the directions at cosine ≤ ``cos_max`` from the
    axis (tile culling): ``c·e^{η(1 − c)}`` rises to c = min(1, 1/η) (1.37 at η = 2.2925, the
    largest) and falls beyond it."""
    eta = _lambert_sharpness(sharpness)
    c = np.clip(np.minimum(np.minimum(1.0, 1.0 / np.maximum(eta, 1e-30)), cos_max), 0.0, 1.0)
    rho = lambert_coherence(eta)
    return rho * sg_integral(eta) * c * np.exp(eta * (1.0 - c)) / np.pi + (1.0 - rho)
