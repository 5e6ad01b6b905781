"""VSGL generation from reflective-shadow-map arrays (vsgl-math.md §2).

Every RSM texel is a VPL with two components (§2.8): a diffuse lobe (axis n, mean length
``B⁻¹(2.292504)``) weighted by ``P^d = ρ_d Φ_in`` and a glossy lobe (reflection SG of §2.4) weighted
by ``P^s = ρ_s Φ_in``. A VSGL summarises one cluster of one component by power-weighted moments
(§2.6), accumulated in float64 relative to a local origin (H8), and the parameters of §2.7:

    μ = Σωy/W,  σ² = Σω|y − μ|²/(2W),  ξ_e = R/|R|,  η = min(B(|R|/W), 2^41),  J = P/(2π I(η)).

The variance uses a second pass about μ (exact, no ``E|y|² − |μ|²`` cancellation, H7/H8).

Clusterings (all exact partitions of the texels, so power is conserved):
``two``         one diffuse + one glossy VSGL over the whole RSM (the author's two-VSGL variant);
``tiles``       uniform 2^L × 2^L tiles = mip level L: 2·(N/2^L)² VSGLs;
``texels``      one VSGL per texel and component (level 0; the VPL limit);
``importance``  power-balanced k-d clusters — each split cuts the most powerful cluster across
                its longer side at its power median, so every cluster carries ≈ the same share
                of the PDF, the MFIS criterion (Tokuyoshi 2016) without FIS's overlaps and gaps;
                deterministic (no random numbers, no flicker on a static frame).
"""
from __future__ import annotations

import heapq
from dataclasses import dataclass, field

import numpy as np

from .brdf import NDFS
from .lobes import vpl_glossy_lobe
from .numerics import SHARPNESS_MAX
from .sg import (LAMBERT_MEAN_LENGTH, banerjee_mean_length, banerjee_sharpness, sg_integral,
                 toksvig_mean_length, toksvig_sharpness)

CLUSTERINGS = ("two", "tiles", "texels", "importance")
DIFFUSE, GLOSSY = 0, 1
MEAN_LENGTH_MAPS = {"banerjee": (banerjee_sharpness, banerjee_mean_length),
                    "toksvig": (toksvig_sharpness, toksvig_mean_length)}


@dataclass
class RSM:
    """One reflective shadow map as flat per-texel arrays (row-major, ``shape = (H, W)``).

    ``flux`` is the incident flux Φ_in per texel (RGB, W) and ``to_light`` the unit direction from
    the texel to the light, both from :mod:`.lights`; ``alpha`` is GGX alpha (:func:`brdf.ggx_alpha`);
    ``valid`` marks texels that saw geometry. ``albedo`` and ``specular`` are what the texel
    reflects diffusely and glossily per unit incident flux (for the Principled BSDF
    :func:`principled.texel_weights`); ``material`` the raw Principled inputs where the oracles
    need them, ``components`` the light's (diffuse, glossy) ray-visibility factors and
    ``receivers`` the (diffuse, glossy) receiver factors of its objects' ray visibility.
    """
    position: np.ndarray
    normal: np.ndarray
    albedo: np.ndarray
    specular: np.ndarray
    alpha: np.ndarray
    flux: np.ndarray
    to_light: np.ndarray
    shape: tuple
    valid: np.ndarray | None = None
    ndf: str = "ggx"
    material: object = None
    components: tuple = (1.0, 1.0)
    receivers: tuple = (1.0, 1.0)

    def __post_init__(self):
        n = int(np.prod(self.shape))
        for name in ("position", "normal", "albedo", "specular", "flux", "to_light"):
            a = np.asarray(getattr(self, name), dtype=np.float64).reshape(n, 3)
            setattr(self, name, a)
        self.alpha = np.broadcast_to(np.asarray(self.alpha, dtype=np.float64), (n,)).reshape(n)
        valid = np.ones(n, bool) if self.valid is None else np.asarray(self.valid, bool).reshape(n)
        # NaN texels (degenerate geometry) are never VPLs.
        finite = np.all(np.isfinite(self.position), -1) & np.all(np.isfinite(self.normal), -1)
        finite &= np.all(np.isfinite(self.flux), -1)
        self.valid = valid & finite
        if self.ndf not in NDFS:
            raise ValueError(f"unknown NDF {self.ndf!r}; expected one of {NDFS}")

    @property
    def n_texels(self):
        return int(np.prod(self.shape))


