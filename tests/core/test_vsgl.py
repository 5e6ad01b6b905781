"""VSGL generation: flux, moments, clusterings and their hard cases (vsgl-math.md §2, §8)."""
import numpy as np
import pytest

from vsgl_addon.core import lights, sg, synthetic, vsgl
from vsgl_addon.core.numerics import normalize


def plane_rsm(n=64, offset=(0.0, 0.0, 0.0), albedo=0.5, specular=0.0, alpha=0.3, fov=np.radians(60)):
    """A spot light 1 unit above a large plane that catches every texel."""
    quads = [synthetic.Quad(np.array(offset) + [-50.0, -50.0, 0.0], (100.0, 0, 0), (0, 100.0, 0),
                            albedo=(albedo,) * 3, specular=(specular,) * 3,
                            roughness=float(np.sqrt(alpha)))]
    pos = np.array(offset) + [0.0, 0.0, 1.0]
    return synthetic.spot_rsm(quads, pos, (0.0, 0.0, -1.0), fov, n, (10.0, 10.0, 10.0))


def test_hard_case_20_photon_power_jacobian():
    fov = np.radians(60)
    rsm = plane_rsm(64, fov=fov)
    assert rsm.valid.all()
    want = 10.0 * lights.square_frustum_solid_angle(fov)
    assert rsm.flux[:, 0].sum() == pytest.approx(want, rel=1e-4)


def test_spot_cone_falloff_matches_blender_mask():
    size, blend = np.radians(50), 0.3
    ch = np.cos(size / 2)
    c = np.array([1.0, ch + 0.5 * (1 - ch) * blend, ch, ch - 1e-3])
    f = lights.spot_cone_falloff(c, size, blend)
    assert f[0] == 1 and f[1] == pytest.approx(0.5) and f[2] == 0 and f[3] == 0


@pytest.mark.parametrize("offset", [0.0, 1e3, 1e4, 1e5])
def test_hard_case_5_variance_far_from_origin(offset):
    # planar cluster of σ ≈ 1 cm, translated far away: σ² right to 1e-6 relative
    rng = np.random.default_rng(0)
    xy = rng.normal(scale=0.01, size=(128 * 128, 2))
    pos = np.concatenate([xy, np.zeros((xy.shape[0], 1))], 1) + offset
    w = rng.uniform(0.5, 1.5, size=xy.shape[0])
    rsm = vsgl.RSM(pos, np.tile([0, 0, 1.0], (len(w), 1)), np.ones((len(w), 3)), np.zeros((len(w), 3)),
                   0.5, w[:, None] * np.ones(3), np.tile([0, 0, 1.0], (len(w), 1)), (128, 128))
    out = vsgl.generate(rsm, "two")
    mu = (w[:, None] * xy).sum(0) / w.sum()
    want = (w * ((xy - mu) ** 2).sum(1)).sum() / w.sum() / 2
    assert out.variance[0] == pytest.approx(want, rel=1e-6)
    assert np.allclose(out.origin + out.mean[0], [*mu + offset, offset], rtol=0, atol=1e-9 * max(1, offset))


@pytest.mark.parametrize("clustering,kw", [("two", {}), ("tiles", {"level": 2}), ("texels", {}),
                                           ("importance", {"count": 50})])
def test_clusterings_conserve_power_and_are_deterministic(clustering, kw):
    rsm = plane_rsm(32, specular=0.3)
    a = vsgl.generate(rsm, clustering, **kw)
    b = vsgl.generate(rsm, clustering, **kw)
    total = (rsm.albedo + rsm.specular) * rsm.flux
    assert a.power.sum(0) == pytest.approx(total.sum(0), rel=1e-12)
    for name in ("mean", "variance", "axis", "sharpness", "power"):
        assert np.array_equal(getattr(a, name), getattr(b, name))
    assert np.all(np.isfinite(a.sharpness)) and np.all(a.sharpness <= 2.0 ** 41)
    assert np.all(a.variance >= 0)


