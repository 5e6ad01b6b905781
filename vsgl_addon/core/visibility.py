"""VSGL → receiver visibility from cube distance maps, PCSS-filtered by the cluster's spread.

The design (visibility.md §2–§3, its option 1, with cube maps in place of paraboloids so that
large triangles need no tessellation):

* **Centres.** Each shadow map is seen from ``c = μ + (δ + ε)·ξ``: the VSGL mean lifted along its
  emission axis ξ by ``δ = max_texels (y − μ)·ξ`` (:func:`vsgl.generate`), so a convex cluster's
  mean, which lies inside the object, sits on its surface (a buried centre would shadow
  everything). With more VSGLs than ``max_maps`` they share maps: power-weighted k-means on the
  centres, each VSGL keeping its own σ and adding its distance to the shared centre to it.
* **Maps.** Six R×R faces per centre hold the radial distance to the nearest surface
  (gpu/visibility.py rasterizes them in one instanced draw into an atlas). A fragment behind the
  centre's tangent plane, ``(p − c)·ξ ≤ 0``, on a surface facing along ξ (``|n_p·ξ| > ½``) is the
  emitter's own surface (or one parallel to it behind it) and is not drawn: it can only block
  light sent behind the emitter, and drawn it would shadow the emitter's neighbourhood.
* **Lookup** (:func:`pair_visibility`). For receiver x at distance r from c: a blocker search over
  :data:`SEARCH_TAPS` directions within ``θ_s = min(4σ/r + 2Δθ, 0.45)`` of the direction to x, then,
  if any blocks, the PCSS kernel ``σ_sm = σ·(r − z̄_b)/(r·z̄_b)`` (visibility.md §2: a straight
  edge gives ``V = Φ(θ/σ_sm)``) with :data:`PCF_TAPS` equal-weight samples of a 2D Gaussian of
  that angular std. V is the share of unblocked taps.
* **Comparison.** A tap compares the stored distance of its texel with the receiver's tangent
  plane along the *texel's centre* direction (receiver-plane depth, Isidoro 2006): exact for a
  planar receiver whatever the texel size or the slope, so no slope bias is needed; a small
  relative margin (:data:`DEPTH_MARGIN`) absorbs float32 rounding.

Everything here is the float64 reference of ``gpu/shaders/visibility.glsl``: same taps, same
texels, same comparisons.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .numerics import dot, normalize, onb_duff

#: stored distance of a texel that sees no surface
FAR = 1e30
#: blocker-search and PCF taps (visibility.md §3.1 step 4)
SEARCH_TAPS = 8
PCF_TAPS = 12
#: the search radius's ceiling (rad) and its σ/r multiple
SEARCH_MAX = 0.45
SEARCH_SIGMAS = 4.0
#: a tap blocks where stored < plane depth · (1 − margin) − ε
DEPTH_MARGIN = 2e-3
#: surfaces at least this aligned with ξ behind the centre's plane are the emitter's own
SELF_COS = 0.5
#: |cube-face axis|, U, V of face f = 2·axis + (0: +, 1: −)
_U = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0]])
_V = np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])


def tap_pattern(n, offset=0.5):
    """``n`` equal-weight samples of the 2D standard normal: radii ``√(−2 ln(1 − u))`` at
    ``u = (i + offset)/n`` on a golden-angle spiral — a deterministic, well spread Gaussian
    quadrature (the same constants in GLSL)."""
    i = np.arange(n, dtype=np.float64)
    r = np.sqrt(-2.0 * np.log(1.0 - (i + offset) / n))
    phi = i * 2.399963229728653
    return np.stack([r * np.cos(phi), r * np.sin(phi)], -1)


def search_pattern(n):
    """The blocker search: the centre and ``n − 1`` directions on a unit disc's rim."""
    phi = np.arange(n - 1) * (2.0 * np.pi / max(n - 1, 1))
    return np.concatenate([[[0.0, 0.0]], np.stack([np.cos(phi), np.sin(phi)], -1)])


