"""VSGL generation from reflective-shadow-map arrays (vsgl-math.md §2).

Every RSM texel is a VPL with two components (§2.8): a diffuse lobe (axis n, mean length
``B⁻¹(2.292504)``) weighted by ``P^d = ρ_d Φ_in`` and a glossy lobe (reflection SG of §2.4) weighted
by ``P^s = ρ_s Φ_in``. A VSGL summarises one cluster of one component by power-weighted moments
(§2.6), accumulated in float64 relative to a local origin (H8), and the parameters of §2.7:

    μ = Σωy/W,  σ² = Σω|y − μ|²/(2W),  ξ_e = R/|R|,  η = min(B(|R|/W), 2^41),  J = P/(2π I(η)).

The variance uses a second pass about μ (exact, no ``E|y|² − |μ|²`` cancellation, H7/H8).

Clusterings (all exact partitions of the texels, so power is conserved; each cluster is a texel
rectangle, or for ``importance`` the texels of a rectangle carrying its label):
``two``         one diffuse + one glossy VSGL over the whole RSM (the author's two-VSGL variant);
``tiles``       uniform 2^L × 2^L tiles = mip level L: 2·(N/2^L)² VSGLs;
``texels``      one VSGL per texel and component (level 0; the VPL limit);
``importance``  power-balanced k-d clusters — each split cuts the most powerful cluster across
                its longer side at its power median, so every cluster carries ≈ the same share
                of the PDF, the MFIS criterion (Tokuyoshi 2016) without FIS's overlaps and gaps;
                tilted clusters first, and one straddling a jump in depth between its layers
                (:func:`importance_partition`); deterministic (no random numbers, no flicker on a
                static frame).
"""
from __future__ import annotations

import heapq
import math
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
#: past the first count (the visibility clusters), clusters tilted beyond this are split first,
#: whatever their power (0.05 and 0.1 measured alike on the standard shots; :func:`_fold_cut`)
FOLD_TILT = 0.1


def _moment_columns(weight, positions, normals):
    """Per-texel power-weighted moments ``(w, w·y, w·yyᵀ, w·n)`` as (T, 13) float64 columns, y
    relative to the map's weighted mean (H8): any texel set's moments are a sum of rows."""
    on = weight > 0
    y = np.where(on[:, None], np.asarray(positions, np.float64), 0.0)
    y = np.where(on[:, None], y - (weight[:, None] * y).sum(0) / max(weight.sum(), 1e-300), 0.0)
    nr = np.where(on[:, None], np.asarray(normals, np.float64), 0.0)
    i, j = np.array(COVARIANCE_PAIRS).T
    cols = np.empty((weight.size, 13))
    cols[:, 0] = weight
    cols[:, 1:4] = weight[:, None] * y
    cols[:, 4:10] = weight[:, None] * y[:, i] * y[:, j]
    cols[:, 10:13] = weight[:, None] * nr
    return cols, y


def _frame_of(m):
    """``(Σ as 3×3 nested lists, n̄)`` of one texel set's moments ``m`` (13,), in plain floats: the
    k-d split evaluates it per cluster, where numpy's per-call cost on 13 numbers dominates."""
    w, y1, y2, y3, c11, c22, c33, c12, c13, c23, n1, n2, n3 = (float(v) for v in m)
    if w <= 0:
        return None, (0.0, 0.0, 0.0)
    mu = (y1 / w, y2 / w, y3 / w)
    s = ((c11 / w - mu[0] * mu[0], c12 / w - mu[0] * mu[1], c13 / w - mu[0] * mu[2]),
         (0.0, c22 / w - mu[1] * mu[1], c23 / w - mu[1] * mu[2]),
         (0.0, 0.0, c33 / w - mu[2] * mu[2]))
    cov = ((s[0][0], s[0][1], s[0][2]), (s[0][1], s[1][1], s[1][2]), (s[0][2], s[1][2], s[2][2]))
    nl = math.sqrt(n1 * n1 + n2 * n2 + n3 * n3)
    n = (n1 / nl, n2 / nl, n3 / nl) if nl > 0 else (0.0, 0.0, 0.0)
    return cov, n