def test_cluster_counts():
    rsm = plane_rsm(32, specular=0.3)
    assert len(vsgl.generate(rsm, "two")) == 2
    for level in range(6):
        assert len(vsgl.generate(rsm, "tiles", level=level)) == 2 * (32 >> level) ** 2
    imp = vsgl.generate(rsm, "importance", count=64)
    assert len(imp) == 64
    # MFIS criterion: clusters of one component carry nearly equal power
    p = imp.power[imp.component == vsgl.DIFFUSE].sum(1)
    assert p.max() / p.min() < 2.5


def test_importance_partition_covers_every_texel_once():
    """The k-d rectangles tile the map: each in bounds and non-empty, every texel in exactly one
    (a split that overlaps or drops a row would double or lose that row's power), and the labels
    are the rectangles'."""
    shape, count = (40, 24), 37
    rng = np.random.default_rng(5)
    wts = rng.exponential(size=shape) * (rng.uniform(size=shape) > 0.3)
    rects = vsgl.importance_rectangles(shape, wts.reshape(-1), count)
    assert len(rects) == count      # enough powered texels: the budget is used up
    cover = np.zeros(shape, np.int64)
    for y0, y1, x0, x1 in rects:
        assert 0 <= y0 < y1 <= shape[0] and 0 <= x0 < x1 <= shape[1], (y0, y1, x0, x1)
        cover[y0:y1, x0:x1] += 1
    assert np.all(cover == 1)
    labels = vsgl.importance_labels(shape, wts.reshape(-1), count)
    y, x = np.divmod(np.arange(wts.size), shape[1])
    want = [next(i for i, (y0, y1, x0, x1) in enumerate(rects) if y0 <= yy < y1 and x0 <= xx < x1)
            for yy, xx in zip(y, x)]
    assert np.array_equal(labels, want)
    rects_p, labels_p = vsgl.cluster_partition(shape, "importance", count=count, weight=wts.reshape(-1))
    assert np.array_equal(rects_p, rects) and np.array_equal(labels_p, labels)