@dataclass
class Maps:
    """Cube distance maps: ``centre`` (M, 3) relative to ``origin`` (that of the VSGLs they
    were built from), ``axis`` (M, 3) the
    emitter's ξ (the self-surface rule), ``resolution`` R per face side, ``tiles_x`` faces per
    atlas row, ``atlas`` the (rows·R, tiles_x·R) float32 distances once rasterized (row 0 at the
    bottom); per VSGL its map ``index`` (K,) and the σ² it filters with, ``variance`` (K,)."""
    centre: np.ndarray
    axis: np.ndarray
    index: np.ndarray
    variance: np.ndarray
    resolution: int
    eps: float
    origin: np.ndarray = field(default_factory=lambda: np.zeros(3))
    atlas: np.ndarray | None = None

    @property
    def count(self):
        return int(self.centre.shape[0])

    @property
    def tiles_x(self):
        return atlas_layout(self.count, self.resolution)[0]

    @property
    def shape(self):
        """(height, width) of the atlas in texels."""
        tx, ty = atlas_layout(self.count, self.resolution)
        return ty * self.resolution, tx * self.resolution


def atlas_layout(count, resolution, max_side=16384):
    """(tiles per row, tile rows) of ``6·count`` faces of ``resolution²`` in one texture."""
    tiles = 6 * max(int(count), 1)
    tx = max(1, min(tiles, max_side // int(resolution)))
    ty = -(-tiles // tx)
    if ty * resolution > max_side:
        raise ValueError(f"{count} maps of {resolution}² exceed a {max_side}² atlas")
    return tx, ty


def centres(vsgls, eps):
    """Lifted centres ``c = μ + (δ + ε)ξ`` of every VSGL (module docstring)."""
    lift = np.zeros(len(vsgls)) if vsgls.lift is None else np.maximum(vsgls.lift, 0.0)
    return vsgls.mean + (lift + eps)[:, None] * vsgls.axis


def build_maps(vsgls, resolution=32, max_maps=64, eps=None, iterations=8):
    """The maps' centres and each VSGL's map (module docstring): one map per VSGL up to
    ``max_maps``, else a power-weighted k-means of the centres (deterministic: seeded with the
    most powerful VSGLs, ``iterations`` Lloyd steps). ``eps`` defaults to 10⁻⁴ of the VSGLs'
    extent (never below 10⁻⁶ m)."""
    k = len(vsgls)
    if eps is None:
        ext = float(np.ptp(vsgls.mean, axis=0).max()) if k else 0.0
        eps = max(1e-4 * ext, 1e-6)
    c = centres(vsgls, eps)
    var = np.asarray(vsgls.variance, float).copy()
    if k <= max_maps:
        return Maps(c, vsgls.axis.copy(), np.arange(k), var, int(resolution), float(eps),
                    np.asarray(vsgls.origin, float))
    w = np.maximum(vsgls.power.sum(-1), 0.0) + 1e-300
    seeds = np.argsort(-w, kind="stable")[:max_maps]
    mc = c[seeds].copy()
    for _ in range(iterations):
        label = np.argmin(((c[:, None, :] - mc[None]) ** 2).sum(-1), 1)
        ws = np.bincount(label, weights=w, minlength=max_maps)
        for i in range(3):
            s = np.bincount(label, weights=w * c[:, i], minlength=max_maps)
            mc[:, i] = np.where(ws > 0, s / np.where(ws > 0, ws, 1.0), mc[:, i])
    label = np.argmin(((c[:, None, :] - mc[None]) ** 2).sum(-1), 1)
    ax = np.zeros_like(mc)
    np.add.at(ax, label, w[:, None] * vsgls.axis)
    ax = normalize(ax, fallback=(0.0, 0.0, 1.0))
    # a VSGL seen from its cluster's centre: its spread grows by its offset (visibility.md §3.1)
    var = var + 0.5 * ((c - mc[label]) ** 2).sum(-1)
    return Maps(mc, ax, label, var, int(resolution), float(eps), np.asarray(vsgls.origin, float))


def _face(w):
    """Cube face, (u, v) ∈ [−1, 1]² of directions ``w`` (…, 3)."""
    a = np.abs(w)
    axis = np.argmax(a, -1)          # ties: x before y before z (GLSL does the same)
    major = np.take_along_axis(a, axis[..., None], -1)[..., 0]
    neg = np.take_along_axis(w, axis[..., None], -1)[..., 0] < 0
    u = dot(w, _U[axis]) / major
    v = dot(w, _V[axis]) / major
    return 2 * axis + neg, u, v


def _texel(maps, m, w):
    """Atlas (row, column) and the centre direction of the texel of map ``m`` seen along ``w``."""
    r = maps.resolution
    face, u, v = _face(w)
    i = np.clip(np.floor((u * 0.5 + 0.5) * r), 0, r - 1)
    j = np.clip(np.floor((v * 0.5 + 0.5) * r), 0, r - 1)
    axis = face // 2
    sign = np.where(face % 2 == 1, -1.0, 1.0)
    d = np.zeros(w.shape)
    np.put_along_axis(d, axis[..., None], sign[..., None], -1)
    uc = (i + 0.5) / r * 2.0 - 1.0
    vc = (j + 0.5) / r * 2.0 - 1.0
    wc = normalize(d + uc[..., None] * _U[axis] + vc[..., None] * _V[axis])
    tile = 6 * m + face
    tx = maps.tiles_x
    row = (tile // tx) * r + j.astype(np.int64)
    col = (tile % tx) * r + i.astype(np.int64)
    return row, col, wc


def _blocked(maps, m, c, w, x, n):
    """Whether the tap of map ``m`` along direction ``w`` is blocked for the receiver at ``x``
    with normal ``n``, and the blocker's distance (module docstring: receiver-plane depth at the
    texel centre; taps whose texel ray misses the plane compare with twice the receiver's
    distance)."""
    row, col, wc = _texel(maps, m, w)
    stored = maps.atlas[row, col].astype(np.float64)
    rel = x - c
    r = np.sqrt(dot(rel, rel))
    den = dot(wc, n)
    num = dot(rel, n)
    plane = np.where(den < -1e-6, num / np.where(den < -1e-6, den, -1.0), 2.0 * r)
    plane = np.clip(plane, 0.5 * r, 2.0 * r)
    return stored < plane * (1.0 - DEPTH_MARGIN) - maps.eps, stored


def pair_visibility(maps, vsgl_idx, x, n):
    """V ∈ [0, 1] of VSGLs ``vsgl_idx`` (K,) at receivers ``x`` (relative to ``maps.origin``) with
    unit normals ``n`` (C, 3) — (C, K), float64."""
    m = maps.index[vsgl_idx][None, :]
    c = maps.centre[m]                                  # (1, K, 3)
    sig = np.sqrt(np.maximum(maps.variance[vsgl_idx], 0.0))[None, :]
    x = x[:, None, :]
    n = n[:, None, :]
    rel = x - c
    r = np.sqrt(np.maximum(dot(rel, rel), 1e-300))
    w0 = rel / r[..., None]
    t1, t2 = onb_duff(w0)
    dtheta = 2.0 / maps.resolution                       # a texel's angle at a face centre
    theta_s = np.minimum(SEARCH_SIGMAS * sig / r + 2.0 * dtheta, SEARCH_MAX)
    shape = r.shape
    hits = np.zeros(shape)
    depth = np.zeros(shape)
    for du, dv in search_pattern(SEARCH_TAPS):
        w = normalize(w0 + theta_s[..., None] * (du * t1 + dv * t2))
        b, s = _blocked(maps, np.broadcast_to(m, shape), c, w, x, n)
        hits += b
        depth += np.where(b, s, 0.0)
    vis = np.ones(shape)
    some = hits > 0
    if not some.any():
        return vis
    zb = np.maximum(depth / np.maximum(hits, 1.0), 1e-9)
    sigma_sm = np.clip(sig * np.maximum(r - zb, 0.0) / (r * zb), 0.5 * dtheta, SEARCH_MAX)
    lit = np.zeros(shape)
    for du, dv in tap_pattern(PCF_TAPS):
        w = normalize(w0 + sigma_sm[..., None] * (du * t1 + dv * t2))
        b, _ = _blocked(maps, np.broadcast_to(m, shape), c, w, x, n)
        lit += ~b
    return np.where(some, lit / PCF_TAPS, vis)
