"""One-bounce indirect radiance from a VSGL set at G-buffer pixels (vsgl-math.md §4).

Incident radiance of VSGL l at a receiver x (§4.1, supplement Eq. 1)::

    L_i(ω) = E · G(ω; −ξ_e, η) · G(ω; ω_c, η_V) = E · a · G(ω; ξ_m, κ),
    ℓ = μ − x,  d = |ℓ|,  ω_c = ℓ/d,  σ̃² = max(σ², d²/2^41, floor),  η_V = d²/σ̃²,  E = J/σ̃².

``η_V = d²/σ²`` is the supplement's ``4π/|Ω_i|`` with ``|Ω_i| = 2π(1 − cos θ_i)`` and
``1 − cos θ_i = 2σ²/d²`` (θ_i ≈ 2σ/d, the cap whose second moment matches the cluster's spread):
with it the far field is exactly the inverse-square law of a point light (§4.1 derivation, hard
case 19 in the tests), and d < √2·σ degrades smoothly to an isotropic lobe instead of an
undefined cap.

Receiver models (``model``):

``pg2015``   the paper: glossy = ASG reflection lobe × SG light (supplement Eq. 2); diffuse ×
             diffuse VSGL = Eq. 3 (``∫G_V``, emission lobe and cosine taken at ω_c), diffuse ×
             glossy VSGL = the SG light's integral with the cosine at its axis (``Ġ = 1``).
``sg``       glossy = isotropic reflection SG × SG light (exact SG product integral, Eq. 1).
``asg-asg``  glossy = reflection ASG × light as an isotropic ASG (two-ASG variant of Fig. 1).
``sg2024``   glossy = NDF filtering (Tokuyoshi et al. 2024, Eq. 12, §4.3) times Smith G2/G1 at
             the light axis (the §4.3 recommendation); diffuse = SG × clamped cosine (2024, §3.5a).
``planar``   pg2015, but a flat diffuse cluster lights smooth glossy receivers as the rectangle
             of its texels (core/planar.py: the reflection lobe carried onto the cluster's plane
             and integrated over a soft-edged box), blended back to pg2015's ball as the cluster
             folds over an edge. Continuous reflections of walls instead of one blob per VSGL,
             and no fade at a wall's foot (issue 15). Diffuse receivers near such a cluster
             take the rectangle's exact form factor (core/planar.box_diffuse), faded into Eq. 3
             over 4–8 half-diagonals: a wall's foot by a metres-wide sunlit floor cluster is lit
             as the floor beside it lights it, not by the 1/d² of its far centre (issue 27).
``sg`` and ``asg-asg`` also use the 2024 diffuse term.

The ASG/SG receivers multiply by ``f·cos/(D/D_peak)`` at the product lobe's dominant direction
(§4.6 ``Ccoef``), times :func:`lobes.reflection_cap_ratio` where the 2^41 bandwidth clamp binds.
These F = 1 single-scatter lobe integrals are turned into Blender's Principled BSDF by the
G-buffer's per-pixel factors (:func:`principled.receiver_weights`: lobe-averaged Fresnel, energy
compensation, layer weights — the split EEVEE uses), and a coated pixel adds a second GGX lobe
(``GBuffer.coat``). Pixels × VSGLs are processed in chunks of at most ``chunk_pairs`` pairs, so
memory is O(chunk) at any resolution.
"""
from __future__ import annotations

import os
from collections import deque
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass

import numpy as np

from . import brdf, principled
from .asg import asg_asg_product_integral, asg_sg_product_integral
from .lobes import dominant_visible_normal, reflection_asg, reflection_cap_ratio
from .planar import axial_deviation, box_diffuse, box_frames, box_glossy, box_radiance, near_weight
from .numerics import (FLT_MAX, FLT_MIN, SHARPNESS_MAX, asf, dot, finite_or_zero, normalize,
                       onb_duff, reflect, to_local)
from .sg import (lambert_cluster_emission, lambert_emission_constants, lambert_emission_ratio, spread_cosine,
                 sg_clamped_cosine_integral, sg_integral, sg_product, vmf_hemispherical_integral)
from .vsgl import DIFFUSE, VSGLSet