@dataclass
class VSGLSet:
    """K VSGLs as float64 arrays; positions are relative to ``origin`` (world = origin + mean)."""
    origin: np.ndarray
    mean: np.ndarray          # (K, 3)
    variance: np.ndarray      # (K,)   per-axis positional variance σ²
    axis: np.ndarray          # (K, 3) mean emission axis ξ_e (the shading lobe uses −ξ_e)
    sharpness: np.ndarray     # (K,)   η of the emission vMF
    power: np.ndarray         # (K, 3) reflected power Φ (RGB, W)
    component: np.ndarray     # (K,)   DIFFUSE or GLOSSY
    texels: np.ndarray        # (K,)   texels that carry power in the cluster
    variance_floor: float = 0.0
    stats: dict = field(default_factory=dict)
    #: (K, 2) factors on the receivers' diffuse and glossy terms (0 where the texels' objects are
    #: hidden from those rays, frame/drawlist.receiver_faces); None: 1
    receivers: np.ndarray | None = None
    #: (K,) ``δ = max over the cluster's texels of (y − μ)·n̄`` ≥ 0: how far the mean lies below
    #: the cluster's outermost texel along its mean surface normal (convex clusters: inside the
    #: object), where the visibility maps lift their centre (core/visibility.py); None: 0
    lift: np.ndarray | None = None
    #: (K, 3) ``n̄``: the power-weighted mean of the cluster's surface normals, normalised (for a
    #: diffuse VSGL its axis ξ_e; for a glossy one the surface, not the reflection lobe); None: ξ_e
    normal: np.ndarray | None = None
    #: (K, 6) power-weighted positional covariance ``Σ = Σω(y − μ)(y − μ)ᵀ/W`` as (xx, yy, zz,
    #: xy, xz, yz), second pass about μ: the planar VSGLs' rectangles (core/planar.py); None:
    #: unknown (the planar model then keeps the isotropic ball)
    covariance: np.ndarray | None = None
    #: (K, 3) ``Σω(y − μ)(c − c̄)/W`` with c the texel's RSM column: the direction the cluster's
    #: rows run along in space, which orients its box (a k-d cell is a rectangle of the RSM, and a
    #: square one has no principal axes); None: the covariance's eigenvectors
    grid: np.ndarray | None = None

    def __len__(self):
        return int(self.mean.shape[0])

    @property
    def receiver_factors(self):
        """:attr:`receivers` as a (K, 2) array (ones where None)."""
        return np.ones((len(self), 2)) if self.receivers is None else np.asarray(self.receivers, float)

    @property
    def intensity(self):
        """``J = Φ/(2π I(η))`` (§2.7): the shading pass divides by σ² (§4.1)."""
        return self.power / (2.0 * np.pi * sg_integral(self.sharpness))[:, None]

    def scaled(self, factor):
        """A copy with every power multiplied by ``factor`` (linearity tests)."""
        return VSGLSet(self.origin, self.mean, self.variance, self.axis, self.sharpness,
                       self.power * factor, self.component, self.texels, self.variance_floor,
                       dict(self.stats), self.receivers, self.lift, self.normal, self.covariance, self.grid)

    def about(self, origin):
        """The same VSGLs with their means re-expressed relative to ``origin``."""
        origin = np.asarray(origin, dtype=np.float64)
        return VSGLSet(origin, self.mean + (self.origin - origin), self.variance, self.axis,
                       self.sharpness, self.power, self.component, self.texels, self.variance_floor,
                       dict(self.stats), self.receivers, self.lift, self.normal, self.covariance, self.grid)

    @staticmethod
    def concatenate(sets):
        """Merge VSGL sets (several lights) into one, re-expressed about the first origin."""
        sets = [s for s in sets if s is not None]
        if not sets:
            return empty_set()
        o = sets[0].origin
        sets = [s.about(o) for s in sets]
        return VSGLSet(
            o,
            np.concatenate([s.mean for s in sets]),
            np.concatenate([s.variance for s in sets]),
            np.concatenate([s.axis for s in sets]),
            np.concatenate([s.sharpness for s in sets]),
            np.concatenate([s.power for s in sets]),
            np.concatenate([s.component for s in sets]),
            np.concatenate([s.texels for s in sets]),
            max(s.variance_floor for s in sets),
            receivers=None if all(s.receivers is None for s in sets)
            else np.concatenate([s.receiver_factors for s in sets]),
            lift=None if all(s.lift is None for s in sets)
            else np.concatenate([np.zeros(len(s)) if s.lift is None else s.lift for s in sets]),
            normal=None if all(s.normal is None for s in sets)
            else np.concatenate([s.axis if s.normal is None else s.normal for s in sets]),
            covariance=None if any(s.covariance is None for s in sets)
            else np.concatenate([s.covariance for s in sets]),
            grid=None if any(s.grid is None for s in sets) else np.concatenate([s.grid for s in sets]))


