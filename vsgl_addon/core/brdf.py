"""Exact microfacet BRDFs used by the references and by the lobe fits (Fresnel = 1 throughout,
as in the author's implementation, vsgl-math.md §4.9).

Two NDFs share one per-pixel parameter, the GGX alpha α:
* ``ggx``  — Blender's Principled BSDF: GGX with height-correlated Smith masking (§4.4).
* ``phong`` — isotropic Phong NDF ``D = (s+2)/(2π) cos^s θ_h`` with exponent ``s = 2/α² − 2`` (the SG
  sharpness shared by both, §4.8), and Smith masking of the Beckmann NDF of equal width
  (``α_b² = 2/(s+2)``; Walter et al. 2007, rational G1), separable.
"""
from __future__ import annotations

import numpy as np

from .numerics import ALPHA_MIN, FLT_MAX, FLT_MIN, asf, dot, normalize

NDFS = ("ggx", "phong")


def ggx_alpha(perceptual_roughness):
    """``α = max(r², 2^−31)`` (vsgl-math.md §2.5): α⁴ stays a normal float32 (H11)."""
    r = asf(perceptual_roughness)
    return np.clip(r * r, ALPHA_MIN, 1.0)


def phong_exponent(alpha):
    """Phong exponent with the same SG sharpness as GGX alpha: ``s = 2/α² − 2`` (§4.8)."""
    a2 = np.maximum(asf(alpha) ** 2, ALPHA_MIN ** 2)
    return np.maximum(2.0 / a2 - 2.0, 0.0)


def alpha_from_phong(exponent):
    """Inverse of :func:`phong_exponent`."""
    s = asf(exponent)
    return np.sqrt(2.0 / (np.maximum(s, 0.0) + 2.0))


def ndf_peak(alpha, ndf="ggx"):
    """``D(n)``: 1/(πα²) for GGX, (s+2)/(2π) for Phong."""
    a = np.maximum(asf(alpha), ALPHA_MIN)
    if ndf == "ggx":
        return 1.0 / (np.pi * a * a)
    return (phong_exponent(a) + 2.0) / (2.0 * np.pi)


def ndf(cos_h, alpha, ndf="ggx"):
    """Normal distribution ``D(h)`` for the cosine between half vector and normal."""
    c = np.clip(asf(cos_h), 0.0, 1.0)
    a = np.maximum(asf(alpha), ALPHA_MIN)
    if ndf == "ggx":
        a2 = a * a
        den = c * c * (a2 - 1.0) + 1.0
        return np.where(c > 0, a2 / (np.pi * np.maximum(den * den, FLT_MIN)), 0.0)
    s = phong_exponent(a)
    with np.errstate(divide="ignore"):
        logc = np.log(np.maximum(c, FLT_MIN))
    return np.where(c > 0, (s + 2.0) / (2.0 * np.pi) * np.exp(s * logc), 0.0)


def _ggx_lambda_sqrt(cos_t, a2):
    """``s_z = sqrt(α² + (1 − α²) z²)`` of the height-correlated Smith term (§4.6)."""
    return np.sqrt(a2 + (1.0 - a2) * cos_t * cos_t)


def _beckmann_g1(cos_t, alpha_b):
    c = np.clip(cos_t, 1e-12, 1.0)
    tan_t = np.sqrt(np.maximum(1.0 - c * c, 0.0)) / c
    a = 1.0 / np.maximum(alpha_b * tan_t, FLT_MIN)
    g = (3.535 * a + 2.181 * a * a) / (1.0 + 2.276 * a + 2.577 * a * a)
    return np.where(a < 1.6, g, 1.0)


def masking_over_4(z_i, z_o, alpha, ndf="ggx"):
    """``G2/(4 z_i z_o)`` for view cosine z_i and light cosine z_o (both > 0)."""
    a = np.maximum(asf(alpha), ALPHA_MIN)
    if ndf == "ggx":
        a2 = a * a
        den = z_o * _ggx_lambda_sqrt(z_i, a2) + z_i * _ggx_lambda_sqrt(z_o, a2)
        return 0.5 / np.maximum(den, FLT_MIN)
    alpha_b = np.sqrt(2.0 / (phong_exponent(a) + 2.0))
    g2 = _beckmann_g1(z_i, alpha_b) * _beckmann_g1(z_o, alpha_b)
    return g2 / np.maximum(4.0 * z_i * z_o, FLT_MIN)


def specular_brdf(n, v, l, alpha, ndf_name="ggx", h=None):
    """Microfacet specular BRDF ``f = D G2 / (4 z_i z_o)`` (F = 1), 0 below either horizon;
    ``h``: the half vector of ``v`` and ``l`` where the caller has it already."""
    z_i = dot(n, v)
    z_o = dot(n, l)
    if h is None:
        h = normalize(v + l, fallback=(0.0, 0.0, 1.0))
    d = ndf(dot(n, h), alpha, ndf_name)
    ok = (z_i > 0) & (z_o > 0)
    zi = np.where(ok, z_i, 1.0)
    zo = np.where(ok, z_o, 1.0)
    f = d * masking_over_4(zi, zo, alpha, ndf_name)
    return np.where(ok, np.minimum(f, FLT_MAX), 0.0)


def brdf_cos_over_ndf(n, v, l, alpha, ndf_name="ggx"):
    """``f·cos θ_o / (D/D_peak) = D_peak·G2/(4 z_i)``: the factor left when the NDF (peak-normalised,
    warped into reflection space) is replaced by an ASG or SG lobe (vsgl-math.md §4.6 ``Ccoef``).

    For GGX this is ``max(0, z_o)/(2πα²(s_{z_i}|z_o| + s_{z_o}|z_i|))``.
    """
    z_i = dot(n, v)
    z_o = dot(n, l)
    ok = (z_i > 0) & (z_o > 0)
    zi = np.where(ok, z_i, 1.0)
    zo = np.where(ok, z_o, 1.0)
    c = ndf_peak(alpha, ndf_name) * masking_over_4(zi, zo, alpha, ndf_name) * zo
    return np.where(ok, np.minimum(c, FLT_MAX), 0.0)