MODELS = ("pg2015", "sg", "asg-asg", "sg2024", "planar")
#: the models whose diffuse receivers take Eq. 3 and whose glossy ones the ASG × SG of Eq. 2
PAPER_LOBES = ("pg2015", "planar")
#: worker threads of the numpy shading loop
DEFAULT_THREADS = min(4, os.cpu_count() or 1)
#: ``pg2015`` was chosen by ``bench/run.py`` among the paper's and 2024's lobes (lowest relMSE on
#: all four bench scenes, and the fastest: Eq. 3 keeps diffuse VSGLs from lighting their own
#: coplanar surface); ``planar`` is pg2015 with boxes for flat diffuse clusters under glossy
#: receivers, chosen by ``bench/glossy_reflections.py`` (docs/glossy_reflections.md): lower
#: glossy relMSE against Cycles on every scene measured there.
DEFAULT_MODEL = "planar"


@dataclass
class GBuffer:
    """Camera-visible points as flat per-pixel arrays.

    ``view`` is the unit direction from the point towards the camera; ``albedo`` and ``specular``
    the factors on the diffuse and base-lobe integrals (for the Principled BSDF its diffuse albedo
    with layer weights and ``k·F̄``, :func:`principled.receiver_weights`); ``alpha`` GGX alpha;
    ``coat`` the factor on a second GGX lobe of α ``coat_alpha`` (0: none); ``fresnel`` (n, 5)
    the base lobe's Fresnel per light direction (:func:`principled.receiver_fresnel`; None: the
    lobe average in ``specular`` is used for every light); ``material`` the raw
    :class:`principled.Principled` inputs where the oracles need them (else None); ``valid``
    False for background pixels (they get 0 and cost nothing).
    """
    position: np.ndarray
    normal: np.ndarray
    view: np.ndarray
    albedo: np.ndarray
    specular: np.ndarray
    alpha: np.ndarray
    valid: np.ndarray | None = None
    coat: np.ndarray | None = None
    coat_alpha: np.ndarray | None = None
    material: object = None
    fresnel: np.ndarray | None = None

    def __post_init__(self):
        n = np.asarray(self.position).reshape(-1, 3).shape[0]
        for name in ("position", "normal", "view", "albedo", "specular"):
            setattr(self, name, np.asarray(getattr(self, name), dtype=np.float64).reshape(n, 3))
        self.alpha = np.broadcast_to(np.asarray(self.alpha, np.float64), (n,)).reshape(n)
        self.coat = np.zeros(n) if self.coat is None else \
            np.broadcast_to(np.asarray(self.coat, np.float64), (n,)).reshape(n)
        self.coat_alpha = np.ones(n) if self.coat_alpha is None else \
            np.broadcast_to(np.asarray(self.coat_alpha, np.float64), (n,)).reshape(n)
        if self.fresnel is not None:
            self.fresnel = np.asarray(self.fresnel, np.float64).reshape(n, 5)
        valid = np.ones(n, bool) if self.valid is None else np.asarray(self.valid, bool).reshape(n)
        finite = np.all(np.isfinite(self.position), -1) & np.all(np.isfinite(self.normal), -1)
        finite &= np.all(np.isfinite(self.view), -1)
        self.valid = valid & finite

    def __len__(self):
        return int(self.position.shape[0])

    def take(self, idx):
        """The pixels ``idx`` as a GBuffer of their own."""
        return GBuffer(self.position[idx], self.normal[idx], self.view[idx], self.albedo[idx],
                       self.specular[idx], self.alpha[idx], self.valid[idx], self.coat[idx],
                       self.coat_alpha[idx], None if self.material is None else self.material.take(idx),
                       None if self.fresnel is None else self.fresnel[idx])


@dataclass
class Indirect:
    """Outgoing one-bounce radiance per pixel (RGB, W/(sr·m²)), colours included."""
    diffuse: np.ndarray
    glossy: np.ndarray

    @property
    def total(self):
        return self.diffuse + self.glossy


class Cancelled(Exception):
    """Raised when the ``should_stop`` callback asks to stop between chunks."""


def _ggx_g1(z, alpha):
    a2 = alpha * alpha
    zc = np.clip(z, 1e-7, 1.0)
    return 2.0 * zc / (zc + np.sqrt(a2 + (1.0 - a2) * zc * zc))