def empty_set(origin=(0.0, 0.0, 0.0)):
    z3 = np.zeros((0, 3))
    z1 = np.zeros(0)
    # an empty covariance and grid, not None: concatenated with other sets it keeps their boxes
    return VSGLSet(np.asarray(origin, float), z3, z1, z3.copy(), z1.copy(), z3.copy(),
                   np.zeros(0, np.int8), np.zeros(0, np.int64), covariance=np.zeros((0, 6)),
                   grid=np.zeros((0, 3)))


def vpl_components(rsm: RSM):
    """Per-texel weights, powers and lobes of both VPL components (§2.2–§2.4).

    Returns ``{component: (power (T,3), weight (T,), axis (T,3), mean_length (T,))}`` where the
    scalar weight is the plain RGB channel sum of the power (§2.6) and ``mean_length`` is the
    Banerjee mean resultant length of the lobe (kept as a length so lobes average linearly).
    """
    v = rsm.valid[:, None]
    p_d = np.where(v, rsm.albedo * rsm.flux, 0.0)
    p_s = np.where(v, rsm.specular * rsm.flux, 0.0)
    axis_s, eta_s = vpl_glossy_lobe(rsm.normal, rsm.to_light, rsm.alpha, rsm.ndf)
    axis_d = np.where(v, rsm.normal, 0.0)
    return {
        DIFFUSE: (p_d, p_d.sum(-1), axis_d, np.full(rsm.n_texels, LAMBERT_MEAN_LENGTH)),
        GLOSSY: (p_s, p_s.sum(-1), axis_s, eta_s),
    }


def tile_rectangles(shape, level):
    """Uniform 2^L × 2^L tiles (mip level L of the RSM) as (y0, y1, x0, x1) texel rectangles."""
    h, w = shape
    size = 1 << int(level)
    return [(y, min(y + size, h), x, min(x + size, w))
            for y in range(0, h, size) for x in range(0, w, size)]


#: significant digits of the cluster powers compared when choosing the next split
TIE_DIGITS = 5
#: relative slack of "the cumulative power reaches one half"
TIE_TOLERANCE = 1e-5


def _tie_key(power):
    return float(f"{power:.{TIE_DIGITS - 1}e}")


#: the (i, j) entries of :attr:`VSGLSet.covariance`, in its order
COVARIANCE_PAIRS = ((0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2))


#: β of the split priority ``P (1 + β max(t − t₀, 0))`` of a cluster of power P and tilt t
COHERENCE_WEIGHT = 8.0
#: t₀: tilts below it count as flat (a float32 RSM's rounding gives a flat floor t ≈ 1e-4, which
#: must not break the power ties of a symmetric scene between the backends)
FLAT_TILT = 0.02


