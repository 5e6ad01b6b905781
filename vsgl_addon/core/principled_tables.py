"""Directional-albedo tables of the GGX microfacet lobe, computed by deterministic quadrature.

Blender 5 Cycles (``kernel/closure/bsdf_microfacet.h``, ``app/cycles_precompute.cpp``) keeps the
same quantities in LUTs; we compute ours from their definitions (principled.md §1.6, §2.1) and
never copy Blender's data. For view cosine μ and roughness r (α = r²), with the height-correlated
Smith term ``G2 = 1/(1 + Λ(μ) + Λ(μ_l))`` and ``f_ss = D·G2/(4 μ μ_l)`` (F = 1):

    E(r, μ)        = ∫ f_ss μ_l dω_l                                    single-scatter albedo
    E_avg(r)       = 2 ∫₀¹ E(r, μ) μ dμ                                 its cosine-weighted average
    s(r, μ, z)     = ∫ D_v(h) [μ_l > 0] · sat((F(h·v, η) − F0(η))/(1 − F0(η))) dh,   η = (1+z²)/(1−z²)
                     (Cycles' definition: the mean of the Fresnel mix factor over visible normals,
                     reflections below the horizon counting 0; it sets the layer weights)
    s_lobe(r, μ, z) = ∫ f_ss μ_l · sat(…) dω_l / E     (the same factor averaged over the lobe's
                     energy: the Fresnel that multiplies a lobe integral)
    s5(r, μ)       = ∫ f_ss μ_l (1 − h·v)⁵ dω_l / E                    (Schlick term of F82)
    t6(r, μ)       = ∫ f_ss μ_l (h·v)(1 − h·v)⁶ dω_l / E               (F82's tint term)

Each integral is written over the visible-normal distribution (Heitz 2018; spherical-cap
sampling of Dupuy & Benyoub 2023): ``∫ f_ss μ_l g dω_l = ∫ D_v(h) (G2/G1(μ)) g dh``, a smooth
integrand on the unit square, taken with an N×N midpoint rule (no random numbers: the tables are
reproducible to the bit). Nodes are Cycles' (x = i/(n−1), linear interpolation, clamped; the end
nodes evaluated at r ≥ 1e-4, μ ≥ 1e-4, 1e-4 ≤ z ≤ 0.99, as ``cycles_precompute.cpp`` does):
E and the F82 terms 32 × 32 over (r, μ), s and s_lobe 16 × 16 × 16 over (r, μ, z).

``tools/principled_tables.py`` writes the shipped ``principled_tables.npz``; the tests check
entries against an independent float64 quadrature over the hemisphere.
"""
from __future__ import annotations

import os
from functools import lru_cache

import numpy as np

#: end-node clamps of the table axes (cycles_precompute.cpp): r, μ ≥ 1e-4; z in [1e-4, 0.99]
AXIS_MIN, Z_MAX = 1e-4, 0.99
E_SIZE, S_SIZE = 32, 16
DATA = os.path.join(os.path.dirname(os.path.abspath(__file__)), "principled_tables.npz")


def smith_lambda(mu, alpha):
    """GGX ``Λ(μ) = (√(1 + α²(1 − μ²)/μ²) − 1)/2`` (principled.md §1.2)."""
    mu = np.clip(mu, 1e-12, 1.0)
    return 0.5 * (np.sqrt(1.0 + alpha * alpha * (1.0 - mu * mu) / (mu * mu)) - 1.0)


def fresnel_dielectric(c, eta):
    """Exact unpolarised dielectric Fresnel at cosine ``c`` (Cycles ``fresnel_dielectric_cos``)."""
    c = np.abs(c)
    g2 = eta * eta - 1.0 + c * c
    g = np.sqrt(np.maximum(g2, 0.0))
    a = (g - c) / np.maximum(g + c, 1e-300)
    b = (c * (g + c) - 1.0) / np.maximum(c * (g - c) + 1.0, 1e-300)
    return np.where(g2 > 0.0, np.minimum(0.5 * a * a * (1.0 + b * b), 1.0), 1.0)


def eta_of_z(z):
    """Table IOR axis: ``z = √((η−1)/(η+1))`` ⇔ ``η = (1 + z²)/(1 − z²)`` (z < 1)."""
    z2 = np.clip(z, AXIS_MIN, Z_MAX) ** 2
    return (1.0 + z2) / (1.0 - z2)


def _visible_normals(mu, alpha, n):
    """Half vectors ``h`` (…, N², 3) of the N×N midpoint grid mapped through the visible-normal
    distribution of view ``v = (√(1−μ²), 0, μ)``, with ``v`` (…, 1, 3)."""
    u = (np.arange(n) + 0.5) / n
    u1, u2 = np.meshgrid(u, u, indexing="ij")
    u1, u2 = u1.reshape(-1), u2.reshape(-1)
    mu = np.asarray(mu, float)[..., None]
    alpha = np.asarray(alpha, float)[..., None]
    v = np.stack(np.broadcast_arrays(np.sqrt(1.0 - mu * mu), 0.0 * mu, mu), -1)
    vh = np.stack(np.broadcast_arrays(alpha * v[..., 0], 0.0 * mu, v[..., 2]), -1)
    vh /= np.linalg.norm(vh, axis=-1, keepdims=True)
    phi = 2.0 * np.pi * u1
    z = (1.0 - u2) * (1.0 + vh[..., 2]) - vh[..., 2]
    st = np.sqrt(np.clip(1.0 - z * z, 0.0, 1.0))
    hs = np.stack([st * np.cos(phi) + vh[..., 0], st * np.sin(phi) + vh[..., 1], z + vh[..., 2]], -1)
    h = np.stack([alpha * hs[..., 0], alpha * hs[..., 1], np.maximum(hs[..., 2], 0.0)], -1)
    h /= np.maximum(np.linalg.norm(h, axis=-1, keepdims=True), 1e-300)
    return h, v