def ndf_filter(beta_x, beta_y, s2, mxx, myy, mxy, det4m):
    """Filtered slope-space roughness ``A_f = A'(I + A')⁻¹`` with ``A' = diag(β) + 2s²M``
    (Tokuyoshi et al. 2024 §5; vsgl-math.md §4.3, H12).

    ``det' = β_xβ_y + 2s²(β_x M_yy + β_y M_xx) + s⁴·4det M`` is the expanded determinant with the
    cross term of §4.5 (the author's HLSL pairs β_x with M_xx, wrong for anisotropic β).
    Stable form ``(A' + det'I)/(1 + tr' + det')``; where that overflows (s² huge, grazing w_z),
    the per-diagonal map ``a/(a + 1)`` (each clamped to FLT_MAX) is used. Returns (xx, yy, xy).
    """
    axx = beta_x + 2.0 * s2 * mxx
    ayy = beta_y + 2.0 * s2 * myy
    axy = 2.0 * s2 * mxy
    with np.errstate(over="ignore", invalid="ignore"):
        det = beta_x * beta_y + 2.0 * s2 * (beta_x * myy + beta_y * mxx) + s2 * s2 * det4m
        den = 1.0 + axx + ayy + det
        fin = np.isfinite(den) & np.isfinite(det)
        dens = np.where(fin, den, 1.0)
        cxx = np.minimum(axx, FLT_MAX)
        cyy = np.minimum(ayy, FLT_MAX)
        fxx = np.where(fin, (axx + det) / dens, cxx / (cxx + 1.0))
        fyy = np.where(fin, (ayy + det) / dens, cyy / (cyy + 1.0))
        fxy = np.where(fin, axy / dens, 0.0)
    return fxx, fyy, fxy


def _sg2024_glossy(n, v, alpha, xi_m, kappa, log_a):
    """Eq. 12 of Tokuyoshi et al. 2024 (vsgl-math.md §4.3), isotropic α, per pair (C, K).

    Per pixel: projected roughness β = α²/(1−α²), Jacobian ``M = J Jᵀ`` at h = n with
    ``J = Rot(v̂)·diag(½, 1/(2w_z))``. Per pair: ``A' = βI + 2s²M`` (s² = 1/κ), the determinant in
    its expanded form (the §4.5 cross term), ``A_f = (A' + det'I)/(1 + tr' + det')`` with the
    per-diagonal fallback when that overflows (H12), ``p = D_{A_f}(h)/(4√(w_xyᵀA_f w_xy + w_z²))``,
    filtered visibility ``V = H_vMF`` of the product with the conservative reflection SG, and
    ``S = a·V·p·I(κ)``; then × G2/G1 (height-correlated Smith) at ω = ξ_m. Also returns the
    product of the reflection SG and the light's axis (the Fresnel's direction, :func:`_glossy`).
    """
    dt = xi_m.dtype
    t, b = onb_duff(n)
    w = to_local(v, t, b, n)                                    # (C, 3)
    wz = np.maximum(w[:, 2], 1e-6)
    wxy = np.sqrt(w[:, 0] ** 2 + w[:, 1] ** 2)
    ok = wxy > 0
    vx = np.where(ok, w[:, 0] / np.where(ok, wxy, 1.0), 1.0)
    vy = np.where(ok, w[:, 1] / np.where(ok, wxy, 1.0), 0.0)
    ja, jb = 0.5, 0.5 / wz                                      # diag(½, 1/(2 w_z))
    mxx = (vx * ja) ** 2 + (vy * jb) ** 2
    myy = (vy * ja) ** 2 + (vx * jb) ** 2
    mxy = vx * vy * (ja * ja - jb * jb)
    det4m = 1.0 / (4.0 * wz * wz)                               # 4 det M, closed form (H12)
    a2 = alpha * alpha
    beta = a2 / np.maximum(1.0 - a2, FLT_MIN)
    kappa_r = (1.0 - a2) / np.maximum(2.0 * a2, FLT_MIN)
    md = dominant_visible_normal(np.stack([w[:, 0], w[:, 1], wz], -1), alpha)
    rd_l = reflect(np.stack([w[:, 0], w[:, 1], wz], -1), md)
    r_d = rd_l[:, 0:1] * t + rd_l[:, 1:2] * b + rd_l[:, 2:3] * n

    s2 = 1.0 / np.maximum(kappa, FLT_MIN)                      # (C, K)
    be = beta[:, None]
    fxx, fyy, fxy = ndf_filter(be, be, s2, mxx[:, None], myy[:, None], mxy[:, None],
                               det4m[:, None])
    fdet = np.maximum(fxx * fyy - fxy * fxy, FLT_MIN)
    # half vector of view and light axis, tangent space
    xl = np.stack([dot(xi_m, t[:, None]), dot(xi_m, b[:, None]), dot(xi_m, n[:, None])], -1)
    h = normalize(w[:, None, :] + xl)
    hx, hy, hz = h[..., 0], h[..., 1], h[..., 2]
    q = (fyy * hx * hx - 2.0 * fxy * hx * hy + fxx * hy * hy) / fdet + hz * hz   # m_xyᵀA⁻¹m_xy + m_z²
    d = 1.0 / (np.pi * np.sqrt(fdet) * np.maximum(q * q, FLT_MIN))
    wx, wy = w[:, 0:1], w[:, 1:2]
    proj = np.sqrt(np.maximum(fxx * wx * wx + 2.0 * fxy * wx * wy + fyy * wy * wy
                              + (wz * wz)[:, None], FLT_MIN))
    p = d / (4.0 * proj)
    u_p = (kappa_r[:, None, None] * r_d[:, None, :]) + kappa[..., None] * xi_m
    kp = np.sqrt(dot(u_p, u_p))
    w_dom = normalize(u_p)
    vis = vmf_hemispherical_integral(dot(normalize(u_p), n[:, None, :]), kp)
    g_ratio = brdf.masking_over_4(wz[:, None], np.clip(dot(xi_m, n[:, None, :]), 1e-7, 1.0),
                                  alpha[:, None]) * 4.0 * wz[:, None] \
        * np.clip(dot(xi_m, n[:, None, :]), 1e-7, 1.0) / _ggx_g1(wz, alpha)[:, None]
    g_ratio = np.where(dot(xi_m, n[:, None, :]) > 0, g_ratio, 1.0)
    return (np.exp(log_a) * vis * p * sg_integral(kappa) * g_ratio).astype(dt, copy=False), w_dom, \
        kappa / (kappa + kappa_r[:, None])