def cluster_tilt(m):
    """``t = s/√(tr Σ)`` of a texel set's moments ``m`` (13,), with ``s = √(n̄ᵀΣn̄)`` the positions'
    deviation along the mean normal n̄ (planar.axial_deviation): 0 for a flat cluster, → 1 for one
    spread only along n̄ (a fold over an edge, floors at two heights); bounded and continuous."""
    cov, n = _frame_of(m)
    if cov is None or n == (0.0, 0.0, 0.0):
        return 0.0
    tr = cov[0][0] + cov[1][1] + cov[2][2]
    if tr <= 0:
        return 0.0
    q = sum(n[i] * cov[i][j] * n[j] for i in range(3) for j in range(3))
    return math.sqrt(min(max(q, 0.0), tr) / tr)


def texel_footprints(positions, weight, shape):
    """Per texel the distance to its nearest powered neighbour along the RSM's rows and columns
    (inf where none): the sampling step of the surface it lies on, against which a jump in depth
    is told from a steep but continuous surface."""
    h, w = shape
    y = np.asarray(positions, np.float64).reshape(h, w, 3)
    on = (np.asarray(weight) > 0).reshape(h, w)
    out = np.full((h, w), np.inf)
    for axis in (0, 1):
        d = np.linalg.norm(np.diff(y, axis=axis), axis=-1)
        both = np.logical_and(np.delete(on, -1, axis), np.delete(on, 0, axis))
        d = np.where(both, d, np.inf)
        lo = [slice(None)] * 2
        hi = [slice(None)] * 2
        lo[axis], hi[axis] = slice(0, -1), slice(1, None)
        out[tuple(lo)] = np.minimum(out[tuple(lo)], d)
        out[tuple(hi)] = np.minimum(out[tuple(hi)], d)
    return out.reshape(-1)


def _layer_cut(depth, weight, footprint):
    """Where a tilted cluster straddles a jump in depth, the cut between its two layers: the
    midpoint of the widest gap between its texels' depths along its mean normal, where that gap is
    at least :data:`LAYER_GAP` of their whole range and :data:`JUMP_STEPS` of its texels' median
    sampling step ``footprint`` (:func:`texel_footprints`; a continuous surface, however steep,
    changes depth by at most a step between neighbours) and leaves each side at least
    :data:`MIN_SPLIT_FRACTION` of the power; else None. A roof and the court floor 15 m below it
    fall in one RSM rectangle along the court's edge, and their one centre floats between them,
    lighting neither the court's walls nor its floor (vsgl-math.md §2.6: one Gaussian per
    cluster). A gap is a property of the geometry, not of the cluster's power split, so a small
    move of the light keeps it and the cut moves with the texels. Gaps are compared rounded
    (:data:`TIE_DIGITS`), the lowest first, so near-ties break alike on both backends."""
    order = np.argsort(depth, kind="stable")
    ds = depth[order]
    if ds.size < 2:
        return None
    span = float(ds[-1] - ds[0])
    step = float(np.median(footprint))
    if span <= 0 or not np.isfinite(step):
        return None
    gaps = np.round(np.diff(ds) / span, TIE_DIGITS - 1)
    i = int(np.argmax(gaps))
    if gaps[i] < LAYER_GAP or ds[i + 1] - ds[i] < JUMP_STEPS * step:
        return None
    f = float(weight[order][:i + 1].sum() / max(weight.sum(), 1e-300))
    if not MIN_SPLIT_FRACTION <= f <= 1.0 - MIN_SPLIT_FRACTION:
        return None
    return 0.5 * float(ds[i] + ds[i + 1])


def _fold_cut(rows, cols, rect, normals, weight):
    """Where a tilted cluster with no jump in depth folds over an edge (a wall's outer face and
    its top, the ground and a wall's foot), its k-d cut between the faces: the row or column of
    its rectangle ``rect`` whose two sides' power-weighted normals are the most coherent — the
    largest ``|Σ_a w n| + |Σ_b w n|`` (rounded to :data:`TIE_DIGITS`, the first of ties, so both
    backends cut alike) among the cuts leaving a texel on each side, whatever its power (the
    sun grazes a house's walls, and a fold's dim face is the one that leaks):
    ``(kind, at)`` as the power-median cut's, or None. A rectangle's cut, not a
    split of the texels by normal: a floor's texels on both sides of a low wall stay apart (cut
    by normal, the floor's half spanned the wall and its one viewpoint behind the wall saw past
    it). The point a visibility map is seen from lies above the cluster's plane through n̄,
    and a folded cluster's plane cuts through the solid at the fold, so its map loses the walls
    behind that plane (culled as the emitter's own surface, core/visibility.py): sunlit ground
    beside a closed room lit the room through its wall (docs/visibility.md)."""
    y0, y1, x0, x1 = rect
    best = None
    total = float(weight.sum())
    for kind, key, lo, size in (("row", rows, y0, y1 - y0), ("col", cols, x0, x1 - x0)):
        if size < 2:
            continue
        k = key - lo
        cw = np.cumsum(np.bincount(k, weights=weight, minlength=size))[:-1]
        cn = np.stack([np.cumsum(np.bincount(k, weights=weight * normals[:, i], minlength=size))
                       for i in range(3)], -1)
        low = np.linalg.norm(cn[:-1], axis=-1)
        high = np.linalg.norm(cn[-1] - cn[:-1], axis=-1)
        n_low = np.cumsum(np.bincount(k, minlength=size))[:-1]
        ok = (n_low > 0) & (n_low < k.size)
        if not ok.any():
            continue
        score = np.where(ok, np.round((low + high) / max(total, 1e-300), TIE_DIGITS - 1), -1.0)
        i = int(np.argmax(score))
        if best is None or score[i] > best[0]:
            best = (score[i], kind, lo + i + 1)
    return None if best is None else (best[1], best[2])


