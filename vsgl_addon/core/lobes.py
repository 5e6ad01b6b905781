"""Directional lobes: the VPL emission lobes of VSGL generation and the first-bounce reflection
lobes of the receivers.

* :func:`vpl_glossy_lobe` — a glossy VPL's reflection lobe as one SG (vsgl-math.md §2.4).
* :func:`reflection_asg` — the receiver's reflection lobe as an ASG, anisotropic at grazing view
  (supplement Section A; vsgl-math.md §4.6).
* :func:`reflection_sg` — its isotropic SG reduction (``η = 2√(λμ)``, Wang et al. 2009 warp).
"""
from __future__ import annotations

import numpy as np

from .brdf import phong_exponent
from .sg import LAMBERT_VMF_SHARPNESS
from .numerics import (ALPHA_MIN, FLT_MIN, SHARPNESS_MAX, asf, cross, dot, normalize, onb_duff,
                       reflect, to_local)


def ndf_sg_sharpness(alpha, ndf="ggx"):
    """SG sharpness of the NDF in half-vector space: GGX ``2/α² − 2`` (Tokuyoshi & Harada 2019),
    Phong ``s`` (§4.8). Both are the same number by the exponent↔alpha map of :mod:`.brdf`."""
    a = np.maximum(asf(alpha), ALPHA_MIN)
    if ndf == "ggx":
        return np.minimum(2.0 / (a * a) - 2.0, SHARPNESS_MAX)
    return np.minimum(phong_exponent(a), SHARPNESS_MAX)


def dominant_visible_normal(w, alpha):
    """Centre of the spherical-cap GGX VNDF (Dupuy & Benyoub 2023), tangent space, isotropic α.

    ``zc = t + w_z`` for w_z ≥ 0 and the cancellation-free ``L/(t − w_z)`` below (§2.4, H14).
    """
    ax = np.asarray(alpha, dtype=w.dtype)
    vx = ax * w[..., 0]
    vy = ax * w[..., 1]
    ll = vx * vx + vy * vy
    t = np.sqrt(ll + w[..., 2] ** 2)
    zc = np.where(w[..., 2] >= 0, t + w[..., 2], ll / np.maximum(t - w[..., 2], FLT_MIN))
    m = np.stack([ax * ax * w[..., 0], ax * ax * w[..., 1], zc], axis=-1)
    return normalize(m)


def vpl_glossy_lobe(normal, to_light, alpha, ndf="ggx"):
    """Reflection lobe of a glossy VPL as an SG ``(axis, η_s)`` (vsgl-math.md §2.4).

    GGX: axis ``reflect(−w, m)`` about the dominant visible normal m, sharpness
    ``η_s = η_NDF·m_z/(4|w·m|)`` (projected-disk → solid angle times the half-vector → reflection
    determinant). Phong has no closed-form VNDF: m = n. ``|w·m|`` keeps back-facing, normal-mapped
    texels finite (hard case 18).
    """
    n = normalize(asf(normal))
    wl = normalize(asf(to_light))
    t, b = onb_duff(n)
    w = to_local(wl, t, b, n)
    if ndf == "ggx":
        m = dominant_visible_normal(w, alpha)
    else:
        m = np.zeros_like(w)
        m[..., 2] = 1.0
    wm = dot(w, m)
    axis_local = reflect(w, m)
    eta = ndf_sg_sharpness(alpha, ndf) * m[..., 2] / np.maximum(4.0 * np.abs(wm), FLT_MIN)
    axis = (axis_local[..., 0:1] * t + axis_local[..., 1:2] * b + axis_local[..., 2:3] * n)
    axis = normalize(axis, fallback=(0.0, 0.0, 1.0))
    # a lobe wider than the diffuse one (η_s < 2.2925: GGX r ≳ 0.8) would send its power below
    # the surface (η_s → 0 at r = 1 is isotropic): it becomes the diffuse lobe, its axis pulled
    # to the normal by the missing sharpness (measured: a rough metal wall lit the floor at 0.53
    # of Cycles, 1.0 after; docs/numerics.md)
    short = np.clip(LAMBERT_VMF_SHARPNESS - eta, 0.0, None)[..., None]
    axis = np.where(short > 0, normalize(eta[..., None] * axis + short * n, fallback=(0.0, 0.0, 1.0)), axis)
    return axis, np.clip(np.maximum(eta, LAMBERT_VMF_SHARPNESS), 0.0, SHARPNESS_MAX)