def _rough_glossy(ndf, n, v, alpha, xi_m, kappa, a):
    """Rough-receiver shortcut: the BRDF taken at the light lobe's axis,
    ``f(v, ξ_m)·max(0, n·ξ_m)·a·I(κ)`` — exact when ``f·cos`` is constant over the light lobe, so
    it holds for wide BRDF lobes (large α). The price of each cutoff is measured by
    ``bench/savings.py``; off by default."""
    nn = n[:, None, :]
    f = brdf.specular_brdf(nn, v[:, None, :], xi_m, alpha[:, None], ndf)
    return f * np.maximum(dot(nn, xi_m), 0.0) * a * sg_integral(kappa), xi_m, np.ones_like(kappa)


def _glossy(model, ndf, n, v, alpha, xi_m, kappa, log_a, a):
    """Glossy pair weights (C, K) of one receiver model (before × 1/σ², × J, × specular), the
    direction (C, K, 3) where the receiver lobe meets the light lobe — the dominant direction of
    their product, at whose half vector with v the Fresnel is taken
    (:func:`principled.fresnel_ratio`) — and how much of the lobe that light picks out,
    ``t = κ/(κ + η_r)`` (C, K): a light much sharper than the reflection lobe sees the Fresnel of
    its own half vector (t → 1), a much wider one the lobe's average (t → 0)."""
    if model == "sg2024":
        return _sg2024_glossy(n, v, alpha, xi_m, kappa, log_a)
    nn = n[:, None, :]
    (ax, ay, az), (lx, ly) = reflection_asg(n, v, alpha, ndf)
    u_r = (2.0 * np.sqrt(lx * ly))[:, None, None] * az[:, None, :]
    w_dom = normalize(u_r + kappa[..., None] * xi_m)
    coef = brdf.brdf_cos_over_ndf(nn, v[:, None, :], w_dom, alpha[:, None], ndf) \
        * reflection_cap_ratio(lx, ly, n, v, alpha, ndf)[:, None]
    if model in PAPER_LOBES:
        integral = asg_sg_product_integral(ax[:, None], ay[:, None], az[:, None], lx[:, None],
                                           ly[:, None], xi_m, kappa)
    elif model == "sg":
        _, k2, la2 = sg_product(az[:, None, :], (2.0 * np.sqrt(lx * ly))[:, None], xi_m, kappa)
        integral = np.exp(la2) * sg_integral(k2)
    else:
        tl, bl = onb_duff(xi_m)
        half = 0.5 * kappa
        k = xi_m.shape[1]
        integral = asg_asg_product_integral(
            (np.repeat(ax[:, None], k, 1), np.repeat(ay[:, None], k, 1), np.repeat(az[:, None], k, 1)),
            (np.repeat(lx[:, None], k, 1), np.repeat(ly[:, None], k, 1)),
            (tl, bl, xi_m), (half, half))
    eta_r = (2.0 * np.sqrt(lx * ly))[:, None]
    return coef * a * integral, w_dom, kappa / np.maximum(kappa + eta_r, FLT_MIN)


