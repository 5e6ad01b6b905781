"""Anisotropic spherical Gaussians (Xu et al. 2013, "Anisotropic Spherical Gaussians").

``A(ω; [x, y, z], [λ, μ]) = max(ω·z, 0) · exp(−λ(ω·x)² − μ(ω·y)²)`` with an orthonormal frame
(x, y, z) and bandwidths λ, μ ≥ 0 (vsgl-math.md §0.2, §3.7). Amplitudes are applied by the caller.
"""
from __future__ import annotations

import numpy as np

from .numerics import FLT_MIN, SHARPNESS_MAX, asf, dot

TWO_PI = 2.0 * np.pi


def _bw(v):
    v = asf(v)
    return np.clip(np.where(np.isfinite(v), v, SHARPNESS_MAX), 0.0, SHARPNESS_MAX)


def asg_eval(omega, x, y, z, lam, mu):
    """Evaluate the ASG (Xu et al. 2013, Eq. 4)."""
    return (np.maximum(dot(omega, z), 0.0)
            * np.exp(-_bw(lam) * dot(omega, x) ** 2 - _bw(mu) * dot(omega, y) ** 2))


def asg_approx_integral(lam, mu):
    """``∫ A ≈ π/√(λμ)`` (Xu et al. 2013, Eq. 5); only meaningful for large λ, μ, so it is capped
    at the hemisphere's 2π (the ASG is ≤ 1 and vanishes below ω·z = 0)."""
    return np.minimum(np.pi / np.sqrt(np.maximum(_bw(lam) * _bw(mu), FLT_MIN)), TWO_PI)


def asg_sg_product_integral(x, y, z, lam, mu, sg_axis, sg_sharpness):
    """``∫ A(ω)·G(ω; ξ, η) dω`` (supplement Eq. 2; Xu et al. 2013 §4.2).

    With ``ν = η/2`` (the supplement's ``2ν = |ξ_m|``)::

        π · A(ξ; [x, y, z], [λν/(λ+ν), μν/(μ+ν)]) / √((λ+ν)(μ+ν))

    The closed form diverges when both lobes are very wide (λ, μ, ν → 0) although the true
    integral of a product of two functions ≤ 1 supported on a hemisphere is ≤ 2π; the result is
    capped there, which only binds far outside the approximation's range.
    """
    lam = _bw(lam)
    mu = _bw(mu)
    nu = 0.5 * _bw(sg_sharpness)
    lx = lam + nu
    ly = mu + nu
    lam_c = lam * nu / np.maximum(lx, FLT_MIN)
    mu_c = mu * nu / np.maximum(ly, FLT_MIN)
    val = np.pi * asg_eval(sg_axis, x, y, z, lam_c, mu_c) / np.sqrt(np.maximum(lx * ly, FLT_MIN))
    return np.minimum(val, TWO_PI)


def _quadratic_form(x, y, lam, mu):
    """``Q = λ x xᵀ + μ y yᵀ`` so that the ASG's exponent is ``−ωᵀQω``."""
    return (_bw(lam)[..., None, None] * x[..., :, None] * x[..., None, :]
            + _bw(mu)[..., None, None] * y[..., :, None] * y[..., None, :])


def asg_asg_product_integral(frame1, bw1, frame2, bw2):
    """``∫ A1·A2 dω`` for two ASGs (used for the two-ASG variant of supplement Fig. 1).

    ``frame = (x, y, z)`` and ``bw = (λ, μ)``. The product's exponent is ``−ωᵀ(Q1 + Q2)ω``; we
    expand it about its minimum on the sphere, the eigenvector e1 of the smallest eigenvalue q1
    (sign chosen towards z1 + z2), exactly as Xu et al. expand an ASG about z:
    ``∫ ≈ S1(e1) S2(e1) e^{−q1} π/√((q2 − q1)(q3 − q1))``, with S the smoothing terms.
    For one ASG (Q2 = 0) this is Eq. 5. It needs a 3×3 eigen-decomposition per pair. In float32 the
    small eigenvalue and the gaps are lost when the bandwidths are large or very unequal — the
    precision loss the supplement reports for variant (b); measured here as a 3·10⁴ relMSE blow-up
    with point-like VSGLs — so the decomposition is always done in float64 and only the result is
    cast back to the input precision.
    """
    out_dtype = np.result_type(np.asarray(frame1[0]).dtype, np.float32)
    x1, y1, z1 = (np.asarray(a, np.float64) for a in frame1)
    x2, y2, z2 = (np.asarray(a, np.float64) for a in frame2)
    bw1 = tuple(np.asarray(b, np.float64) for b in bw1)
    bw2 = tuple(np.asarray(b, np.float64) for b in bw2)
    q = _quadratic_form(x1, y1, bw1[0], bw1[1]) + _quadratic_form(x2, y2, bw2[0], bw2[1])
    w, v = np.linalg.eigh(q)
    e = v[..., :, 0]
    e = np.where((dot(e, z1 + z2) < 0)[..., None], -e, e)
    gap = np.maximum((w[..., 1] - w[..., 0]) * (w[..., 2] - w[..., 0]), FLT_MIN)
    smooth = np.maximum(dot(e, z1), 0.0) * np.maximum(dot(e, z2), 0.0)
    val = smooth * np.exp(-np.maximum(w[..., 0], 0.0)) * np.pi / np.sqrt(gap)
    return np.minimum(val, TWO_PI).astype(out_dtype)