def reflection_asg(normal, view, alpha, ndf="ggx"):
    """First-bounce reflection lobe as an ASG ``(x, y, z), (λ_x, λ_y)`` (supplement Section A, §4.6).

    ``z = reflect(−v, n)``, ``x ∝ v × n`` (across the plane of incidence), ``y = z × x``;
    ``λ_x = λ_h/(2 n·v)²`` and ``λ_y = λ_h/4`` with the ASG-convention NDF sharpness
    ``λ_h = η_NDF/2``: the half-vector → reflection Jacobian stretches angles by 2 in the plane of
    incidence and by 2 cos θ_v across it, so an isotropic NDF gives an anisotropic lobe at grazing
    view. Guards: v ∥ n uses the Duff frame of n (H15); λ_x is clamped to 2^41 (H16); n·v is
    clamped to ≥ 1e-7 (H14; callers zero the lobe where n·v ≤ 0).
    """
    n = normalize(asf(normal))
    v = normalize(asf(view))
    z = reflect(v, n)
    t, _ = onb_duff(n)
    xv = cross(v, n)
    ok = dot(xv, xv) > 1e-14
    x = np.where(ok[..., None], normalize(np.where(ok[..., None], xv, t)), t)
    # make x exactly orthogonal to z (it already is analytically: z lies in the plane of v and n)
    x = normalize(x - dot(x, z)[..., None] * z, fallback=(1.0, 0.0, 0.0))
    y = cross(z, x)
    lam_h = 0.5 * ndf_sg_sharpness(alpha, ndf)
    nv = np.maximum(dot(n, v), 1e-7)
    lam_x = np.minimum(lam_h / (4.0 * nv * nv), SHARPNESS_MAX)
    lam_y = np.minimum(lam_h / 4.0, SHARPNESS_MAX)
    return (x, y, z), (lam_x, lam_y)


def reflection_cap_ratio(lam_x, lam_y, normal, view, alpha, ndf="ggx"):
    """``√(λ_x^c λ_y^c / (λ_x λ_y))``: the lobe integral lost to the 2^41 clamps (H1, H16).

    ``lam_x, lam_y`` are the clamped bandwidths :func:`reflection_asg` returned. The receivers
    multiply ``f·cos/(D/D_peak)`` (with the true, unclamped ``D_peak``) by that lobe; for
    near-mirror α (< 2^-20) and at grazing view (λ_x = λ_h/(4(n·v)²)) the clamped lobe is wider
    than the true one and the product overshoots by the ratio of the lobe integrals
    ``π/√(λ_xλ_y)`` — by 10^10 at α = 2^-31 before this factor. Multiplying by the ratio makes the
    result independent of the clamp [INFER; tested: the mirror limit L_i(r) for α → 2^-31].
    Computed as a product of two square roots so float32 never overflows.
    """
    n = normalize(asf(normal))
    v = normalize(asf(view))
    a = np.maximum(asf(alpha), ALPHA_MIN)
    eta_h = 2.0 / (a * a) - 2.0 if ndf == "ggx" else phong_exponent(a)
    lam_h = np.maximum(0.5 * eta_h, 0.0)
    nv = np.maximum(dot(n, v), 1e-7)
    true_x = lam_h / (4.0 * nv * nv)
    true_y = lam_h / 4.0
    # unclamped bandwidths (true ≤ clamped, e.g. 0 at α = 1) leave the lobe as it is: ratio 1
    rx = np.where(true_x > asf(lam_x), asf(lam_x) / np.where(true_x > 0, true_x, 1.0), 1.0)
    ry = np.where(true_y > asf(lam_y), asf(lam_y) / np.where(true_y > 0, true_y, 1.0), 1.0)
    return np.sqrt(rx) * np.sqrt(ry)


def reflection_sg(normal, view, alpha, ndf="ggx"):
    """Isotropic SG reduction of :func:`reflection_asg`: axis z, ``η = 2√(λ_xλ_y) = η_NDF/(4 n·v)``."""
    (_, _, z), (lx, ly) = reflection_asg(normal, view, alpha, ndf)
    return z, np.minimum(2.0 * np.sqrt(lx * ly), SHARPNESS_MAX)