class _RectangleMoments:
    """Power-weighted position and normal moments of any texel rectangle in O(1), from summed-area
    tables of w, w·y, w·yyᵀ and w·n (y relative to the map's weighted mean, float64)."""

    def __init__(self, grid, positions, normals):
        h, w = grid.shape
        on = (grid > 0).reshape(-1)
        wt = grid.reshape(-1)
        y = np.where(on[:, None], np.asarray(positions, np.float64), 0.0)
        y = np.where(on[:, None], y - (wt[:, None] * y).sum(0) / max(wt.sum(), 1e-300), 0.0)
        nr = np.where(on[:, None], np.asarray(normals, np.float64), 0.0)
        i, j = np.array(COVARIANCE_PAIRS).T
        cols = np.empty((h * w, 13))
        cols[:, 0] = wt
        cols[:, 1:4] = wt[:, None] * y
        cols[:, 4:10] = wt[:, None] * y[:, i] * y[:, j]
        cols[:, 10:13] = wt[:, None] * nr
        self.table = np.zeros((h + 1, w + 1, 13))
        np.cumsum(cols.reshape(h, w, 13), axis=0, out=self.table[1:, 1:])
        np.cumsum(self.table[1:, 1:], axis=1, out=self.table[1:, 1:])

    def tilt(self, rect):
        """``t = s/√(tr Σ)`` with ``s = √(n̄ᵀΣn̄)`` the positions' deviation along the mean normal
        n̄ (planar.axial_deviation): 0 for a flat cluster, → 1 for one spread only along n̄ (a fold
        over an edge, floors at two heights); bounded and continuous in the texels' moments."""
        y0, y1, x0, x1 = rect
        t = self.table
        m = t[y1, x1] - t[y0, x1] - t[y1, x0] + t[y0, x0]
        if m[0] <= 0:
            return 0.0
        mu = m[1:4] / m[0]
        cov = np.empty((3, 3))
        for (i, j), v in zip(COVARIANCE_PAIRS, m[4:10] / m[0]):
            cov[i, j] = cov[j, i] = v - mu[i] * mu[j]
        n = m[10:13]
        nl, tr = float(np.linalg.norm(n)), float(np.trace(cov))
        if nl <= 0 or tr <= 0:
            return 0.0
        n = n / nl
        return float(np.sqrt(min(max(n @ cov @ n, 0.0), tr) / tr))


def importance_rectangles(shape, weight, count, positions=None, normals=None):
    """Power-balanced k-d partition of the RSM into at most ``count`` rectangles (MFIS criterion).

    Greedy and deterministic: repeatedly split the cluster of largest priority (ties: lowest id)
    across its longer side at the texel row/column where its cumulative power reaches one half.
    The priority is the cluster's power P, times ``1 + β max(t − t₀, 0)`` when the texels'
    ``positions`` and ``normals`` are given (:data:`COHERENCE_WEIGHT`, :data:`FLAT_TILT`,
    :meth:`_RectangleMoments.tilt`): a cluster that is not flat is a poor near-field stand-in for
    its texels (one centre, one plane), so it is split first. Zero-power clusters are never split.
    Returns (y0, y1, x0, x1) rectangles indexed by cluster id.

    Ties are decided on priorities rounded to :data:`TIE_DIGITS` significant digits and the half is
    reached within a relative :data:`TIE_TOLERANCE`: a symmetric scene has exact ties, and without
    this, rounding noise — a translated scene (hard case: 1e4 from the origin) or float32 powers
    from the GLSL backend — would pick different cells.
    """
    h, w = shape
    grid = np.asarray(weight, dtype=np.float64).reshape(h, w)
    moments = None if positions is None else _RectangleMoments(grid, positions, normals)

    def priority(rect, power):
        if moments is None or power <= 0:
            return -_tie_key(power)
        return -_tie_key(power * (1.0 + COHERENCE_WEIGHT * max(moments.tilt(rect) - FLAT_TILT, 0.0)))

    rects = {0: (0, h, 0, w)}
    heap = [(priority(rects[0], grid.sum()), 0)]
    while heap and len(rects) < count:
        neg_priority, cid = heapq.heappop(heap)
        y0, y1, x0, x1 = rects[cid]
        if -neg_priority <= 0 or (y1 - y0) * (x1 - x0) <= 1:
            continue  # closed: never split again
        block = grid[y0:y1, x0:x1]
        axis = 0 if (y1 - y0) >= (x1 - x0) else 1
        if block.shape[axis] == 1:
            axis = 1 - axis
        marginal = block.sum(axis=1 - axis)
        cum = np.cumsum(marginal)
        cut = int(np.searchsorted(cum, 0.5 * cum[-1] * (1.0 - TIE_TOLERANCE))) + 1
        cut = min(max(cut, 1), marginal.size - 1)
        if axis == 0:
            a, b = (y0, y0 + cut, x0, x1), (y0 + cut, y1, x0, x1)
        else:
            a, b = (y0, y1, x0, x0 + cut), (y0, y1, x0 + cut, x1)
        new_id = len(rects)
        rects[cid], rects[new_id] = a, b
        pa = grid[a[0]:a[1], a[2]:a[3]].sum()
        pb = grid[b[0]:b[1], b[2]:b[3]].sum()
        heapq.heappush(heap, (priority(a, pa), cid))
        heapq.heappush(heap, (priority(b, pb), new_id))
    return [rects[i] for i in range(len(rects))]