def incident_sg(x, n, mu, var, floor, axis_s, eta):
    """The SG light of VSGLs ``(mu, var, −ξ_e = axis_s, eta)`` (K,) at receivers ``x``, ``n``
    (C,) (§4.1, module docstring): ``(ω_c, σ̃², η_V, ξ_m, κ, log a)``, each (C, K[, 3]) — the
    direction to the mean (n within the σ² floor), σ̃² = max(σ², d²/2^41, floor), η_V = d²/σ̃²,
    and the emission lobe × cap as ``a·G(ω; ξ_m, κ)``. gpu/shaders/sg_lib.glsl ``vsgl_incident``
    is its twin."""
    ell = mu[None, :, :] - x[:, None, :]                        # (C, K, 3)
    d2 = dot(ell, ell)
    near = d2 <= floor
    inv_d = 1.0 / np.sqrt(np.where(near, 1.0, d2))
    omega_c = np.where(near[..., None], np.broadcast_to(n[:, None, :], ell.shape),
                       ell * inv_d[..., None])
    var_t = np.maximum(np.maximum(var[None, :], d2 * (2.0 ** -41)), floor)
    eta_v = np.minimum(d2 / var_t, SHARPNESS_MAX)
    xi_m, kappa, log_a = sg_product(axis_s[None, :, :], eta[None, :], omega_c, eta_v)
    return omega_c, var_t, eta_v, xi_m, kappa, log_a


def _box_lobe(ndf, x, n, v, al, box, eta):
    """The planar model's glossy weights (C, K) of the boxes ``box = (normal, e1, e2, half)``
    with ``mu`` first (core/planar.box_glossy × Ccoef at the box point the lobe meets) and that
    direction (C, K, 3)."""
    asg = reflection_asg(n, v, al, ndf)
    mu, normal, e1, e2, half = box
    wb, w = box_glossy(x, n, asg, mu, normal, e1, e2, half, eta)
    coef = brdf.brdf_cos_over_ndf(n[:, None, :], v[:, None, :], w, al[:, None], ndf) \
        * reflection_cap_ratio(asg[1][0], asg[1][1], n, v, al, ndf)[:, None]
    return coef * wb, w


def near_diffuse(diff, x, n, mu, box, eta):
    """The planar model's diffuse weights (C, K): near a flat Lambertian cluster the box's exact
    irradiance (core/planar.box_diffuse × its radiance 2I(η)/A) instead of Eq. 3's ball, by the
    box weight × :func:`planar.near_weight` (a smooth fade over distance, so no pixel switches).
    Only the pairs with a share are evaluated."""
    normal, e1, e2, half, weight = box
    rel = x[:, None, :] - mu[None, :, :]
    share = weight[None, :] * near_weight(np.sqrt(dot(rel, rel)), half[None, :, :])
    i, k = np.nonzero(share > 0)
    if i.size == 0:
        return diff
    f = box_diffuse(rel[i, k], n[i], normal[k], e1[k], e2[k], half[k])
    out = diff.copy()
    w = share[i, k]
    out[i, k] = (1.0 - w) * diff[i, k] + w * finite_or_zero(box_radiance(eta[k], half[k]) * f)
    return out