def lobe_averages(mu, alpha, n=192):
    """``(E, h·v, w, above)`` for view cosines ``mu`` (…): the single-scatter albedo, the
    per-sample ``h·v``, weight ``w = (G2/G1)/N²`` of the visible-normal rule (``Σ w = E``) and
    ``above = [μ_l > 0]/N²``."""
    h, v = _visible_normals(mu, alpha, n)              # v: (…, 1, 3), h: (…, N², 3)
    hv = np.sum(h * v, -1)
    lz = 2.0 * hv * h[..., 2] - v[..., 2]
    a = np.asarray(alpha, float)[..., None]
    lam_v = smith_lambda(np.asarray(mu, float)[..., None], a)
    lam_l = smith_lambda(np.maximum(lz, 1e-12), a)
    w = np.where(lz > 0.0, (1.0 + lam_v) / (1.0 + lam_v + lam_l), 0.0) / (n * n)
    return w.sum(-1), np.clip(hv, 0.0, 1.0), w, (lz > 0.0) / (n * n)


def compute_tables(n=192):
    """Every table as float64 arrays: ``E[r, μ]``, ``E_avg[r]``, ``s[z, μ, r]``,
    ``s_lobe[z, μ, r]``, ``s5[r, μ]``, ``t6[r, μ]`` (E, s5, t6: 32 × 32; s, s_lobe: 16³)."""
    def axes(size):
        x = np.maximum(np.linspace(0.0, 1.0, size), AXIS_MIN)
        return x, x
    r, mu = axes(E_SIZE)
    alpha = r * r
    e = np.zeros((E_SIZE, E_SIZE))
    s5 = np.zeros_like(e)
    t6 = np.zeros_like(e)
    for i in range(E_SIZE):
        ei, hv, w, _ = lobe_averages(mu, alpha[i], n)
        e[i] = ei
        s5[i] = np.sum(w * (1.0 - hv) ** 5, -1) / ei
        t6[i] = np.sum(w * hv * (1.0 - hv) ** 6, -1) / ei
    # E_avg from a 64-node Gauss–Legendre rule in μ (the 32 table nodes are too coarse near 0)
    xg, wg = np.polynomial.legendre.leggauss(64)
    mu_g = 0.5 * (xg + 1.0)
    e_avg = np.array([np.sum(wg * lobe_averages(mu_g, a, n)[0] * mu_g) for a in alpha])
    e_avg = np.clip(e_avg, 0.0, 1.0)
    rs, mus = axes(S_SIZE)
    zs = np.linspace(0.0, 1.0, S_SIZE)
    etas = eta_of_z(zs)
    f0 = ((etas - 1.0) / (etas + 1.0)) ** 2
    s = np.zeros((S_SIZE, S_SIZE, S_SIZE))
    s_lobe = np.zeros_like(s)
    for i, a in enumerate(rs * rs):
        ei, hv, w, above = lobe_averages(mus, a, n)
        for k, (eta, f) in enumerate(zip(etas, f0)):
            sk = np.clip((fresnel_dielectric(hv, eta) - f) / max(1.0 - f, 1e-12), 0.0, 1.0)
            s[k, :, i] = np.sum(above * sk, -1)
            s_lobe[k, :, i] = np.sum(w * sk, -1) / ei
    return {"E": e, "E_avg": e_avg, "s": s, "s_lobe": s_lobe, "s5": s5, "t6": t6}


@lru_cache(maxsize=1)
def tables():
    """The shipped tables (``principled_tables.npz``), computed on the fly if it is missing."""
    if os.path.exists(DATA):
        with np.load(DATA) as data:
            return {k: data[k].astype(np.float64) for k in data.files}
    return compute_tables()


def lookup(table, *coords):
    """Cycles' ``lookup_table_read{,_2D,_3D}``: each coordinate in [0, 1] (clamped) maps to
    ``x·(n−1)`` and is interpolated linearly. ``table`` axes are in the order of ``coords``;
    coordinates broadcast together."""
    coords = np.broadcast_arrays(*[np.asarray(c, float) for c in coords])
    idx, frac = [], []
    for c, size in zip(coords, table.shape):
        x = np.clip(c, 0.0, 1.0) * (size - 1)
        i = np.minimum(np.floor(x).astype(np.int64), size - 2)
        idx.append(i)
        frac.append(x - i)
    out = np.zeros(coords[0].shape)
    for corner in range(1 << len(coords)):
        w = np.ones(coords[0].shape)
        sel = []
        for d in range(len(coords)):
            bit = (corner >> d) & 1
            w = w * (frac[d] if bit else 1.0 - frac[d])
            sel.append(idx[d] + bit)
        out += w * table[tuple(sel)]
    return out