#: least gap between two depth layers of a tilted cluster, as a fraction of its depth range,
#: that :func:`_layer_cut` separates (0.1, 0.25, 0.5 measured on sponza_sun: 0.25 best)
LAYER_GAP = 0.25
#: least gap, in sampling steps of the cluster's surfaces, that is a jump in depth
JUMP_STEPS = 4.0
#: least power share of either side of a layer cut (:func:`_layer_cut`)
MIN_SPLIT_FRACTION = 0.05


def importance_partition(shape, weight, count, positions=None, normals=None):
    """Power-balanced k-d partition of the RSM's texels into at most ``count`` clusters (MFIS):
    :func:`importance_partitions` at that one count."""
    return importance_partitions(shape, weight, (count,), positions, normals)[0]


def importance_partitions(shape, weight, counts, positions=None, normals=None):
    """Power-balanced k-d partitions of the RSM's texels into at most ``counts[i]`` clusters
    (MFIS), ascending counts, from one run of the greedy splits: each is the one before it
    split further, so every cluster of a finer partition lies inside one cluster of a coarser
    (the visibility clusters inside the shading ones, core/visibility.py).

    Greedy and deterministic: repeatedly split the cluster of largest priority (ties: lowest id).
    A flat cluster is cut across its rectangle's longer side at the texel row/column where its
    cumulative power reaches one half. The priority is the cluster's power P, times
    ``1 + β max(t − t₀, 0)`` when the texels' ``positions`` and ``normals`` are given
    (:data:`COHERENCE_WEIGHT`, :data:`FLAT_TILT`, :func:`cluster_tilt`): a cluster that is not
    flat is a poor near-field stand-in for its texels (one centre, one plane), so it is split
    first — and where it is tilted by a jump in depth, it is cut between its two layers along
    its normal (:func:`_layer_cut`): its two halves then share its rectangle, each holding the
    texels on its side of the cut. Zero-power clusters are never split.

    Past the first count (the shading clusters; the finer counts are the visibility clusters,
    seen from one point each) a cluster tilted beyond :data:`FOLD_TILT` is split before any
    flat one, whatever its power, and one with no jump in depth is cut between the faces it
    folds over (:func:`_fold_cut`): a folded cluster's viewpoint culls the walls behind its
    plane (core/visibility.py), and on a sunlit house the folds over its walls' corners carry
    little power, so power alone never split them (a closed room's walls leaked 99.8 % of the
    ratio's light inside it).

    Returns per count ``(rects, labels)``: per cluster id a (y0, y1, x0, x1) rectangle holding all
    its texels, and the cluster id of every texel (row-major). Without ``positions`` the clusters
    are exactly the rectangles.

    Ties are decided on priorities rounded to :data:`TIE_DIGITS` significant digits and the half is
    reached within a relative :data:`TIE_TOLERANCE`: a symmetric scene has exact ties, and without
    this, rounding noise — a translated scene (hard case: 1e4 from the origin) or float32 powers
    from the GLSL backend — would pick different cells.
    """
    h, w = shape
    wt = np.asarray(weight, dtype=np.float64).reshape(-1)
    rows, cbs = np.divmod(np.arange(h * w), w)
    members = {0: np.flatnonzero(wt > 0)}      # the powered texels (the rest carry no moment)
    moments = {}
    if positions is not None:
        cols, y = _moment_columns(wt, positions, normals)
        nrm = np.asarray(normals, np.float64)
        steps = texel_footprints(positions, wt, shape)
        moments[0] = cols.sum(0)

    def priority(cid, power):
        if positions is None or power <= 0:
            return (0, -_tie_key(power))
        tilt = cluster_tilt(moments[cid])
        # past the shading level, folded clusters first, whatever their power
        first = -1 if levels and tilt > FOLD_TILT else 0
        return (first, -_tie_key(power * (1.0 + COHERENCE_WEIGHT * max(tilt - FLAT_TILT, 0.0))))

    rects = {0: (0, h, 0, w)}
    levels = []
    heap = [(priority(0, wt.sum()), 0)]
    targets = [int(c) for c in counts]
    if targets != sorted(targets):
        raise ValueError(f"counts must ascend: {counts}")

    def record(final=False):
        """The partition as it stands, for every count it has reached (all of them at the end)."""
        while len(levels) < len(targets) and (final or len(rects) >= targets[len(levels)]):
            rl = [rects[i] for i in range(len(rects))]
            labels = rectangle_labels(shape, rl)      # unpowered texels: the last rectangle holding them
            for cid, idx in members.items():
                labels[idx] = cid
            levels.append((rl, labels))
            if len(levels) == 1 and not final:
                heap[:] = [(priority(cid, wt[members[cid]].sum()), cid) for _, cid in heap]
                heapq.heapify(heap)
    record()
    while heap and len(rects) < targets[-1]:
        (_, neg_priority), cid = heapq.heappop(heap)
        y0, y1, x0, x1 = rects[cid]
        idx = members[cid]
        if -neg_priority <= 0 or idx.size <= 1 or (y1 - y0) * (x1 - x0) <= 1:
            continue  # closed: never split again
        cut = None
        if positions is not None and cluster_tilt(moments[cid]) > FLAT_TILT:
            nbar = np.array(_frame_of(moments[cid])[1])
            at = _layer_cut(y[idx] @ nbar, wt[idx], steps[idx])
            cut = None if at is None else ("depth", y[idx] @ nbar < at)
            if cut is None and levels:
                cut = _fold_cut(rows[idx], cbs[idx], rects[cid], nrm[idx], wt[idx])
        if cut is None:
            axis = 0 if (y1 - y0) >= (x1 - x0) else 1
            if (y1 - y0, x1 - x0)[axis] == 1:
                axis = 1 - axis
            lo = (y0, x0)[axis]
            key = (rows, cbs)[axis][idx] - lo
            marginal = np.bincount(key, weights=wt[idx], minlength=(y1 - y0, x1 - x0)[axis])
            cum = np.cumsum(marginal)
            k = int(np.searchsorted(cum, 0.5 * cum[-1] * (1.0 - TIE_TOLERANCE))) + 1
            k = min(max(k, 1), marginal.size - 1)
            cut = ("row" if axis == 0 else "col", lo + k)
        kind, at = cut
        if kind == "row":
            a, b = (y0, at, x0, x1), (at, y1, x0, x1)
            low = rows[idx] < at
        elif kind == "col":
            a, b = (y0, y1, x0, at), (y0, y1, at, x1)
            low = cbs[idx] < at
        else:
            a = b = rects[cid]
            low = at
        new_id = len(rects)
        rects[cid], rects[new_id] = a, b
        members[cid], members[new_id] = idx[low], idx[~low]
        if positions is not None:
            moments[cid] = cols[members[cid]].sum(0)
            moments[new_id] = cols[members[new_id]].sum(0)
        record()
        heapq.heappush(heap, (priority(cid, wt[members[cid]].sum()), cid))
        heapq.heappush(heap, (priority(new_id, wt[members[new_id]].sum()), new_id))
    record(final=True)
    return levels


