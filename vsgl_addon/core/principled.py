"""Blender 5's Principled BSDF as Cycles evaluates it (principled.md §1–§2), in two forms:

* :func:`brdf` — the exact BSDF of one closure stack for a view ``v`` and light ``l``, the oracle
  (brute-force VPL sum, quadrature tests);
* :func:`receiver_weights` / :func:`texel_weights` — the per-point factors that turn the
  F = 1 single-scatter GGX lobe integrals of the SG/ASG shading into the Principled BSDF, the
  EEVEE-style split (principled.md §3.4, §4 "suggested fix"): glossy ≈ (lobe-averaged Fresnel ×
  energy compensation) × ∫ L f_ss cos.

The closure stack, top to bottom (Cycles ``svm/closure.h``, ``CLOSURE_BSDF_PRINCIPLED_ID``):

1. **Coat**: GGX (α_c = r_c²), exact dielectric Fresnel at the coat IOR η_c, energy preserved;
   the layers below get ``W = sat(1 − w_c A_c(μ))·mix(1, tint_c^(1/cos θ_t), w_c)`` with A_c the
   coat's albedo and cos θ_t the view cosine refracted into the coat.
2. **Metal** (weight m): GGX with the F82-tint Fresnel (F0 = base, F82 = specular tint).
3. **Dielectric specular** (weight 1 − m): GGX with the generalised-Schlick Fresnel
   ``F = mix(F0(η')·tint, 1, sat((F_d(h·v, η') − F0(η'))/(1 − F0(η'))))``, η' the IOR adjusted
   by Specular IOR Level (:func:`adjusted_ior`); η' = 1 removes the layer.
4. **Diffuse** (weight 1 − m): Lambert, ``base/π · (1 − max_channel(A_s(μ)))`` with A_s the
   dielectric layer's albedo at the view cosine.

Every GGX layer is multiplied by Cycles' energy compensation (Multiscatter GGX, the node's
default): ``k(μ) = 1 + F_ms(1 − E)/E`` with ``F_ms = F_ss E_avg/(1 − F_ss(1 − E_avg))`` (§1.6),
and a layer's albedo is ``A = (E + F_ms(1 − E))·F̄`` with F̄ its lobe-averaged Fresnel (§2.1).
All view-dependent factors use μ = n·v where v points to the *previous* path vertex (Cycles'
``wi``): the camera at a receiver, the receiver at an RSM texel. Sheen, transmission and
subsurface are not modelled (their inputs are read as 0).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .brdf import specular_brdf
from .numerics import ALPHA_MIN, dot, normalize
from .principled_tables import fresnel_dielectric, lookup, tables

__all__ = ["Principled", "adjusted_ior", "f0_of_ior", "fresnel_dielectric", "brdf",
           "receiver_weights", "texel_weights", "glossy_albedo"]

#: Gauss–Legendre nodes on μ ∈ [0, 1] for the cosine-weighted average of a texel's diffuse
#: weight over the directions it emits into (error < 4e-4 against 64 nodes, tests)
TEXEL_NODES = 6


@dataclass
class Principled:
    """Principled BSDF inputs per point (arrays broadcast to n points)."""
    base: np.ndarray                 # (n, 3) base colour
    metallic: np.ndarray             # (n,)
    roughness: np.ndarray            # (n,) perceptual r (α = r²)
    ior: np.ndarray                  # (n,) IOR adjusted by Specular IOR Level (1: no specular layer)
    tint: np.ndarray                 # (n, 3) specular tint
    coat_weight: np.ndarray          # (n,)
    coat_roughness: np.ndarray       # (n,)
    coat_ior: np.ndarray             # (n,)
    coat_tint: np.ndarray            # (n, 3)
    #: (n,) what the whole closure is scaled by (a Mix Shader's reflecting part, scene/nodes)
    weight: np.ndarray = 1.0

    def __post_init__(self):
        base = np.asarray(self.base, np.float64).reshape(-1, 3)
        n = base.shape[0]
        self.base = base

        def col(x):
            return np.broadcast_to(np.asarray(x, np.float64), (n, 3)).copy()

        def sca(x):
            return np.broadcast_to(np.asarray(x, np.float64).reshape(-1) if np.ndim(x) else x, (n,)).copy()
        self.metallic = np.clip(sca(self.metallic), 0.0, 1.0)
        self.roughness = np.clip(sca(self.roughness), 0.0, 1.0)
        self.ior = np.maximum(sca(self.ior), 1.0)
        self.tint = col(self.tint)
        self.coat_weight = np.clip(sca(self.coat_weight), 0.0, 1.0)
        self.coat_roughness = np.clip(sca(self.coat_roughness), 0.0, 1.0)
        self.coat_ior = np.maximum(sca(self.coat_ior), 1.0)
        self.coat_tint = col(self.coat_tint)
        self.weight = np.maximum(sca(self.weight), 0.0)

    def __len__(self):
        return self.base.shape[0]

    def take(self, idx):
        return Principled(*(getattr(self, f)[idx] for f in FIELDS))

    def packed(self):
        """(n, 16) float32, the raster's four material attributes/targets: (base.rgb, metallic),
        (tint.rgb, roughness), (ior', coat weight, coat roughness, coat ior), (coat tint.rgb, weight)."""
        out = np.zeros((len(self), 16), np.float32)
        out[:, 0:3], out[:, 3] = self.base, self.metallic
        out[:, 4:7], out[:, 7] = self.tint, self.roughness
        out[:, 8], out[:, 9], out[:, 10], out[:, 11] = self.ior, self.coat_weight, self.coat_roughness, self.coat_ior
        out[:, 12:15], out[:, 15] = self.coat_tint, self.weight
        return out

    @staticmethod
    def unpacked(arr):
        """Inverse of :meth:`packed` for (n, 16) arrays (the raster read-back)."""
        a = np.asarray(arr, np.float64)
        return Principled(a[:, 0:3], a[:, 3], a[:, 7], a[:, 8], a[:, 4:7], a[:, 9], a[:, 10], a[:, 11],
                          a[:, 12:15], a[:, 15])


FIELDS = ("base", "metallic", "roughness", "ior", "tint", "coat_weight", "coat_roughness", "coat_ior",
          "coat_tint", "weight")
def f0_of_ior(eta):
    """``F0 = ((η − 1)/(η + 1))²``."""
    eta = np.asarray(eta, np.float64)
    return ((eta - 1.0) / (eta + 1.0)) ** 2


def adjusted_ior(ior, level):
    """The IOR Cycles gives the dielectric Fresnel for a Specular IOR Level (closure.h 411–420):
    ``F0 = F0(ior)·2·level`` (≤ 0.99) and ``η' = (1 + √F0)/(1 − √F0)``; level 0.5 keeps ``ior``."""
    ior = np.maximum(np.asarray(ior, np.float64), 1.0)
    level = np.maximum(np.asarray(level, np.float64), 0.0)
    f0 = np.minimum(f0_of_ior(ior) * 2.0 * level, 0.99)
    sq = np.sqrt(f0)
    return np.where(level == 0.5, ior, (1.0 + sq) / (1.0 - sq))


def _z_of_eta(eta):
    return np.sqrt(np.abs((eta - 1.0) / (eta + 1.0)))


def fresnel_generalized(c, f0t, eta):
    """Principled dielectric Fresnel (bsdf_microfacet.h ``microfacet_fresnel``, exponent < 0):
    ``mix(f0·tint, 1, sat((F_d(c, η) − F0(η))/(1 − F0(η))))``; ``c`` (…), ``f0t`` (…, 3)."""
    f0 = f0_of_ior(eta)
    s = np.clip((fresnel_dielectric(c, eta) - f0) / np.maximum(1.0 - f0, 1e-12), 0.0, 1.0)
    return f0t + (1.0 - f0t) * s[..., None]


def _f82_b(f0, tint):
    """F82-tint's ``b = F_schlick(1/7)·7/(6/7)⁶·(1 − tint)`` (bsdf_util.h 140–191)."""
    f = 6.0 / 7.0
    return (f0 + (1.0 - f0) * f ** 5) * (7.0 / f ** 6) * (1.0 - np.minimum(tint, 1.0))


def fresnel_f82(c, f0, tint):
    """``sat(F0 + (1 − F0)(1 − c)⁵ − b·c(1 − c)⁶)``; ``c`` (…), ``f0``, ``tint`` (…, 3)."""
    c = np.clip(c, 0.0, 1.0)[..., None]
    return np.clip(f0 + (1.0 - f0) * (1.0 - c) ** 5 - _f82_b(f0, tint) * c * (1.0 - c) ** 6, 0.0, 1.0)


def fss_dielectric(eta):
    """Cycles' fit of the hemispherical average of F_d (``fresnel_dielectric_Fss``, η ≥ 1)."""
    return (eta - 1.0) / (4.08567 + 1.00071 * eta)


def fss_generalized(f0t, eta):
    """F_ss of the Principled dielectric: ``mix(f0t, 1, sat((F_ss,d(η) − F0)/(1 − F0)))``."""
    f0 = f0_of_ior(eta)
    s = np.clip((fss_dielectric(eta) - f0) / np.maximum(1.0 - f0, 1e-12), 0.0, 1.0)
    return f0t + (1.0 - f0t) * s[..., None]


def fss_f82(f0, tint):
    """``mix(F0, 1, 1/21) − b/126`` (``fresnel_f82_Fss``)."""
    return f0 + (1.0 - f0) / 21.0 - _f82_b(f0, tint) / 126.0


def ggx_albedo(roughness, mu):
    """``(E(r, μ), E_avg(r))`` of the single-scatter GGX lobe (:mod:`.principled_tables`)."""
    t = tables()
    return lookup(t["E"], roughness, mu), lookup(t["E_avg"], roughness)


def energy(fss, e, e_avg):
    """``(k, darkening)`` of Cycles' ``microfacet_ggx_preserve_energy``: the factor on the
    single-scatter BSDF ``k = 1 + F_ms(1 − E)/E`` and the layer albedo factor ``E·k``."""
    e = np.maximum(e, 1e-6)[..., None]
    ea = np.asarray(e_avg)[..., None]
    fms = fss * ea / np.maximum(1.0 - fss * (1.0 - ea), 1e-12)
    k = 1.0 + fms * (1.0 - e) / e
    return k, e * k


def _layers(p: Principled, mu):
    """Per-point layer factors at view cosine ``mu`` (n,): a dict of the coat, metal and
    dielectric lobes' ``k·F̄`` (the factor on ∫ L f_ss cos), their albedos, the coat's weight on
    the layers below and the diffuse weight."""
    mu = np.clip(mu, 0.0, 1.0)
    t = tables()
    # coat
    e_c, ea_c = ggx_albedo(p.coat_roughness, mu)
    f0c = f0_of_ior(p.coat_ior)[:, None] * np.ones(3)
    k_c, dark_c = energy(fss_generalized(f0c, p.coat_ior), e_c, ea_c)
    zc = _z_of_eta(p.coat_ior)
    # a coat of IOR 1 reflects nothing (F_d(c, 1) = 0); the tables' z = 0 node is taken at η > 1
    fbar_c = np.where((p.coat_ior > 1.0)[:, None],
                      f0c + (1.0 - f0c) * lookup(t["s_lobe"], zc, mu, p.coat_roughness)[:, None], 0.0)
    a_c = (dark_c * (f0c + (1.0 - f0c) * lookup(t["s"], zc, mu, p.coat_roughness)[:, None]))[:, 0]
    a_c = np.where(p.coat_ior > 1.0, a_c, 0.0)
    cos_t = np.sqrt(np.maximum(1.0 - (1.0 - mu * mu) / (p.coat_ior * p.coat_ior), 0.0))
    tint_t = np.power(np.maximum(p.coat_tint, 0.0), 1.0 / np.maximum(cos_t, 1e-6)[:, None])
    w_c = p.coat_weight
    below = np.clip(1.0 - w_c * a_c, 0.0, 1.0)[:, None] * (1.0 + w_c[:, None] * (tint_t - 1.0))
    below = np.where(w_c[:, None] > 0.0, below, 1.0)
    # metal and dielectric share the base roughness
    e_b, ea_b = ggx_albedo(p.roughness, mu)
    f0m = np.clip(p.base, 0.0, 1.0)
    k_m, dark_m = energy(fss_f82(f0m, p.tint), e_b, ea_b)
    fbar_m = np.clip(f0m + (1.0 - f0m) * lookup(t["s5"], p.roughness, mu)[:, None]
                     - _f82_b(f0m, p.tint) * lookup(t["t6"], p.roughness, mu)[:, None], 0.0, 1.0)
    has_d = p.ior > 1.0
    f0t = f0_of_ior(p.ior)[:, None] * p.tint
    k_d, dark_d = energy(fss_generalized(f0t, p.ior), e_b, ea_b)
    z = _z_of_eta(p.ior)
    fbar_d = f0t + (1.0 - f0t) * lookup(t["s_lobe"], z, mu, p.roughness)[:, None]
    a_d = np.where(has_d[:, None], dark_d * (f0t + (1.0 - f0t) * lookup(t["s"], z, mu, p.roughness)[:, None]), 0.0)
    m = p.metallic[:, None]
    # the base lobe's Fresnel per light direction, A + B s_d(c) + C (1−c)⁵ + D c(1−c)⁶ (channel
    # means), relative to its lobe average (:func:`receiver_fresnel`)
    dmask = has_d[:, None]
    coeff = np.stack([(below * (m * k_m * f0m + np.where(dmask, (1.0 - m) * k_d * f0t, 0.0))).mean(-1),
                      (below * np.where(dmask, (1.0 - m) * k_d * (1.0 - f0t), 0.0)).mean(-1),
                      (below * m * k_m * (1.0 - f0m)).mean(-1),
                      -(below * m * k_m * _f82_b(f0m, p.tint)).mean(-1)], -1)
    base_mean = (below * (m * k_m * fbar_m + np.where(dmask, (1.0 - m) * k_d * fbar_d, 0.0))).mean(-1)
    coeff = np.where((base_mean > 0)[:, None], coeff / np.where(base_mean > 0, base_mean, 1.0)[:, None],
                     np.array([1.0, 0.0, 0.0, 0.0]))
    return {"fresnel": coeff, "coat": w_c * (k_c * fbar_c)[:, 0], "coat_albedo": w_c * (dark_c * fbar_c)[:, 0], "below": below,
            "metal": below * m * k_m * fbar_m, "metal_albedo": below * m * dark_m * fbar_m,
            "dielectric": np.where(has_d[:, None], below * (1.0 - m) * k_d * fbar_d, 0.0),
            "dielectric_albedo": np.where(has_d[:, None], below * (1.0 - m) * dark_d * fbar_d, 0.0),
            "diffuse": below * (1.0 - m) * np.clip(1.0 - a_d.max(-1), 0.0, 1.0)[:, None],
            "k": (k_c[:, 0], k_m, k_d)}


def receiver_weights(p: Principled, mu_view):
    """What a camera receiver multiplies the shading's F = 1 lobe integrals by, at its view
    cosine: ``(albedo (n,3), specular (n,3), coat (n,))`` — the diffuse albedo with its layer
    weights, the base lobe's ``W·[m k_m F̄_82 + (1 − m) k_d F̄_d]`` and the coat lobe's
    ``w_c k_c F̄_c`` (lobe-averaged Fresnel F̄ from the tables, principled.md §4)."""
    lay = _layers(p, mu_view)
    w = p.weight
    return lay["diffuse"] * (p.base * w[:, None]), (lay["metal"] + lay["dielectric"]) * w[:, None], lay["coat"] * w


def glossy_albedo(p: Principled, mu_view):
    """Cycles' Glossy Color pass of a point seen at cosine ``mu_view`` (principled.md §2.1): the
    sum of its glossy closures' albedo estimates, coat included, times the closure weight (n, 3)."""
    lay = _layers(p, mu_view)
    return (lay["metal_albedo"] + lay["dielectric_albedo"] + lay["coat_albedo"][:, None]) * p.weight[:, None]


#: max over c of c(1 − c)⁶ (at c = 1/7): bounds the F82 tint term of :func:`fresnel_ratio`
Q_MAX = (1.0 / 7.0) * (6.0 / 7.0) ** 6


def receiver_fresnel(p: Principled, mu_view):
    """The base lobe's Fresnel as a function of the light direction, relative to the lobe average
    that :func:`receiver_weights` folds into ``specular``: (n, 5) = (A, B, C, D, η') with
    ``R(c) = A + B·s_d(c; η') + C·(1 − c)⁵ + D·c(1 − c)⁶`` (:func:`fresnel_ratio`), c = h·v.

    The shading evaluates R per VSGL at the half vector of the view and the product lobe's
    dominant direction, so a sharp light sees the Fresnel of its own half vector instead of the
    lobe's average (the split's error at rough, grazing, low-IOR receivers, docs/numerics.md).
    Channel means: the Fresnel's colour stays the lobe average's."""
    return np.concatenate([_layers(p, mu_view)["fresnel"], p.ior[:, None]], -1)


def fresnel_ratio(coeff, c):
    """``R(c) = max(0, A + B·s_d(c) + C·(1 − c)⁵ + D·c(1 − c)⁶)`` for coefficients (…, 5) from
    :func:`receiver_fresnel` (broadcasting against ``c``)."""
    coeff = np.asarray(coeff)
    eta = coeff[..., 4]
    f0 = f0_of_ior(eta)
    c = np.clip(c, 0.0, 1.0)
    s = np.where(eta > 1.0, np.clip((fresnel_dielectric(c, np.maximum(eta, 1.0)) - f0)
                                    / np.maximum(1.0 - f0, 1e-12), 0.0, 1.0), 0.0)
    omc = 1.0 - c
    p5 = omc ** 5
    return np.maximum(coeff[..., 0] + coeff[..., 1] * s + coeff[..., 2] * p5 + coeff[..., 3] * c * p5 * omc, 0.0)


def fresnel_ratio_bound(coeff):
    """An upper bound of :func:`fresnel_ratio` over every c (tile culling)."""
    coeff = np.asarray(coeff)
    return coeff[..., 0] + np.maximum(coeff[..., 1], 0.0) + np.maximum(coeff[..., 2], 0.0) \
        + np.maximum(coeff[..., 3], 0.0) * Q_MAX


def texel_weights(p: Principled, mu_light):
    """What an RSM texel (a VPL lit from cosine ``mu_light``) reflects, per unit incident flux:
    ``(albedo (n,3), specular (n,3), alpha (n,))``.

    ``albedo``: the diffuse weight averaged over the directions it emits into,
    ``2∫₀¹ w_d(μ) μ dμ`` (Gauss–Legendre, :data:`TEXEL_NODES`), because Cycles takes the diffuse
    layer's weight at the direction towards the receiver, unknown here. ``specular``: the glossy
    layers' albedo at ``mu_light`` (by reciprocity, the power the texel's glossy lobe reflects),
    coat included. ``alpha``: the GGX α of the glossy lobe — the coat's where it reflects more than
    the base, else the base's (one lobe per texel).
    """
    x, w = np.polynomial.legendre.leggauss(TEXEL_NODES)
    mus = 0.5 * (x + 1.0)
    diffuse = np.zeros((len(p), 3))
    for mu, wt in zip(mus, w):
        diffuse += (wt * mu) * _layers(p, np.full(len(p), mu))["diffuse"]
    lay = _layers(p, mu_light)
    base = lay["metal_albedo"] + lay["dielectric_albedo"]
    coat = lay["coat_albedo"]
    use_coat = coat > base.sum(-1) / 3.0
    alpha = np.where(use_coat, p.coat_roughness, p.roughness) ** 2
    w = p.weight[:, None]
    return diffuse * p.base * w, (base + coat[:, None]) * w, np.clip(alpha, ALPHA_MIN, 1.0)


#: μ nodes on which a point's layer factors are tabulated when many directions share it (the
#: brute force's texels, seen from every receiver); linear interpolation between them stays within
#: 1e-3 of the largest BRDF value (measured 4.7e-4, tests) — below the tables' own interpolation
MU_NODES = 129


class LayerTable:
    """Each point's layer factors (:func:`_layers`) on :data:`MU_NODES` view cosines, for
    :func:`brdf` at many views per point: built once, interpolated linearly per pair."""

    def __init__(self, p: Principled):
        m = MU_NODES
        self.layers = _layers(p.take(np.repeat(np.arange(len(p)), m)), np.tile(np.linspace(0.0, 1.0, m), len(p)))

    def at(self, rows, mu):
        """``per_pair(a)`` mapping a tabulated array to the (P, K) pairs of points ``rows`` (P,)
        at view cosines ``mu`` (P, K)."""
        m = MU_NODES
        x = mu * (m - 1)
        i = np.minimum(np.floor(x).astype(np.int64), m - 2)
        f = x - i
        base = (np.asarray(rows) * m)[:, None] + i

        def per_pair(a):
            a = np.asarray(a)
            ff = f.reshape(f.shape + (1,) * (a.ndim - 1))
            return a[base] * (1.0 - ff) + a[base + 1] * ff
        return per_pair


def brdf(p: Principled, n, v, l, table=None):
    """Exact Principled BRDF ``(f_diffuse, f_glossy)``, each (P, K, 3), for unit normal ``n`` and
    view ``v`` (Cycles' ``wi``: towards the previous vertex), each (P, 1, 3) or (P, K, 3), and
    light ``l`` (P, K, 3); ``p`` has P points. Per-microfacet Fresnel at ``h·v``, energy
    compensation and layer weights at ``μ = n·v`` (per pair where ``v`` varies). ``table``:
    ``(LayerTable, rows)`` of a larger point set that ``p`` is ``rows`` of, whose tabulated layer
    factors are used instead of evaluating them per pair."""
    mu = np.clip(dot(n, v), 0.0, 1.0)
    mu = np.broadcast_to(mu, (len(p), max(mu.shape[1], 1)))
    kv = mu.shape[1]
    if table is not None:
        lay = table[0].layers
        per_pair = table[0].at(table[1], mu)
    else:
        lay = _layers(p.take(np.repeat(np.arange(len(p)), kv)), mu.reshape(-1))

        def per_pair(a):
            return np.asarray(a).reshape((len(p), kv) + np.shape(a)[1:])
    h = normalize(v + l, fallback=(0.0, 0.0, 1.0))
    hv = np.clip(dot(h, v), 0.0, 1.0)
    a_b = np.maximum(p.roughness ** 2, ALPHA_MIN)[:, None]
    f_b = specular_brdf(n, v, l, a_b, h=h)[..., None]
    below = per_pair(lay["below"])
    m = p.metallic[:, None, None]
    glossy = np.zeros(hv.shape + (3,))
    # each layer only where some point has it (the brute force's inner loop)
    if np.any(p.metallic > 0):
        f0m = np.clip(p.base, 0.0, 1.0)[:, None]
        glossy += below * m * per_pair(lay["k"][1]) * fresnel_f82(hv, f0m, p.tint[:, None]) * f_b
    has_d = p.ior > 1.0
    if np.any(has_d & (p.metallic < 1)):
        f0t = (f0_of_ior(p.ior)[:, None] * p.tint)[:, None]
        glossy += np.where(has_d[:, None, None], below * (1.0 - m) * per_pair(lay["k"][2])
                           * fresnel_generalized(hv, f0t, p.ior[:, None]) * f_b, 0.0)
    if np.any(p.coat_weight > 0):
        a_c = np.maximum(p.coat_roughness ** 2, ALPHA_MIN)[:, None]
        glossy += (p.coat_weight[:, None] * per_pair(lay["k"][0]))[..., None] \
            * fresnel_dielectric(hv, p.coat_ior[:, None])[..., None] * specular_brdf(n, v, l, a_c, h=h)[..., None]
    front = (dot(n, l) > 0) & (dot(n, v) > 0)
    w = p.weight[:, None, None]
    diffuse = np.where(front[..., None], per_pair(lay["diffuse"]) * p.base[:, None] * (w / np.pi), 0.0)
    return diffuse, np.where(front[..., None], glossy * w, 0.0)
