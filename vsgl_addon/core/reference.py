"""Oracles: the brute-force VPL sum that VSGLs approximate, and dense quadrature on the sphere.

Brute-force VPL sum (evaluation.md §2.1; Dachsbacher & Stamminger 2005), float64 — the exact
quantity VSGLs approximate, with the exact BRDFs at both bounces::

    I_k(ω)  = Φ_in,k · f_k(ω, l_k) · max(0, n_k·ω)                          (VPL intensity)
    L(x, v) = Σ_k V(x, y_k) · I_k(−ω_k) · f_x(v, ω_k) · max(0, n·ω_k) / max(d_k², r_min²)

with ω_k the direction from x to texel k and V the binary visibility of the segment between them
(visibility.md §6.1), ray cast against the scene's triangles (:class:`raycast.Occluders`) when
``occluders`` is given, else 1 (the unshadowed sum the paper's VSGLs approximate). Where the G-buffer and the RSM carry their raw
Principled inputs (``material``), f is Blender's Principled BSDF exactly as Cycles evaluates it
(:func:`principled.brdf`: per-microfacet Fresnel, energy compensation, layer weights at the cosine
towards the previous vertex — the camera at x, the receiver at texel k), and the texel's diffuse
and glossy parts are scaled by its light's ray visibility: the oracle of the whole approximation.
Otherwise ``f = ρ_d/π + ρ_s f_s`` with the F = 1 microfacet BRDF of :mod:`.brdf`, the oracle of
the clustering for given albedo and specular colour.
"""
from __future__ import annotations

import numpy as np

from . import brdf, principled
from .numerics import dot, normalize
from .shading import Cancelled, GBuffer, Indirect
from .vsgl import RSM