def importance_rectangles(shape, weight, count):
    """The rectangles of :func:`importance_partition` by power alone (no positions): a partition."""
    return importance_partition(shape, weight, count)[0]


def rectangle_labels(shape, rects):
    """Cluster id per texel (row-major) of a partition given as rectangles."""
    labels = np.zeros(shape, dtype=np.int64)
    for i, (y0, y1, x0, x1) in enumerate(rects):
        labels[y0:y1, x0:x1] = i
    return labels.reshape(-1)


def cluster_partition(shape, clustering, level=None, count=None, weight=None, positions=None,
                      normals=None):
    """The clusters of one component: ``(rects, labels)``, an (n, 4) int array of (y0, y1, x0, x1)
    texel rectangles, each holding all of its cluster's texels, and the cluster id of every texel
    (row-major); ``labels`` is None where the clusters are exactly the rectangles.

    ``count``, ``weight``, ``positions`` and ``normals`` are used by ``importance``, whose tilted
    clusters may be cut along their normal (:func:`importance_partition`); the GLSL backend
    reduces moments over the rectangles, counting a texel where its label is the cluster's.
    """
    return cluster_partitions(shape, clustering, level, (count,), weight, positions, normals)[0]


def cluster_partitions(shape, clustering, level=None, counts=(None,), weight=None, positions=None,
                       normals=None):
    """:func:`cluster_partition` at each of ``counts`` (ascending): for ``importance`` nested
    partitions from one run of its splits (:func:`importance_partitions`), for the fixed
    clusterings the same partition at every count."""
    h, w = shape
    labels = None
    if clustering == "two":
        rects = [(0, h, 0, w)]
    elif clustering == "texels":
        y, x = np.divmod(np.arange(h * w), w)
        rects = np.stack([y, y + 1, x, x + 1], -1)
    elif clustering == "tiles":
        if level is None:
            raise ValueError("clustering='tiles' needs a level")
        rects = tile_rectangles(shape, level)
    elif clustering == "importance":
        if any(c is None for c in counts):
            raise ValueError("clustering='importance' needs a count")
        return [(np.asarray(r, dtype=np.int64).reshape(-1, 4), lab)
                for r, lab in importance_partitions(shape, weight, counts, positions, normals)]
    else:
        raise ValueError(f"unknown clustering {clustering!r}; expected one of {CLUSTERINGS}")
    return [(np.asarray(rects, dtype=np.int64).reshape(-1, 4), labels)] * len(counts)