def rectangle_labels(shape, rects):
    """Cluster id per texel (row-major) of a partition given as rectangles."""
    labels = np.zeros(shape, dtype=np.int64)
    for i, (y0, y1, x0, x1) in enumerate(rects):
        labels[y0:y1, x0:x1] = i
    return labels.reshape(-1)


def cluster_rectangles(shape, clustering, level=None, count=None, weight=None, positions=None,
                       normals=None):
    """The clusters of one component as an (n, 4) int array of (y0, y1, x0, x1) rectangles.

    Every clustering is a partition into texel rectangles (``count``, ``weight``, ``positions`` and
    ``normals`` are used by ``importance``); the GLSL backend reduces moments over exactly these.
    """
    h, w = shape
    if clustering == "two":
        rects = [(0, h, 0, w)]
    elif clustering == "texels":
        y, x = np.divmod(np.arange(h * w), w)
        return np.stack([y, y + 1, x, x + 1], -1)
    elif clustering == "tiles":
        if level is None:
            raise ValueError("clustering='tiles' needs a level")
        rects = tile_rectangles(shape, level)
    elif clustering == "importance":
        if count is None:
            raise ValueError("clustering='importance' needs a count")
        rects = importance_rectangles(shape, weight, count, positions, normals)
    else:
        raise ValueError(f"unknown clustering {clustering!r}; expected one of {CLUSTERINGS}")
    return np.asarray(rects, dtype=np.int64).reshape(-1, 4)


def tile_labels(shape, level):
    """Cluster id per texel for uniform 2^L tiles (mip level L of the RSM)."""
    return rectangle_labels(shape, tile_rectangles(shape, level))


def importance_labels(shape, weight, count, positions=None, normals=None):
    """Cluster id per texel of :func:`importance_rectangles`."""
    return rectangle_labels(shape, importance_rectangles(shape, weight, count, positions, normals))


def _cluster_moments(labels, power, weight, axis, mean_length, positions, n_clusters, columns):
    """Float64 power-weighted moments per cluster (§2.6), the covariance (and σ² = tr Σ/2) and
    the position's covariance with the texel column (``columns``) in a second pass about μ."""
    wsum = np.bincount(labels, weights=weight, minlength=n_clusters)
    keep = wsum > 0
    safe = np.where(keep, wsum, 1.0)
    mean = np.stack([np.bincount(labels, weights=weight * positions[:, i], minlength=n_clusters)
                     for i in range(3)], -1) / safe[:, None]
    dev = positions - mean[labels]
    cov = np.stack([np.bincount(labels, weights=weight * dev[:, i] * dev[:, j], minlength=n_clusters)
                    for i, j in COVARIANCE_PAIRS], -1) / safe[:, None]
    var = 0.5 * cov[:, :3].sum(-1)
    col = np.bincount(labels, weights=weight * columns, minlength=n_clusters) / safe
    dc = weight * (columns - col[labels])
    grid = np.stack([np.bincount(labels, weights=dc * dev[:, i], minlength=n_clusters) for i in range(3)], -1) \
        / safe[:, None]
    rw = weight * mean_length
    res = np.stack([np.bincount(labels, weights=rw * axis[:, i], minlength=n_clusters)
                    for i in range(3)], -1) / safe[:, None]
    pw = np.stack([np.bincount(labels, weights=power[:, i], minlength=n_clusters)
                   for i in range(3)], -1)
    count = np.bincount(labels, weights=(weight > 0).astype(np.float64), minlength=n_clusters).astype(np.int64)
    return keep, mean, var, res, pw, count, cov, grid


def variance_floor(extent):
    """Scale-aware floor of σ²: keeps E = J/σ² finite for a receiver on a zero-variance cluster
    (H6, H17) without touching any cluster wider than 1e-7 of the scene's ``extent``."""
    return (1e-7 * extent) ** 2 if extent > 0 else 1e-30