def vpl_brute_force(gbuffer: GBuffer, rsm: RSM, ndf="ggx", min_distance=0.0, chunk_pairs=1 << 18,
                    should_stop=None, occluders=None, eps=None) -> Indirect:
    """The unclamped (``min_distance = 0``) brute-force VPL sum over every valid RSM texel.

    ``occluders`` (:class:`raycast.Occluders`, in the G-buffer's frame): each pair that carries
    light is ray cast from ``x + ε·n_x`` to ``y_k + ε·n_k``, shortened by ε at both ends, with
    ``ε`` (default 10⁻⁴ of the pixels' and texels' extent) well above float32 rounding of the
    rasterized positions and far below any wall's thickness."""
    n_pix = len(gbuffer)
    out_d = np.zeros((n_pix, 3))
    out_g = np.zeros((n_pix, 3))
    tex = np.flatnonzero(rsm.valid & (rsm.flux.sum(-1) > 0))
    pix = np.flatnonzero(gbuffer.valid)
    if tex.size == 0 or pix.size == 0:
        return Indirect(out_d, out_g)
    y = rsm.position[tex]
    ny = normalize(rsm.normal[tex])
    ly = normalize(rsm.to_light[tex])
    phi = rsm.flux[tex]
    rho_d = rsm.albedo[tex]
    rho_s = rsm.specular[tex]
    a_y = rsm.alpha[tex]
    r2min = max(min_distance, 0.0) ** 2
    exact = gbuffer.material is not None and rsm.material is not None
    rec_d, rec_g = (float(x) for x in rsm.receivers)     # its objects' ray visibility
    if occluders is not None and eps is None:
        pts = np.concatenate([y, gbuffer.position[pix]])
        eps = 1e-4 * max(float(np.ptp(pts, axis=0).max()), 1e-30)
    if exact:
        mat_y = rsm.material.take(tex)
        table_y = principled.LayerTable(mat_y)      # each texel is seen from every receiver
        comp = np.asarray(rsm.components, float)
    tchunk = max(1, min(tex.size, chunk_pairs // 64))
    pchunk = max(1, chunk_pairs // tchunk)
    for p0 in range(0, pix.size, pchunk):
        if should_stop is not None and should_stop():
            raise Cancelled()
        sel = pix[p0:p0 + pchunk]
        x = gbuffer.position[sel][:, None, :]
        n = normalize(gbuffer.normal[sel])[:, None, :]
        v = normalize(gbuffer.view[sel])[:, None, :]
        ax = gbuffer.alpha[sel][:, None]
        mat_x = gbuffer.material.take(sel) if exact else None
        acc_d = np.zeros((sel.size, 3))
        acc_g = np.zeros((sel.size, 3))
        for t0 in range(0, tex.size, tchunk):
            s = slice(t0, t0 + tchunk)
            ell = y[None, s] - x                                 # x → texel
            d2 = dot(ell, ell)
            w = ell / np.sqrt(np.maximum(d2, 1e-300))[..., None]
            cos_y = np.maximum(dot(ny[None, s], -w), 0.0)
            g = (cos_y * np.maximum(dot(n, w), 0.0) / np.maximum(d2, max(r2min, 1e-300)))
            if occluders is not None:
                g = g * _visible(occluders, x, n, y[s], ny[s], g > 0, eps)
            if exact:
                # the texel's BSDF with Cycles' wi = towards the receiver (texels × pixels)
                wt = -np.swapaxes(w, 0, 1)
                rows = np.arange(t0, min(t0 + tchunk, tex.size))
                fd_y, fg_y = principled.brdf(mat_y.take(rows), ny[s][:, None], wt, ly[s][:, None],
                                             table=(table_y, rows))
                emit = phi[None, s] * np.swapaxes(comp[0] * fd_y + comp[1] * fg_y, 0, 1)
                weight = emit * g[..., None]
                fd_x, fg_x = principled.brdf(mat_x, n, v, w)
                acc_d += (weight * fd_x).sum(1)
                acc_g += (weight * fg_x).sum(1)
                continue
            f_y = brdf.specular_brdf(ny[None, s], ly[None, s], -w, a_y[None, s], ndf)
            emit = phi[None, s] * (rho_d[None, s] / np.pi + rho_s[None, s] * f_y[..., None])
            weight = emit * g[..., None]
            acc_d += weight.sum(1) / np.pi
            f_x = brdf.specular_brdf(n, v, w, ax, ndf)
            acc_g += (weight * f_x[..., None]).sum(1)
        out_d[sel] = rec_d * (acc_d if exact else gbuffer.albedo[sel] * acc_d)
        out_g[sel] = rec_g * (acc_g if exact else gbuffer.specular[sel] * acc_g)
    return Indirect(out_d, out_g)


def _visible(occluders, x, n, y, ny, carries, eps):
    """V (P, T) ∈ {0, 1} of the pairs that carry light (the others stay 1: they add nothing)."""
    vis = np.ones(carries.shape)
    pi, ti = np.nonzero(carries)
    if pi.size:
        a = x[pi, 0] + eps * n[pi, 0]
        b = y[ti] + eps * ny[ti]
        vis[pi, ti] = ~occluders.blocked(a, b, eps)
    return vis


# --- quadrature on the sphere -----------------------------------------------------------------------
def sphere_quadrature(axis, width=None, n_theta=256, n_phi=256, splits=()):
    """Directions and weights of a Gauss–Legendre × trapezoid rule on S² in a frame about ``axis``.

    With ``width`` (an angular scale such as ``1/√η``) the polar range is split at
    ``θ_c = min(π, 12·width)`` so sharp lobes about ``axis`` are resolved; ``splits`` adds polar
    break points (e.g. π/2 for an integrand with a horizon about ``axis``). Every piece gets
    ``n_theta`` nodes. Returns ``(omega (M, 3), weight (M,))``, float64; weights sum to 4π.
    """
    axis = normalize(np.asarray(axis, dtype=np.float64))
    t = np.cross(axis, [1.0, 0.0, 0.0] if abs(axis[0]) < 0.9 else [0.0, 1.0, 0.0])
    t = t / np.linalg.norm(t)
    b = np.cross(axis, t)
    xg, wg = np.polynomial.legendre.leggauss(n_theta)
    cuts = sorted({0.0, np.pi, *[float(c) for c in splits if 0.0 < c < np.pi]}
                  | ({12.0 * width} if width is not None and 12.0 * width < np.pi else set()))
    pieces = list(zip(cuts[:-1], cuts[1:]))
    thetas, wts = [], []
    for lo, hi in pieces:
        th = 0.5 * (hi - lo) * xg + 0.5 * (hi + lo)
        thetas.append(th)
        wts.append(0.5 * (hi - lo) * wg * np.sin(th))
    th = np.concatenate(thetas)
    wt = np.concatenate(wts)
    ph = (np.arange(n_phi) + 0.5) * (2.0 * np.pi / n_phi)
    st, ct = np.sin(th)[:, None], np.cos(th)[:, None]
    omega = (st * np.cos(ph)[None, :])[..., None] * t + (st * np.sin(ph)[None, :])[..., None] * b \
        + ct[..., None] * axis
    weight = wt[:, None] * np.full(n_phi, 2.0 * np.pi / n_phi)[None, :]
    return omega.reshape(-1, 3), weight.reshape(-1)


def integrate(func, axis, width=None, n_theta=256, n_phi=256, splits=()):
    """``∫_{S²} func(ω) dω`` with :func:`sphere_quadrature` about ``axis``."""
    omega, weight = sphere_quadrature(axis, width, n_theta, n_phi, splits)
    return float(np.sum(func(omega) * weight))


# --- the peer: a few clamped VPLs (RSM + VPL, Dachsbacher & Stamminger 2005) -----------------------
def representative_vpls(rsm: RSM, count) -> RSM:
    """``count`` VPLs standing for the whole RSM, at the VSGLs' cluster budget (equal count).

    The RSM is split into power-balanced rectangles (:func:`vsgl.importance_rectangles` on the
    total reflected power); each rectangle is represented by its most powerful texel, which carries
    the rectangle's whole incident flux — the classic importance-sampled VPL set. Evaluate it with
    :func:`vpl_brute_force` and a ``min_distance`` clamp (the peer's usual 1/d² bound).
    """
    from .vsgl import importance_rectangles
    weight = np.where(rsm.valid, ((rsm.albedo + rsm.specular) * rsm.flux).sum(-1), 0.0)
    h, w = rsm.shape
    keep = np.zeros(rsm.n_texels, bool)
    flux = np.zeros_like(rsm.flux)
    for y0, y1, x0, x1 in importance_rectangles(rsm.shape, weight, count):
        idx = (np.arange(y0, y1)[:, None] * w + np.arange(x0, x1)[None, :]).reshape(-1)
        if weight[idx].sum() <= 0:
            continue
        k = idx[np.argmax(weight[idx])]
        keep[k] = True
        flux[k] = np.where(rsm.valid[idx, None], rsm.flux[idx], 0.0).sum(0)
    return RSM(rsm.position, rsm.normal, rsm.albedo, rsm.specular, rsm.alpha, flux, rsm.to_light,
               rsm.shape, keep, rsm.ndf, rsm.material, rsm.components, rsm.receivers)