def importance_labels(shape, weight, count, positions=None, normals=None):
    """Cluster id per texel of :func:`importance_partition`."""
    return importance_partition(shape, weight, count, positions, normals)[1]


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
    """Build the VSGLs of one RSM (vsgl-math.md §2.6–§2.9): :func:`generate_levels` at ``count``."""
    return generate_levels(rsm, clustering, level, (count,), origin, mean_length_map, extent)[0]


def generate_levels(rsm: RSM, clustering="two", level=None, counts=(None,), origin=None,
                    mean_length_map="banerjee", extent=None):
    """The VSGLs of one RSM at each of ``counts`` (ascending): a list of :class:`VSGLSet`, the
    clusters of each inside those of the one before (:func:`cluster_partitions`).

    ``level`` selects the tile size for ``tiles``; a count is the *total* VSGL budget for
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
    parts = [[] for _ in counts]
    for comp in present:
        power, weight, axis, lobe = comps[comp]
        mean_length = lobe if comp == DIFFUSE else to_len(lobe)
        if comp == DIFFUSE and mean_length_map != "banerjee":
            mean_length = np.full_like(mean_length, float(to_len(np.float64(2.292504))))
        if clustering == "texels":     # a label per texel (not a rectangle per texel to paint)
            levels = [np.arange(rsm.n_texels)] * len(counts)
        else:
            per = [None if c is None else max(1, int(c) // len(present)) for c in counts]
            levels = [rectangle_labels(rsm.shape, r) if lab is None else lab
                      for r, lab in cluster_partitions(rsm.shape, clustering, level, per, weight, rel, rsm.normal)]
        for out, labels in zip(parts, levels):
            out.append(_component_part(labels, comp, power, weight, axis, mean_length, rel, rsm, to_eta))
    sets = []
    for part in parts:
        if not part:
            out = empty_set(origin)
        else:
            cols = [np.concatenate(c) for c in zip(*part)]
            out = VSGLSet(origin, *cols[:7], lift=cols[7], normal=cols[8], covariance=cols[9], grid=cols[10])
        out.variance_floor = variance_floor(extent)
        out.stats = {"clustering": clustering, "texels": int(valid.sum()), "vsgls": len(out)}
        sets.append(out)
    return sets


def _component_part(labels, comp, power, weight, axis, mean_length, rel, rsm, to_eta):
    """One component's VSGL columns for the texel ``labels`` (dropping zero-power clusters)."""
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
    return (mean[keep], var[keep], ax[keep], eta[keep], pw[keep], np.full(int(keep.sum()), comp, np.int8),
            cnt[keep], lift[keep], nrm[keep], cov[keep], grid[keep])
