"""Visibility cluster → receiver visibility from cube distance maps, one point lookup each.

The design (visibility.md §2–§3, its option 1 with cube maps in place of paraboloids so that
large triangles need no tessellation, and imperfect-shadow-map style viewpoints, §1.1):

* **Viewpoints.** A VSGL's shadows are not seen from its own centre: its cluster is split
  further (Shadow Points, frame/run.cluster_counts: the same k-d splits carried on,
  core/vsgl.importance_partitions), and each of these *visibility clusters* is a viewpoint. A
  cluster metres wide seen from one point leaks where that point sees past a wall's edge and
  over-shadows where its view is blocked but most of the cluster sees the receiver (measured on
  Veach Ajar and Sponza, docs/visibility.md); its parts see what it sees.
* **Centres.** Each map is seen from ``c = μ + (δ + ε + 0.1σ)·n̄`` (a shared map from its
  most powerful member's): the cluster mean lifted
  along the cluster's mean surface normal n̄ by ``δ = max_texels (y − μ)·n̄`` (:func:`vsgl.generate`),
  so a convex cluster's mean, which lies inside the object, sits above its surface (a buried
  centre would shadow everything), and 0.1σ more for the mesh between the texels. With more
  clusters than ``max_maps`` they share maps: power-weighted k-means on the centres.
* **Maps.** Six R×R faces per centre hold the depth of the nearest surface along the face's axis
  (gpu/visibility.py rasterizes them in one instanced draw into an atlas). A fragment behind the
  centre's tangent plane, ``(p − c)·n̄ ≤ 0``, on a surface facing along n̄ (``|n_p·n̄| > ½``) is the
  emitter's own surface (or one parallel to it behind it) and is not drawn: it can only block
  light sent behind the emitter, and drawn it would shadow the emitter's neighbourhood. The
  surface normal, not the emission axis: a glossy VSGL's axis is its tilted mirror direction,
  whose plane would keep half of its own floor.
* **Behind the cluster.** A receiver more than :data:`BEHIND_SPREADS` of the cluster's own
  thickness ``s = √(n̄ᵀΣn̄)`` behind its mean plane, ``(x − μ)·n̄ < −κs``, has V = 0: a flat
  surface sends nothing behind itself, and there the map cannot tell — its culled own surface
  (above) is also the other face of a wall the receiver stands behind (a sunlit wall's
  clusters lit the closed room inside it: docs/visibility.md). A folded cluster, whose texels
  face both ways, keeps its light within κs; the visibility levels are cut at folds
  (core/vsgl.importance_partitions), so few are. A shared map is seen from its medoid and
  culls the medoid's own surface, so behind the medoid's plane it cannot tell either: there
  V = 0 for every cluster sharing it (Veach Ajar's glossy floor was lit through the wall by
  clusters whose map's medoid lay on that wall's far face: per-pixel bias +17 % → +1.5 %).
* **Lookup** (:func:`pair_visibility`). V ∈ {0, 1}: whether the map's texel along the direction
  from c to the receiver x holds a surface nearer than x. The penumbra of a VSGL is made by its
  visibility clusters together (the ratio, :func:`visibility_ratio`), not by a filter: a PCSS
  kernel as wide as a metre-wide cluster's spread sent its taps through Veach Ajar's door to
  room A's floor (shadowed/unshadowed 0.172 against the ray-cast 0.093), and even taps two
  texels wide kept 30 % too much of that light (docs/visibility.md).
* **Comparison.** The tap compares the stored depth of its texel with the receiver's tangent
  plane along the *texel's centre* ray (receiver-plane depth, Isidoro 2006): exact for a planar
  receiver whatever the texel size or the slope, so no slope bias is needed; a small relative
  margin (:data:`DEPTH_MARGIN`) absorbs float32 rounding. Where the texel's surface lies beyond
  the receiver's plane along that ray, the texel does not show the receiver's own surface (the
  texel's ray passed the plane where the receiver's surface had ended) and the tap compares
  with the receiver's own depth less a texel's width (a curved receiver's own surface may fill
  its texel), as a plain shadow map: a table top against a wall seen past the wall's edge was
  lit through it (the texel's ray met the table's plane just before the wall, so the plane's
  depth alone said nothing blocked).

Everything here is the float64 reference of ``gpu/shaders/visibility.glsl``: same texels, same
comparisons.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .lobes import reflection_asg
from .planar import axial_deviation
from .numerics import dot, finite_or_zero, normalize
from .sg import (lambert_cluster_emission, lambert_emission_constants, lambert_emission_ratio, sg_integral,
                 sg_product)
from .shading import incident_sg
from .vsgl import DIFFUSE

#: stored distance of a texel that sees no surface
FAR = 1e30
#: a tap blocks where stored < plane depth · (1 − margin) − ε
DEPTH_MARGIN = 2e-3
#: surfaces at least this aligned with n̄ behind the centre's plane are the emitter's own
SELF_COS = 0.5
#: κ: a receiver this many of a cluster's thicknesses behind its mean plane has V = 0
#: (:func:`behind_planes`; 0, 1, 2 and 3 measured alike on the standard shots)
BEHIND_SPREADS = 2.0
#: the centre's lift beyond the highest texel, in cluster σ (:func:`centres`)
LIFT_SIGMAS = 0.1
#: |cube-face axis|, U, V of face f = 2·axis + (0: +, 1: −)
_U = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0]])
_V = np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])


@dataclass
class Maps:
    """Cube distance maps: ``centre`` (M, 3) relative to ``origin`` (that of the VSGLs they
    were built from), ``axis`` (M, 3) the emitter's mean surface normal n̄ (the self-surface
    rule), ``resolution`` R per face side, ``eps`` the lift's and the comparisons' margin,
    ``atlas`` the :func:`atlas_layout` array of axial depths once rasterized (row 0 at the bottom);
    per cluster its map ``index`` (K,) and its ``behind`` plane (K, 4) ``(n̄, d)``: V = 0 where
    ``x·n̄ < d`` (:func:`behind_planes`, x relative to ``origin``), and per shared map its
    medoid's, ``map_behind`` (M, 4; None where every cluster has a map of its own, whose plane
    is then its ``behind``); ``warnings``:
    why there are fewer maps than asked for (the atlas holds no more, :func:`build_maps`)."""
    centre: np.ndarray
    axis: np.ndarray
    index: np.ndarray
    resolution: int
    eps: float
    origin: np.ndarray = field(default_factory=lambda: np.zeros(3))
    behind: np.ndarray | None = None
    map_behind: np.ndarray | None = None
    atlas: np.ndarray | None = None
    warnings: tuple = ()

    @property
    def count(self):
        return int(self.centre.shape[0])

    @property
    def shape(self):
        """(height, width) of the atlas in texels."""
        per_row, rows = atlas_layout(self.count, self.resolution)
        return rows * self.resolution, per_row * 6 * self.resolution

    def tile_origins(self):
        """(M, 2) atlas (column, row) of each map's first face (:func:`atlas_layout`)."""
        per_row, _ = atlas_layout(self.count, self.resolution)
        m = np.arange(self.count)
        return np.stack([(m % per_row) * 6 * self.resolution, (m // per_row) * self.resolution], -1)


def atlas_layout(count, resolution, max_side=16384):
    """(maps per row, rows) of the atlas: map m's six faces side by side in one row of tiles at
    ``((m mod per_row)·6R, (m div per_row)·R)`` — the lookup adds ``face·R`` to a per-map origin,
    no division per tap."""
    r = int(resolution)
    per_row = max(1, min(max(int(count), 1), max_side // (6 * r)))
    rows = -(-max(int(count), 1) // per_row)
    if rows * r > max_side:
        raise ValueError(f"{count} maps of {r}² exceed a {max_side}² atlas")
    return per_row, rows


def atlas_capacity(resolution, max_side=16384):
    """The most maps of side ``resolution`` that :func:`atlas_layout` fits in its atlas."""
    r = int(resolution)
    return max(1, max_side // (6 * r)) * (max_side // r)


def centres(vsgls, eps):
    """Lifted centres ``c = μ + (δ + ε + γσ)n̄`` of every VSGL (module docstring): δ clears the
    cluster's highest texel, γσ (:data:`LIFT_SIGMAS`) the mesh between texels — a faceted convex
    cluster pokes above its highest RSM sample, and with only ε the facets at the centre blocked
    it (measured on the demo sphere: 4ε instead of ε changed the image by 9 %)."""
    lift = np.zeros(len(vsgls)) if vsgls.lift is None else np.maximum(vsgls.lift, 0.0)
    sigma = np.sqrt(np.maximum(vsgls.variance, 0.0))
    return vsgls.mean + (lift + eps + LIFT_SIGMAS * sigma)[:, None] * surface_normals(vsgls)


def behind_planes(vsgls, eps):
    """Per cluster ``(n̄, d)`` (K, 4): its receivers with ``x·n̄ < d = μ·n̄ − κs − ε`` are behind
    it (module docstring; κ = :data:`BEHIND_SPREADS`, s = √(n̄ᵀΣn̄) its thickness along n̄,
    core/planar.axial_deviation, 0 without a covariance)."""
    n = surface_normals(vsgls)
    s = np.zeros(len(vsgls)) if vsgls.covariance is None else axial_deviation(vsgls.covariance, n)
    return np.concatenate([n, (dot(vsgls.mean, n) - BEHIND_SPREADS * s - eps)[:, None]], -1)


def planes_about(planes, shift):
    """Planes ``(n̄, d)`` (…, 4) of points x (``x·n̄ ≥ d`` in front) re-expressed for the same
    points given as ``x + shift`` (about an origin moved by −``shift``): ``d + n̄·shift``."""
    out = np.array(planes, np.float64)
    out[..., 3] += out[..., :3] @ np.asarray(shift, np.float64)
    return out


def surface_normals(vsgls):
    """Each VSGL's mean surface normal n̄ (its axis where the set has none)."""
    return vsgls.axis if vsgls.normal is None else normalize(vsgls.normal, fallback=(0.0, 0.0, 1.0))


def build_maps(vsgls, resolution=32, max_maps=32, eps=None, iterations=8):
    """The maps' centres and each VSGL's map (module docstring): one map per VSGL up to
    ``max_maps``, else a power-weighted k-means of the centres (deterministic: seeded with the
    most powerful VSGLs, ``iterations`` Lloyd steps), each map seen from its most powerful
    member's centre. ``eps`` defaults to 10⁻⁴ of the VSGLs'
    extent (relative, so a scene's images do not depend on its units).

    ``max_maps`` beyond what the atlas holds at ``resolution`` (:func:`atlas_capacity`) is cut to
    that many, the same rule as any smaller ``max_maps`` (more VSGLs share each map), and the
    returned maps' ``warnings`` say so."""
    k = len(vsgls)
    warnings = ()
    fit = atlas_capacity(resolution)
    if min(k, max_maps) > fit:
        warnings = (f"{max_maps} indirect shadow maps of {int(resolution)}² do not fit one atlas: "
                    f"{fit} maps, shared by more VSGLs (lower Shadow Map Size for more maps)",)
        max_maps = fit
    if eps is None:
        ext = float(np.ptp(vsgls.mean, axis=0).max()) if k else 0.0
        eps = max(1e-4 * ext, 1e-30)
    c = centres(vsgls, eps)
    behind = behind_planes(vsgls, eps)
    if k <= max_maps:
        return Maps(c, surface_normals(vsgls).copy(), np.arange(k), int(resolution), float(eps),
                    np.asarray(vsgls.origin, float), behind, warnings=warnings)
    w = np.maximum(vsgls.power.sum(-1), 0.0) + 1e-300
    # seeds: the most powerful, ranked at 5 significant digits (then by index), so rounding noise
    # (another unit scale, another backend) cannot swap near-equal VSGLs and move every map
    rank = np.round(w / w.max(), 5)
    seeds = np.argsort(-rank, kind="stable")[:max_maps]
    mc = c[seeds].copy()
    for _ in range(iterations):
        label = np.argmin(((c[:, None, :] - mc[None]) ** 2).sum(-1), 1)
        ws = np.bincount(label, weights=w, minlength=max_maps)
        for i in range(3):
            s = np.bincount(label, weights=w * c[:, i], minlength=max_maps)
            mc[:, i] = np.where(ws > 0, s / np.where(ws > 0, ws, 1.0), mc[:, i])
    label = np.argmin(((c[:, None, :] - mc[None]) ** 2).sum(-1), 1)
    # each map is seen from its most powerful member's own lifted centre (a medoid): the mean of
    # centres on different faces of an object lies inside it, and such maps shadowed everything
    # (measured on `occluded`: shadowed/unshadowed energy 0.822 with means, 0.864 with the
    # ray-cast brute force and with one map per VSGL)
    order = np.lexsort((np.arange(k), -rank, label))
    first = order[np.r_[True, label[order][1:] != label[order][:-1]]]
    med = np.full(max_maps, -1)
    med[label[first]] = first
    used = np.flatnonzero(med >= 0)
    remap = np.full(max_maps, -1)
    remap[used] = np.arange(used.size)
    label = remap[label]
    centre = c[med[used]]
    ax = surface_normals(vsgls)[med[used]]
    return Maps(centre, ax, label, int(resolution), float(eps), np.asarray(vsgls.origin, float),
                behind, behind[med[used]], warnings=warnings)


def _face(w):
    """Cube face and its axis of directions ``w`` (…, 3), unit or not."""
    a = np.abs(w)
    axis = np.argmax(a, -1)          # ties: x before y before z (GLSL does the same)
    neg = np.take_along_axis(w, axis[..., None], -1)[..., 0] < 0
    return 2 * axis + neg, axis, np.where(neg, -1.0, 1.0)


def _tap(maps, org, rel, num, n):
    """One lookup of the map whose first face starts at atlas (column, row) ``org``
    (:meth:`Maps.tile_origins`) along the direction to the receiver at ``rel`` from the centre
    (``num = rel·n``): whether it is blocked.

    The atlas holds depths along each face's axis, and a texel's ray ``c + t·(D + u_c U + v_c V)``
    has axial depth t, so the receiver plane's depth at the texel centre is ``num / (ray·n)``
    with no normalisation anywhere; it is capped at twice the receiver's own axial depth (a
    texel ray that misses the plane, or meets it far behind the receiver at grazing angles,
    compares with that). A ray that meets the plane before the receiver keeps that depth: a
    receiver seen at a grazing angle has its own plane nearer along a texel's ray than the
    receiver itself (a floor 6 m from a wall's foot lost 25 % of its glossy light to a floor
    clamped to ½). A stored surface beyond the plane's depth is not the receiver's: then the
    receiver's own depth r_f decides, less a texel's width ``2r_f/R`` (module docstring)."""
    r = maps.resolution
    face, axis, sign = _face(rel)
    major = np.take_along_axis(np.abs(rel), axis[..., None], -1)[..., 0]
    uu, vv = _U[axis], _V[axis]
    i = np.clip(np.floor((dot(rel, uu) / major * 0.5 + 0.5) * r), 0, r - 1)
    j = np.clip(np.floor((dot(rel, vv) / major * 0.5 + 0.5) * r), 0, r - 1)
    d = np.zeros(rel.shape)
    np.put_along_axis(d, axis[..., None], sign[..., None], -1)
    ray = d + ((i + 0.5) / r * 2.0 - 1.0)[..., None] * uu + ((j + 0.5) / r * 2.0 - 1.0)[..., None] * vv
    stored = maps.atlas[org[..., 1] + j.astype(np.int64), org[..., 0] + face * r + i.astype(np.int64)]
    stored = stored.astype(np.float64)
    r_f = dot(rel, d)
    den = dot(ray, n)
    plane = np.where(den < -1e-6, num / np.where(den < -1e-6, den, -1.0), 2.0 * r_f)
    plane = np.minimum(plane, 2.0 * r_f)
    beyond = stored > plane * (1.0 + DEPTH_MARGIN) + maps.eps
    # beyond the plane the receiver's own surface, curved, may still fill the texel: a texel's
    # width nearer than the receiver is its own (Sponza's columns, 3 % darker without it)
    limit = np.where(beyond, r_f * (1.0 - DEPTH_MARGIN - 2.0 / r), plane * (1.0 - DEPTH_MARGIN))
    return stored < limit - maps.eps


def pair_visibility(maps, vsgl_idx, x, n):
    """V ∈ [0, 1] of VSGLs ``vsgl_idx`` (K,) at receivers ``x`` (relative to ``maps.origin``) with
    unit normals ``n`` (C, 3) — (C, K), float64."""
    return pairwise_visibility(maps, np.asarray(vsgl_idx)[None, :], x[:, None, :], n[:, None, :])


def pairwise_visibility(maps, vsgl_idx, x, n):
    """V ∈ {0, 1} of cluster ``vsgl_idx[…]`` at receiver ``x[…]``, ``n[…]`` (broadcast together; x
    relative to ``maps.origin``): 0 behind the cluster or its map's medoid (:attr:`Maps.behind`,
    :attr:`Maps.map_behind`), else its map's texel along the direction from the map's centre to
    the receiver (module docstring)."""
    m = maps.index[vsgl_idx]
    rel = x - maps.centre[m]
    org = np.broadcast_to(maps.tile_origins()[m], rel.shape[:-1] + (2,))
    vis = ~_tap(maps, org, rel, dot(rel, n), n)
    for planes, at in ((maps.behind, vsgl_idx), (maps.map_behind, m)):
        if planes is not None:
            vis &= dot(x, planes[at][..., :3]) >= planes[at][..., 3]
    return vis.astype(np.float64)


# --- the visibility ratio (Heitz et al. 2018; visibility.md §3.1 step 4–5) ------------------------
def ratio_weights(x, n, v, alpha, vsgls, floor):
    """Per pair (C, K) how much visibility cluster k lights receiver x, diffuse and glossy, up to
    per-pixel factors (they cancel in the ratio): the diffuse term as the ``pg2015`` shading's
    (core/shading._chunk_kernel: Eq. 3 with the cluster's clamped-cosine emission) and, for the
    glossy term, the SG product of the reflection lobe as an isotropic SG (sharpness
    ``2√(λ_xλ_y)`` about its axis) with the SG light (supplement Eq. 1) times the receiver's
    cosine at the product's axis — the ``sg`` receiver without its BRDF factor, cheap, and only
    used to weight visibilities (without the cosine a cluster at grazing, on the receiver's own
    floor, outweighed the ones it reflects: Sponza's glossy shadowed/unshadowed 0.457 against the
    ray-cast 0.670, with it 0.614). Both × luminance of J
    (mean of RGB), × 1/σ². Whatever the receiver model: over the visibility clusters the planar
    model's near-field terms (a flat cluster's rectangle beside the receiver) moved the standard
    shots' shadowed/unshadowed energy by at most 0.6 % and took 55 % of the ratio kernel's time
    (docs/visibility.md)."""
    axis_s = -vsgls.axis
    eta = vsgls.sharpness
    omega, var_t, eta_v, xi, kappa, log_a = incident_sg(x, n, vsgls.mean, vsgls.variance, floor, axis_s, eta)
    diffuse = (vsgls.component == DIFFUSE)[None]
    cos_e = dot(omega, axis_s[None])
    cos_n = np.maximum(dot(n[:, None], omega), 0.0)
    wd = np.where(diffuse, sg_integral(eta_v) * lambert_cluster_emission(cos_e, eta[None]) * cos_n,
                  np.exp(log_a) * sg_integral(kappa) * np.maximum(dot(n[:, None], xi), 0.0))
    wd = finite_or_zero(wd / (np.pi * var_t))
    ratio = lambert_emission_ratio(cos_e, [c[None] for c in lambert_emission_constants(eta)])
    with np.errstate(divide="ignore"):
        log_a = log_a + np.where(diffuse, np.log(np.maximum(ratio, 1e-30)), 0.0)
    (_, _, rz), (lx, ly) = reflection_asg(n, v, alpha)
    xi2, k2, la2 = sg_product(rz[:, None], (2.0 * np.sqrt(lx * ly))[:, None], xi, kappa)
    wg = np.exp(log_a + la2) * sg_integral(k2) * np.maximum(dot(n[:, None], xi2), 0.0) * (dot(n, v) > 0)[:, None]
    lum = vsgls.intensity.mean(-1)[None]
    return finite_or_zero(wd * lum), finite_or_zero(wg * lum / var_t)


def block_representatives(valid, width, height, factor):
    """The pixel each ``factor × factor`` block evaluates visibility at: its first covered pixel
    in row-major order within the block (rows bottom-to-top), −1 for an empty block.
    Returns ``(rep (bh·bw,), bw, bh)``."""
    f = int(factor)
    bw, bh = -(-width // f), -(-height // f)
    rep = np.full(bw * bh, -1, np.int64)
    ok = np.asarray(valid, bool).reshape(height, width)
    for dy in reversed(range(f)):           # the last write wins: (0, 0) comes last
        for dx in reversed(range(f)):
            ys, xs = np.arange(dy, height, f), np.arange(dx, width, f)
            if ys.size == 0 or xs.size == 0:
                continue
            sub = ok[np.ix_(ys, xs)]
            idx = (ys[:, None] * width + xs[None, :])
            blocks = (ys[:, None] // f) * bw + xs[None, :] // f
            rep[blocks[sub]] = idx[sub]
    return rep, bw, bh


def visibility_ratio(gbuffer, vsgls, maps, floor, pixels):
    """``R = Σ_k V_k w_k / Σ_k w_k`` per component over the visibility clusters k
    (:func:`ratio_weights`) at G-buffer ``pixels`` — (len(pixels), 2), 1 where nothing lights the
    pixel."""
    out = np.ones((len(pixels), 2))
    if len(vsgls) == 0:
        return out
    chunk = max(1, 32768 // len(vsgls))
    for a in range(0, len(pixels), chunk):
        sel = pixels[a:a + chunk]
        x = gbuffer.position[sel] - vsgls.origin
        n = normalize(gbuffer.normal[sel])
        v = normalize(gbuffer.view[sel])
        al = np.clip(gbuffer.alpha[sel], 2.0 ** -31, 1.0)
        wd, wg = ratio_weights(x, n, v, al, vsgls, floor)
        pi, ki = np.nonzero((wd > 0) | (wg > 0))       # only pairs that carry light
        vis = np.zeros(wd.shape)
        if pi.size:
            vis[pi, ki] = pairwise_visibility(maps, ki, gbuffer.position[sel[pi]] - maps.origin, n[pi])
        for c, wc in enumerate((wd, wg)):
            tot = wc.sum(1)
            out[a:a + len(sel), c] = np.where(tot > 0, (wc * vis).sum(1) / np.where(tot > 0, tot, 1.0), 1.0)
    return np.clip(out, 0.0, 1.0)


def upsample_ratio(ratio, rep, bw, bh, factor, position, normal, valid, width, height):
    """Full-resolution R from the blocks' (joint bilateral, Kopf et al. 2007): each pixel takes
    the 3 × 3 blocks around its own, weighted by a spatial Gaussian of the pixel distance to each
    block's representative (std = factor), ``max(0, n·n_q)⁸`` and how far the representative
    lies off the pixel's tangent plane (``exp(−(s/0.1)²)``, s the sine of its elevation); a pixel
    no block matches keeps its own block's value; ``factor`` 1 takes each pixel's own.
    ``ratio`` (bh·bw, 2). Returns (w·h, 2)."""
    f = int(factor)
    out = np.ones((width * height, 2))
    pix = np.flatnonzero(valid)
    if pix.size == 0:
        return out
    if f == 1:                  # every pixel its own block: nothing to upsample
        ok = rep >= 0
        out[rep[ok]] = ratio[ok]
        return out
    px, py = pix % width, pix // width
    bx, by = px // f, py // f
    own = by * bw + bx
    acc = np.zeros((pix.size, 2))
    wsum = np.zeros(pix.size)
    p = position[pix]
    nn = normalize(normal[pix])
    for oy in (-1, 0, 1):
        for ox in (-1, 0, 1):
            qx, qy = bx + ox, by + oy
            inside = (qx >= 0) & (qx < bw) & (qy >= 0) & (qy < bh)
            q = np.where(inside, qy * bw + qx, 0)
            r = np.where(inside, rep[q], -1)
            ok = r >= 0
            rr = np.maximum(r, 0)
            dpx = (rr % width - px) ** 2 + (rr // width - py) ** 2
            dp = position[rr] - p
            dist = np.sqrt(dot(dp, dp))
            s = np.abs(dot(dp, nn)) / np.maximum(dist, 1e-30)
            wq = np.exp(-dpx / (2.0 * f * f)) * np.maximum(dot(nn, normalize(normal[rr])), 0.0) ** 8 \
                * np.exp(-(s / 0.1) ** 2)
            wq = np.where(ok, wq, 0.0)
            acc += wq[:, None] * ratio[q]
            wsum += wq
    mine = np.where(rep[own][:, None] >= 0, ratio[own], 1.0)
    out[pix] = np.where((wsum > 1e-6)[:, None], acc / np.maximum(wsum, 1e-30)[:, None], mine)
    return out


def frame_ratio(gbuffer, vsgls, maps, floor, width, height, factor):
    """The full-resolution visibility ratio (w·h, 2) of a camera G-buffer over visibility clusters
    ``vsgls``: per block of ``factor²`` pixels at its representative
    (:func:`block_representatives`, :func:`visibility_ratio`), then :func:`upsample_ratio`. The
    product's composition is ``L = R_d·L_diffuse + R_g·L_glossy`` over the unshadowed terms
    (Heitz et al. 2018)."""
    rep, bw, bh = block_representatives(gbuffer.valid, width, height, factor)
    ratio = np.ones((rep.size, 2))
    ratio[rep >= 0] = visibility_ratio(gbuffer, vsgls, maps, floor, rep[rep >= 0])
    return upsample_ratio(ratio, rep, bw, bh, factor, gbuffer.position, gbuffer.normal, gbuffer.valid,
                          width, height)


#: scenes of more triangles are not tested by :func:`occlusion_possible` (taken as occluding)
OCCLUSION_TEST_TRIANGLES = 20000


def occlusion_possible(triangles, max_triangles=OCCLUSION_TEST_TRIANGLES, max_work=3e7, chunk=1 << 22):
    """False only where no triangle can block any light path between two surface points: every
    vertex lies on or in front of every triangle's plane (front: its geometric normal), so all
    geometry lies on the boundary of the convex polytope those half-spaces bound — the inside of a
    convex room. A segment between two points of it can only touch a supporting plane along its
    whole length, and a pair on one plane exchanges no light (cos = 0); a pair with a point
    behind the other's plane exchanges none either (exact, visibility skipped at no error).
    A strided sample of planes and corners rejects most scenes at once; then coplanar triangles
    share one plane and shared corners one vertex. Scenes of more than ``max_triangles``, or whose
    distinct planes × vertices exceed ``max_work``, are not tested (True): at most about 0.2 s."""
    tri = np.asarray(triangles, np.float64).reshape(-1, 3, 3)
    if len(tri) == 0:
        return False
    if len(tri) > max_triangles:
        return True
    nrm = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    length = np.linalg.norm(nrm, axis=-1)
    ok = length > 0
    nrm, tri = nrm[ok] / length[ok, None], tri[ok]
    if len(tri) == 0:
        return False
    corners = tri.reshape(-1, 3)
    extent = max(float(np.ptp(corners, axis=0).max()), 1e-30)
    # a quick rejection on a strided sample of planes and corners: most scenes stop here
    sp = slice(None, None, max(1, len(tri) // 256))
    sv = corners[::max(1, len(corners) // 4096)]
    if (sv @ nrm[sp].T - np.einsum("ij,ij->i", nrm[sp], tri[sp, 0])[None] < -1e-5 * extent).any():
        return True
    verts = np.unique(corners, axis=0)
    offset = np.einsum("ij,ij->i", nrm, tri[:, 0])
    planes = np.unique(np.round(np.concatenate([nrm, offset[:, None] / extent], 1), 6), axis=0)
    if len(planes) * len(verts) > max_work:
        return True
    tol = 1e-5
    step = max(1, chunk // max(len(verts), 1))
    for a in range(0, len(planes), step):
        pl = planes[a:a + step]
        if (verts @ pl[:, :3].T - extent * pl[None, :, 3] < -tol * extent).any():
            return True
    return False


#: scenes with more triangles than this cast indirect shadows from a proxy (:func:`caster_proxy`)
PROXY_TRIANGLES = 20000
#: the proxy's cell, in the VSGLs' median σ
PROXY_SIGMAS = 0.25


def caster_proxy(triangles, cell):
    """A vertex-clustering simplification (Rossignac & Borrel 1993) of the casters for the
    visibility maps: the corners in each cell of a grid of side ``cell`` merge into their mean,
    triangles whose corners share a cell are dropped, duplicates merged. A vertex moves by at most
    a cell's diagonal, a surface whose cells hold only its own vertices (a floor, a wall, a curved
    surface, inwards) stays on itself — so the emitters' centres, lifted only a little above
    their surfaces, still clear them — and a surface thinner than a cell stays a sheet (its large
    triangles keep their extent), so walls still block. Returns ``(triangles (M, 3, 3), flat
    normals (M, 3))``."""
    tri = np.asarray(triangles, np.float64).reshape(-1, 3, 3)
    if len(tri) == 0 or not cell > 0:
        return tri, np.zeros((len(tri), 3))
    verts, faces = mesh_proxy(tri.reshape(-1, 3), np.arange(3 * len(tri)).reshape(-1, 3), cell)
    out = verts[faces]
    nrm = np.cross(out[:, 1] - out[:, 0], out[:, 2] - out[:, 0])
    return out, nrm / np.maximum(np.linalg.norm(nrm, axis=-1, keepdims=True), 1e-300)


#: triangles :func:`mesh_proxy` maps to cells at a time
PROXY_CHUNK = 1 << 18


def _cell_keys(v, lo, cell, span):
    """One int64 per vertex: its grid cell, row-major over ``span`` cells a side."""
    key = np.zeros(len(v), np.int64)
    for a in range(3):
        key *= span[a]
        key += np.floor((v[:, a] - lo[a]) / cell).astype(np.int64)
    return key


def mesh_area(vertices, tris, samples=65536):
    """An indexed mesh's total area, from every k-th triangle (k = T / ``samples``, rounded up)
    scaled by T / their count: exact for meshes of at most ``samples`` triangles, a deterministic
    estimate for larger ones (the caster proxy's first cell, frame/casters.casters)."""
    tris = np.asarray(tris).reshape(-1, 3)
    if len(tris) == 0:
        return 0.0
    pick = tris[::max(1, -(-len(tris) // samples))]
    p = np.asarray(vertices)[pick].astype(np.float64)
    area = 0.5 * float(np.linalg.norm(np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]), axis=-1).sum())
    return area * len(tris) / len(pick)


def mesh_proxy(vertices, tris, cell):
    """:func:`caster_proxy` of an indexed mesh (vertices (V, 3), tris (T, 3)), in its own
    coordinates: ``(vertices (C, 3) float64, tris (M, 3))``, the cells' mean vertices and the
    triangles that span three cells, each set of three cells once, in first-seen order. A mesh
    is clustered once per cell size, whatever number of instances draws it (frame/casters.py). Vertices
    and triangles are mapped in chunks of :data:`PROXY_CHUNK`: memory stays O(V) int32 + the
    result (a 10 M-triangle mesh in one sort and inverse took 200 MB more)."""
    v = np.asarray(vertices)
    tris = np.asarray(tris).reshape(-1, 3)
    if len(tris) == 0 or not cell > 0:
        return v.astype(np.float64), tris
    lo, hi = v.min(0).astype(np.float64), v.max(0).astype(np.float64)
    span = np.floor((hi - lo) / cell).astype(np.int64) + 1
    chunks = range(0, len(v), PROXY_CHUNK)
    if float(np.prod(span.astype(np.float64))) < 2.0 ** 62:      # one integer per cell
        cells = np.unique(np.concatenate([np.unique(_cell_keys(v[s:s + PROXY_CHUNK], lo, cell, span))
                                          for s in chunks]))
        cid = np.empty(len(v), np.int32 if len(cells) < 2 ** 31 else np.int64)
        for s in chunks:
            cid[s:s + PROXY_CHUNK] = np.searchsorted(cells, _cell_keys(v[s:s + PROXY_CHUNK], lo, cell, span))
    else:
        _, cid = np.unique(np.floor((v - lo) / cell).astype(np.int64), axis=0, return_inverse=True)
        cid = cid.reshape(-1)
        cells = np.arange(int(cid.max()) + 1)
    count = np.zeros(len(cells))
    total = np.zeros((len(cells), 3))
    for s in chunks:
        c = cid[s:s + PROXY_CHUNK]
        count += np.bincount(c, minlength=len(cells))
        for i in range(3):
            total[:, i] += np.bincount(c, weights=v[s:s + PROXY_CHUNK, i].astype(np.float64), minlength=len(cells))
    mean = total / np.maximum(count, 1.0)[:, None]
    kept = [np.zeros((0, 3), np.int64)]
    for start in range(0, len(tris), PROXY_CHUNK):        # in chunks: memory stays O(chunk + result)
        flat = cid[tris[start:start + PROXY_CHUNK]]
        keep = (flat[:, 0] != flat[:, 1]) & (flat[:, 1] != flat[:, 2]) & (flat[:, 0] != flat[:, 2])
        kept.append(flat[keep].astype(np.int64))
    del cid
    flat = np.concatenate(kept)
    # one triangle per set of three cells, whatever its winding or corner order
    srt = np.sort(flat, 1)
    n = np.int64(len(cells))
    if float(n) ** 3 < 2.0 ** 62:
        _, first = np.unique((srt[:, 0] * n + srt[:, 1]) * n + srt[:, 2], return_index=True)
    else:
        _, first = np.unique(srt, axis=0, return_index=True)
    return mean, flat[np.sort(first)]