def local_frame(rsm: RSM, origin=None, extent=None):
    """``(origin, positions relative to it, extent)`` of an RSM's valid texels (H8): the origin
    defaults to their mean and the extent, which sets the σ² floor, to their largest side."""
    valid = rsm.valid
    if origin is None:
        origin = rsm.position[valid].mean(0) if valid.any() else np.zeros(3)
    origin = np.asarray(origin, dtype=np.float64)
    rel = np.where(valid[:, None], rsm.position - origin, 0.0)
    if extent is None:
        extent = float(np.ptp(rel[valid], axis=0).max()) if valid.any() else 0.0
    return origin, rel, extent


def generate(rsm: RSM, clustering="two", level=None, count=None, origin=None,
             mean_length_map="banerjee", extent=None) -> VSGLSet:
    """Build the VSGLs of one RSM (vsgl-math.md §2.6–§2.9).

    ``level`` selects the tile size for ``tiles``; ``count`` is the *total* VSGL budget for
    ``importance`` (split evenly between the components present). ``origin`` defaults to the mean
    of the valid texel positions; all moments are taken relative to it in float64.
    ``mean_length_map`` is ``banerjee`` (the author's current code) or ``toksvig`` (PG2015 era).
    ``extent`` (default: that of the valid texels) sets the σ² floor (:func:`variance_floor`).
    Clusters of zero power are dropped, so an all-black RSM gives an empty set (H18).
    """
    if clustering not in CLUSTERINGS:
        raise ValueError(f"unknown clustering {clustering!r}; expected one of {CLUSTERINGS}")
    to_eta, to_len = MEAN_LENGTH_MAPS[mean_length_map]
    valid = rsm.valid
    origin, rel, extent = local_frame(rsm, origin, extent)
    comps = vpl_components(rsm)
    present = [c for c in (DIFFUSE, GLOSSY) if comps[c][1].sum() > 0]
    parts = []
    for comp in present:
        power, weight, axis, lobe = comps[comp]
        mean_length = lobe if comp == DIFFUSE else to_len(lobe)
        if comp == DIFFUSE and mean_length_map != "banerjee":
            mean_length = np.full_like(mean_length, float(to_len(np.float64(2.292504))))
        if clustering == "two":
            labels = np.zeros(rsm.n_texels, np.int64)
        elif clustering == "texels":
            labels = np.arange(rsm.n_texels)
        elif clustering == "tiles":
            if level is None:
                raise ValueError("clustering='tiles' needs a level")
            labels = tile_labels(rsm.shape, level)
        else:
            if count is None:
                raise ValueError("clustering='importance' needs a count")
            labels = importance_labels(rsm.shape, weight, max(1, int(count) // len(present)), rel, rsm.normal)
        n = int(labels.max()) + 1
        keep, mean, var, res, pw, cnt, cov, grid = _cluster_moments(
            labels, power, weight, axis, mean_length, rel, n, np.arange(rsm.n_texels) % rsm.shape[1])
        r = np.linalg.norm(res, axis=-1)
        ax = np.where((r > 0)[:, None], res / np.where(r > 0, r, 1.0)[:, None], [0.0, 0.0, 1.0])
        eta = np.minimum(to_eta(np.clip(r, 0.0, 1.0)), SHARPNESS_MAX)
        on = weight > 0
        nrm = np.stack([np.bincount(labels[on], weights=weight[on] * rsm.normal[on, i], minlength=n)
                        for i in range(3)], -1)
        nl = np.linalg.norm(nrm, axis=-1)
        nrm = np.where((nl > 0)[:, None], nrm / np.where(nl > 0, nl, 1.0)[:, None], ax)
        lift = np.zeros(n)
        np.maximum.at(lift, labels[on], np.einsum("ij,ij->i", rel[on] - mean[labels[on]], nrm[labels[on]]))
        parts.append((mean[keep], var[keep], ax[keep], eta[keep], pw[keep],
                      np.full(int(keep.sum()), comp, np.int8), cnt[keep], lift[keep], nrm[keep], cov[keep],
                      grid[keep]))
    if not parts:
        out = empty_set(origin)
    else:
        cols = [np.concatenate(c) for c in zip(*parts)]
        out = VSGLSet(origin, *cols[:7], lift=cols[7], normal=cols[8], covariance=cols[9], grid=cols[10])
    out.variance_floor = variance_floor(extent)
    out.stats = {"clustering": clustering, "texels": int(valid.sum()), "vsgls": len(out)}
    return out