def _chunk_kernel(model, ndf, x, n, v, alpha, mu, var, floor, axis_s, eta, comp_diffuse,
                  rough_cutoff=None, coat_alpha=None, fresnel=None, box=None, spread=None):
    """Scalar pair weights (C, K) for the diffuse and glossy receivers, before × J and × albedo,
    and with ``coat_alpha`` (C,) those of the coat lobe too (else None). ``fresnel`` (C, 5):
    the base lobe's Fresnel per pair (:func:`principled.fresnel_ratio`; None: its lobe average).
    ``box = (normal, e1, e2, half, weight)`` (K, ·) of the planar model (core/planar.box_frames),
    ``spread`` (K,) its texels' deviations along their axes (:func:`planar_spread`): Eq. 3's
    emission cosine smoothed by s/d (core/sg.spread_cosine).

    Receivers with GGX α ≥ ``rough_cutoff`` take :func:`_rough_glossy` (None: never)."""
    dt = x.dtype
    omega_c, var_t, eta_v, xi_m, kappa, log_a = incident_sg(x, n, mu, var, floor, axis_s, eta)
    inv_var = 1.0 / var_t
    # a diffuse VSGL's clamped-cosine emission at the cap's axis (sg.lambert_cluster_emission)
    ratio = lambert_emission_ratio(dot(omega_c, axis_s[None, :, :]),
                                   [c[None, :] for c in lambert_emission_constants(eta)])
    ratio = np.where(comp_diffuse[None, :], ratio, 1.0)
    with np.errstate(divide="ignore"):
        log_a = np.where(ratio > 0, log_a + np.log(np.where(ratio > 0, ratio, 1.0)), -np.inf).astype(dt, copy=False)
    a = np.exp(log_a)

    nn = n[:, None, :]
    if model in PAPER_LOBES:
        cos_c = np.maximum(dot(nn, omega_c), 0.0)
        cos_e = dot(omega_c, axis_s[None, :, :])
        clamped = None
        if spread is not None:
            # the texels spread along the axis: the clamped cosine's expectation over them, at
            # r = s/d (d within the σ² floor as ω_c takes it; r ≤ 1e6, where it is ½ already)
            d = np.sqrt(np.maximum(dot(mu[None, :, :] - x[:, None, :], mu[None, :, :] - x[:, None, :]), floor))
            clamped = spread_cosine(cos_e, np.minimum(spread[None, :] / d, 1e6))
        # Eq. 3 with the cluster's clamped-cosine emission (sg.lambert_cluster_emission)
        dd = sg_integral(eta_v) * lambert_cluster_emission(cos_e, eta[None, :], clamped) * cos_c / np.pi
        dg = a * sg_integral(kappa) * np.maximum(dot(nn, xi_m), 0.0) / np.pi
        diff = np.where(comp_diffuse[None, :], dd, dg)
    else:
        diff = a * sg_clamped_cosine_integral(dot(nn, xi_m), kappa)

    front = (dot(n, v) > 0)[:, None]

    def lobe(al, fres=None):
        rough = al >= rough_cutoff if rough_cutoff is not None else np.zeros(al.shape, bool)
        if not rough.any():
            gl, w, t = _glossy(model, ndf, n, v, al, xi_m, kappa, log_a, a)
        elif rough.all():
            gl, w, t = _rough_glossy(ndf, n, v, al, xi_m, kappa, a)
        else:
            gl, w, t = np.empty_like(kappa), np.empty_like(xi_m), np.empty_like(kappa)
            s, r = ~rough, rough
            gl[s], w[s], t[s] = _glossy(model, ndf, n[s], v[s], al[s], xi_m[s], kappa[s], log_a[s], a[s])
            gl[r], w[r], t[r] = _rough_glossy(ndf, n[r], v[r], al[r], xi_m[r], kappa[r], a[r])
        gl = finite_or_zero(fresnel_of(gl, w, t, fres) * inv_var)
        if box is not None:
            # a flat Lambertian cluster's rectangle for the smooth receivers (the rough shortcut,
            # and the rest of the weight, keep the ball); the Fresnel's t is the ball's κ/(κ + η_r)
            wt = np.where(rough[:, None], 0.0, box[4][None, :]).astype(dt, copy=False)
            if np.any(wt > 0):
                gb, wb = _box_lobe(ndf, x, n, v, al, (mu,) + box[:4], eta)
                gl = np.where(wt < 1.0, (1.0 - wt) * gl, 0.0) + wt * finite_or_zero(fresnel_of(gb, wb, t, fres))
        return finite_or_zero(np.where(front, gl, 0.0)).astype(dt, copy=False)

    def fresnel_of(gl, w, t, fres):
        if fres is None:
            return gl
        h = normalize(v[:, None, :] + w, fallback=(0.0, 0.0, 1.0))
        ratio = principled.fresnel_ratio(fres[:, None, :], dot(h, v[:, None, :]))
        return gl * (1.0 + t * (ratio - 1.0))
    diff = finite_or_zero(diff * inv_var)
    if box is not None:
        diff = near_diffuse(diff, x, n, mu, box, eta)
    return (diff.astype(dt, copy=False), lobe(alpha, fresnel),
            None if coat_alpha is None else lobe(coat_alpha))