def _flat_and_folded(shape=(8, 16)):
    """Left half a floor (z = 0) of power 1.1 a texel, right half power 1 folded into a wall at
    row 4: the first split cuts between them (the power median is at column 8)."""
    h, w = shape
    y, x = (v.astype(float) for v in np.divmod(np.arange(h * w), w))
    wall = (x >= w // 2) & (y >= h // 2)
    pos = np.stack([x, np.where(wall, h // 2, y), np.where(wall, y - h // 2, 0.0)], -1)
    nor = np.where(wall[:, None], [0.0, -1.0, 0.0], [0.0, 0.0, 1.0])
    return np.where(x < w // 2, 1.1, 1.0), pos, nor


def test_importance_splits_a_folded_cluster_before_a_more_powerful_flat_one():
    """A cluster folded over an edge is split before a flat one of 10 % more power (its one centre
    and plane are a poor near-field stand-in), at the fold; by power alone the flat one goes first.
    The fold is continuous in depth, so it is cut at its power median, not between layers."""
    wts, pos, nor = _flat_and_folded()
    assert vsgl.importance_rectangles((8, 16), wts, 3) == [(0, 4, 0, 8), (0, 8, 8, 16), (4, 8, 0, 8)]
    rects, labels = vsgl.importance_partition((8, 16), wts, 3, pos, nor)
    assert rects == [(0, 8, 0, 8), (0, 4, 8, 16), (4, 8, 8, 16)]   # flat, floor | wall
    assert np.array_equal(labels, vsgl.rectangle_labels((8, 16), rects))


def _court(shape=(16, 16)):
    """A court seen from a sun overhead: the floor (z = −7) in a window of rows and columns 5–10,
    the roof around it at z = 8, normals up, every texel of power 1; the two layers are 15 m
    apart, so any rectangle over the window's edge straddles them."""
    h, w = shape
    y, x = (v.astype(float) for v in np.divmod(np.arange(h * w), w))
    inside = (y >= 5) & (y < 11) & (x >= 5) & (x < 11)
    pos = np.stack([0.5 * x, 0.5 * y, np.where(inside, -7.0, 8.0)], -1)
    return np.ones(h * w), pos, np.broadcast_to([0.0, 0.0, 1.0], pos.shape), inside


def test_importance_cuts_a_cluster_straddling_a_depth_jump_along_its_normal():
    """The one cluster over a court and its roof is tilted (spread 15 m along its normal): its
    first cut is along the normal, so the floor and the roof become two clusters sharing the
    map's rectangle — the halves by power alone would each hold both layers and centre in the air."""
    wts, pos, nor, inside = _court()
    rects, labels = vsgl.importance_partition((16, 16), wts, 2, pos, nor)
    assert rects == [(0, 16, 0, 16), (0, 16, 0, 16)]
    assert np.array_equal(labels == labels[inside][0], inside)
    by_power = vsgl.importance_labels((16, 16), wts, 2)
    assert all(len(set(inside[by_power == c])) == 2 for c in (0, 1))      # both halves straddle
    vs = vsgl.generate(vsgl.RSM(pos, nor, np.full((256, 3), 0.5), np.zeros((256, 3)), 0.5, np.ones((256, 3)),
                                np.broadcast_to([0.0, 0.0, 1.0], (256, 3)), (16, 16)),
                       "importance", count=2)
    assert sorted(np.round(vs.origin[2] + vs.mean[:, 2], 6)) == [-7.0, 8.0]


def _fold(shape=(16, 16)):
    """A sunlit ground (columns 0–7, z = 0, normals up, power 10 a texel) folding over a house's
    wall at x = 0.8 (columns 8–15 up the wall, normals −x, power 0.03: the sun grazes it): one
    continuous surface, no jump in depth."""
    h, w = shape
    y, x = (v.astype(float) for v in np.divmod(np.arange(h * w), w))
    wall = x >= 8
    pos = np.stack([np.where(wall, 0.8, 0.1 * x), 0.1 * y, np.where(wall, 0.1 * (x - 7), 0.0)], -1)
    nor = np.where(wall[:, None], [-1.0, 0.0, 0.0], [0.0, 0.0, 1.0])
    return np.where(wall, 0.03, 10.0), pos, nor, wall


def test_visibility_levels_are_cut_at_folds():
    """Past the shading count the clusters are split folded ones first and between their faces
    (core/vsgl._fold_cut: the row or column whose sides' normals are most coherent, whatever
    their power): a folded cluster's viewpoint culls the walls behind its plane, and the wall's
    clusters carry too little power to be split for it (a sunlit house lit its own inside). At
    (2, 8) the shading level keeps a cluster over the fold, as the partition at 8 by power
    does; every visibility cluster lies on one face."""
    wts, pos, nor, wall = _fold()
    (_, coarse), (_, fine) = vsgl.importance_partitions((16, 16), wts, (2, 8), pos, nor)
    assert any(len(set(wall[coarse == c])) == 2 for c in np.unique(coarse))
    assert all(len(set(wall[fine == c])) == 1 for c in np.unique(fine))
    alone = vsgl.importance_partition((16, 16), wts, 8, pos, nor)[1]      # by power, as a shading level
    assert any(len(set(wall[alone == c])) == 2 for c in np.unique(alone))


def test_nested_partitions_refine_the_coarser_ones():
    """The visibility clusters (core/vsgl.generate_levels): partitions at ascending counts from one
    run of the splits. The first level is what :func:`importance_partition` gives at its count
    alone (the shading clusters do not depend on Shadow Points), and where nothing folds so is
    every level; every cluster of a finer level lies inside one cluster of each coarser level —
    also on the court, whose first cut is along the normal (clusters sharing a rectangle), and
    over a fold."""
    shape = (24, 20)
    rng = np.random.default_rng(11)
    wts = (rng.exponential(size=shape) * (rng.uniform(size=shape) > 0.2)).reshape(-1)
    y, x = np.divmod(np.arange(wts.size), shape[1])
    pos = np.stack([0.1 * x, 0.1 * y, np.where(x > 12, 3.0, 0.0)], -1)   # a step: layer cuts happen
    nor = np.broadcast_to([0.0, 0.0, 1.0], pos.shape)
    for args in ((wts, None, None), (wts, pos, nor), _court()[:3], _fold()[:3]):
        sh = (16, 16) if args[0].size == 256 else shape
        levels = vsgl.importance_partitions(sh, args[0], (2, 8, 32), args[1], args[2])
        for count, (rects, labels) in zip((2, 8, 32), levels):
            alone = vsgl.importance_partition(sh, args[0], count, args[1], args[2])
            if count == 2 or args[0] is wts:
                assert rects == alone[0] and np.array_equal(labels, alone[1])
        on = args[0] > 0
        for (_, coarse), (_, fine) in zip(levels, levels[1:]):
            parents = [set(coarse[on][fine[on] == f]) for f in np.unique(fine[on])]
            assert all(len(p) == 1 for p in parents)
    a, b = vsgl.generate_levels(plane_rsm(32), "importance", counts=(8, 32))
    assert len(a) == 8 and len(b) == 32
    np.testing.assert_allclose(a.power.sum(0), b.power.sum(0), rtol=1e-12)
    with pytest.raises(ValueError):
        vsgl.importance_partitions(shape, wts, (8, 2))


def test_a_steep_continuous_surface_is_not_cut_between_layers():
    """A staircase seen from above (16 steps of 1 m over 8 m, texels 0.5 m apart) has the same
    15 m depth range as the court under its roof and tilted clusters, but no gap in its depths
    reaches a quarter of their range (LAYER_GAP): every cluster stays a rectangle, while the
    court is cut. Its texels' footprint (core/vsgl.texel_footprints) is the 0.5 m between
    neighbours along a step (the fold test's coarse grid is where JUMP_STEPS decides)."""
    h = w = 16
    y, x = (v.astype(float) for v in np.divmod(np.arange(h * w), w))
    pos = np.stack([0.5 * x, 0.5 * y, 1.0 * x], -1)
    nor = np.broadcast_to([0.0, 0.0, 1.0], pos.shape)
    steps = vsgl.texel_footprints(pos, np.ones(h * w), (h, w))
    assert np.allclose(steps, 0.5)
    rects, labels = vsgl.importance_partition((h, w), np.ones(h * w), 8, pos, nor)
    assert len(set(rects)) == len(rects) == 8                  # no two clusters share a rectangle
    assert np.array_equal(labels, vsgl.rectangle_labels((h, w), rects))
    wts, court, up, _ = _court()
    rects, labels = vsgl.importance_partition((16, 16), wts, 8, court, up)
    assert not np.array_equal(labels, vsgl.rectangle_labels((16, 16), rects))     # the court is cut


def test_importance_on_a_flat_map_is_the_power_split():
    """Flat texels (any tilt of the plane, a translation 1e4 away, float32 positions) split by power
    alone: the tilt term vanishes, so the GLSL backend's float32 RSM keeps the power ties."""
    shape = (24, 40)
    rng = np.random.default_rng(3)
    wts = rng.exponential(size=shape).reshape(-1) * (rng.uniform(size=shape[0] * shape[1]) > 0.2)
    y, x = (v.astype(float) for v in np.divmod(np.arange(wts.size), shape[1]))
    frame = np.linalg.qr(rng.normal(size=(3, 3)))[0]
    pos = (np.stack([x, y, np.zeros_like(x)], -1) * 0.01) @ frame.T + 1e4
    nor = np.broadcast_to(frame[:, 2], pos.shape)
    want = vsgl.importance_rectangles(shape, wts, 50)
    assert vsgl.importance_partition(shape, wts, 50, pos, nor)[0] == want
    assert vsgl.importance_partition(shape, wts, 50, pos.astype(np.float32), nor.astype(np.float32))[0] == want


def test_two_vsgl_moments_against_direct_sums():
    rsm = plane_rsm(16, specular=0.2, alpha=0.05)
    out = vsgl.generate(rsm, "two", origin=np.zeros(3))
    comps = vsgl.vpl_components(rsm)
    for k, comp in enumerate((vsgl.DIFFUSE, vsgl.GLOSSY)):
        power, weight, axis, lobe = comps[comp]
        r = lobe if comp == vsgl.DIFFUSE else sg.banerjee_mean_length(lobe)
        w = weight / weight.sum()
        mu = (w[:, None] * rsm.position).sum(0)
        var = 0.5 * (w * ((rsm.position - mu) ** 2).sum(1)).sum()
        res = (w[:, None] * r[:, None] * axis).sum(0)
        i = np.flatnonzero(out.component == comp)[0]
        assert np.allclose(out.mean[i], mu, rtol=1e-12, atol=1e-12)
        assert out.variance[i] == pytest.approx(var, rel=1e-10)
        assert np.allclose(out.axis[i], res / np.linalg.norm(res), atol=1e-12)
        assert out.sharpness[i] == pytest.approx(sg.banerjee_sharpness(np.linalg.norm(res)), rel=1e-10)
        assert np.allclose(out.intensity[i], out.power[i] / (2 * np.pi * sg.sg_integral(out.sharpness[i])))


def test_hard_case_17_zero_power_rsm_gives_empty_set():
    rsm = plane_rsm(16, albedo=0.0, specular=0.0)
    out = vsgl.generate(rsm, "importance", count=32)
    assert len(out) == 0
    assert len(vsgl.generate(rsm, "two")) == 0


def test_hard_case_9_mirror_vpls_have_finite_sharpness():
    for alpha in (2.0 ** -31, 1e-3):
        rsm = plane_rsm(16, albedo=0.0, specular=1.0, alpha=alpha)
        out = vsgl.generate(rsm, "texels")
        assert np.all(np.isfinite(out.sharpness)) and np.all(out.sharpness <= 2.0 ** 41)
        assert np.all(out.sharpness > 1e3)


@pytest.mark.parametrize("clustering,kw", [("two", {}), ("tiles", {"level": 1}), ("importance", {"count": 12})])
def test_nan_texels_are_ignored(clustering, kw):
    """Texels with a NaN position, normal or flux (degenerate geometry) give the VSGLs of the same
    RSM with those texels marked invalid (and their values harmless), both components."""
    base = plane_rsm(8, specular=0.3)
    broken = {3: "position", 20: "normal", 41: "flux"}
    arrays = {name: getattr(base, name).copy() for name in ("position", "normal", "flux")}
    clean = {name: a.copy() for name, a in arrays.items()}
    valid = np.ones(base.n_texels, bool)
    for texel, name in broken.items():
        arrays[name][texel] = np.nan
        valid[texel] = False

    def rsm(a, v):
        return vsgl.RSM(a["position"], a["normal"], base.albedo, base.specular, base.alpha, a["flux"],
                        base.to_light, base.shape, v)
    got = vsgl.generate(rsm(arrays, None), clustering, **kw)
    want = vsgl.generate(rsm(clean, valid), clustering, **kw)
    assert len(want) > 0 and set(want.component) == {vsgl.DIFFUSE, vsgl.GLOSSY}
    assert np.allclose(got.origin, want.origin, rtol=0, atol=1e-12)
    for name in ("mean", "variance", "axis", "sharpness", "power", "texels", "lift", "normal", "covariance", "grid"):
        assert np.allclose(getattr(got, name), getattr(want, name), rtol=1e-12, atol=1e-12), name


def test_toksvig_map_is_selectable():
    rsm = plane_rsm(16, specular=0.5, alpha=0.1)
    a = vsgl.generate(rsm, "two", mean_length_map="toksvig")
    b = vsgl.generate(rsm, "two")
    assert np.all(np.isfinite(a.sharpness)) and not np.allclose(a.sharpness, b.sharpness)
    assert np.allclose(normalize(a.axis), normalize(b.axis), atol=1e-2)