def _tile_ranges(tiles, kept, chunk_pairs):
    """Chunks of the tile-sorted pixel list: each within one tile, at most ``chunk_pairs`` of
    that tile's kept pairs; tiles that keep nothing get none (their pixels stay 0)."""
    ranges = []
    if tiles.size == 0:
        return ranges
    bounds = np.flatnonzero(np.r_[True, tiles[1:] != tiles[:-1], True])
    for a, b in zip(bounds[:-1], bounds[1:]):
        c = int(kept[tiles[a]])
        if c:
            step = max(16, chunk_pairs // c)
            ranges.extend((s, min(s + step, b)) for s in range(a, b, step))
    return ranges


def planar_boxes(vsgls, dtype=np.float32):
    """The planar model's per-VSGL ``(normal, e1, e2, half, weight)`` (core/planar.box_frames)
    in ``dtype``, as :func:`_chunk_kernel` takes them; None without a covariance."""
    if vsgls.covariance is None:
        return None
    normal = normalize(np.asarray(vsgls.axis if vsgls.normal is None else vsgls.normal, np.float64))
    e1, e2, half, weight = box_frames(vsgls.covariance, normal, vsgls.component == DIFFUSE, vsgls.texels,
                                      vsgls.grid)
    return tuple(asf(a, dtype) for a in (normal, e1, e2, half, weight))


def planar_spread(vsgls, dtype=np.float32):
    """The planar model's per-VSGL deviation of the texels along the emission axis
    (core/planar.axial_deviation) in ``dtype``; None without a covariance."""
    if vsgls.covariance is None:
        return None
    return asf(axial_deviation(vsgls.covariance, vsgls.axis), dtype)


def variance_floor(vsgls, dtype=np.float32):
    """The σ² floor of shading in ``dtype``: the set's scale-aware floor, and never below
    ``tiny·1e8`` so that ``1/σ²`` stays finite (H6). The GLSL backend uses the float32 one."""
    return float(max(vsgls.variance_floor, float(np.finfo(dtype).tiny) * 1e8))


def shade(gbuffer: GBuffer, vsgls: VSGLSet, model=DEFAULT_MODEL, ndf="ggx", dtype=np.float32,
          chunk_pairs=32768, should_stop=None, progress=None, rough_cutoff=None,
          threads=DEFAULT_THREADS, cull=None) -> Indirect:
    """Indirect outgoing radiance ``L = Σ_l E_l ⊙ (ρ_d D_l + ρ_s S_l)`` (§1.1 step 8, §4.4).

    ``rough_cutoff``: receivers with GGX α at or above it take the rough-receiver shortcut.
    ``dtype`` is float32 (the product path) or float64 (the oracle). ``should_stop()`` is polled
    between chunks (raises :class:`Cancelled`); ``progress(fraction)`` is called after each.
    ``threads`` worker threads shade chunks in parallel (the result does not depend on it).
    ``cull`` (:class:`culling.TileCulling`) restricts each tile's pixels to the VSGLs it keeps:
    pixels are taken tile by tile, each chunk within one tile and over that tile's VSGLs only.
    Never returns NaN or Inf.
    """
    if model not in MODELS:
        raise ValueError(f"unknown receiver model {model!r}; expected one of {MODELS}")
    if ndf not in brdf.NDFS:
        raise ValueError(f"unknown NDF {ndf!r}; expected one of {brdf.NDFS}")
    dtype = np.dtype(dtype)
    n_pix = len(gbuffer)
    out_d = np.zeros((n_pix, 3), dtype)
    out_g = np.zeros((n_pix, 3), dtype)
    k = len(vsgls)
    idx = np.flatnonzero(gbuffer.valid)
    if k == 0 or idx.size == 0:
        return Indirect(out_d, out_g)
    origin = vsgls.origin
    mu = asf(vsgls.mean, dtype)
    var = asf(vsgls.variance, dtype)
    axis_s = asf(-vsgls.axis, dtype)
    eta = asf(vsgls.sharpness, dtype)
    j = asf(vsgls.intensity, dtype)
    comp_diffuse = vsgls.component == DIFFUSE
    box = planar_boxes(vsgls, dtype) if model == "planar" else None
    spread = planar_spread(vsgls, dtype) if model == "planar" else None
    rec = None if vsgls.receivers is None else asf(vsgls.receiver_factors, dtype)
    floor = dtype.type(variance_floor(vsgls, dtype))
    chunk = max(16, int(chunk_pairs) // k)
    if cull is None:
        ranges = [(a, min(a + chunk, idx.size)) for a in range(0, idx.size, chunk)]
    else:
        if ndf != "ggx":
            raise ValueError("tile culling bounds the GGX receivers only")
        tile_of = cull.tile_of_pixel()
        idx = idx[np.argsort(tile_of[idx], kind="stable")]      # tile by tile
        ranges = _tile_ranges(tile_of[idx], cull.keep.sum(1), int(chunk_pairs))

    def run(span):
        sel = idx[span[0]:span[1]]
        cols = slice(None)
        if cull is not None:
            t = tile_of[sel[0]]                                  # one tile per range
            cols = np.flatnonzero(cull.keep[t])
        x = asf(gbuffer.position[sel] - origin, dtype)          # local origin: float32 holds (H8)
        n = asf(normalize(gbuffer.normal[sel]), dtype)
        v = asf(normalize(gbuffer.view[sel]), dtype)
        al = asf(np.clip(gbuffer.alpha[sel], 2.0 ** -31, 1.0), dtype)
        coat = gbuffer.coat[sel]
        al_c = asf(np.clip(gbuffer.coat_alpha[sel], 2.0 ** -31, 1.0), dtype) if np.any(coat > 0) else None
        fres = None if gbuffer.fresnel is None else asf(gbuffer.fresnel[sel], dtype)
        wd, wg, wc = _chunk_kernel(model, ndf, x, n, v, al, mu[cols], var[cols], floor, axis_s[cols],
                                   eta[cols], comp_diffuse[cols], rough_cutoff, al_c, fres,
                                   None if box is None else tuple(b[cols] for b in box),
                                   None if spread is None else spread[cols])
        jd = jg = j[cols]
        if rec is not None:                      # VSGLs of objects hidden from diffuse/glossy rays
            jd, jg = jd * rec[cols, 0:1], jg * rec[cols, 1:2]
        out_d[sel] = asf(gbuffer.albedo[sel], dtype) * (wd @ jd)   # chunks write disjoint rows
        glossy = asf(gbuffer.specular[sel], dtype) * (wg @ jg)
        if wc is not None:                       # the coat: a second GGX lobe (principled.py)
            glossy += asf(coat, dtype)[:, None] * (wc @ jg)
        out_g[sel] = glossy
        return sel.size

    done = 0
    # numpy releases the GIL inside its kernels, so chunks run in parallel threads (evaluation.md
    # §4.3: 1.4× on 2 cores); at most 2 chunks per thread are in flight, so memory stays O(chunk)
    with ThreadPoolExecutor(max_workers=max(1, int(threads))) as pool:
        pending = deque()
        for span in ranges:
            if should_stop is not None and should_stop():
                for f in pending:
                    f.cancel()
                raise Cancelled()
            pending.append(pool.submit(run, span))
            while len(pending) >= 2 * max(1, int(threads)):
                done += pending.popleft().result()
                if progress is not None:
                    progress(min(1.0, done / idx.size))
        while pending:
            done += pending.popleft().result()
            if progress is not None:
                progress(min(1.0, done / idx.size))
    return Indirect(finite_or_zero(out_d), finite_or_zero(out_g))
