"""Per-tile VSGL culling (core/culling.py): every bound holds against the shading kernel itself,
the selection keeps its budget, and a culled render differs from the full one by no more than
the stated bound ε·L_ref at any pixel."""
import numpy as np
import pytest

from vsgl_addon.core import culling, shading, synthetic, vsgl
from vsgl_addon.core.numerics import normalize, onb_duff
from vsgl_addon.core.shading import MODELS, GBuffer


def random_tile(rng, hard):
    """64 receivers of one tile and 32 VSGLs around them, at scales 10^-3..10^3: sharp and wide
    lobes, mirrors to rough, grazing and back-facing views; ``hard`` also puts VSGLs on
    receivers (a receiver at a VSGL's mean) and mixes roughness over 4 decades."""
    p, k = 64, 32
    scale = 10.0 ** rng.uniform(-3, 3)
    c = rng.normal(size=3) * scale
    x = c + rng.normal(size=(p, 3)) * scale * 10 ** rng.uniform(-3, 0)
    n0 = normalize(rng.normal(size=3))
    n = normalize(n0 + rng.normal(size=(p, 3)) * 10 ** rng.uniform(-3, 0.5))
    v = normalize(n0 * rng.uniform(-0.2, 1) + rng.normal(size=(p, 3)) * rng.uniform(0, 1))
    alpha = 10 ** rng.uniform(-4, 0, p) if hard else np.full(p, 10 ** rng.uniform(-0.7, 0))
    g = GBuffer(x, n, v, rng.uniform(0, 1, (p, 3)), rng.uniform(0, 1, (p, 3)), alpha)
    mu = c + rng.normal(size=(k, 3)) * scale * 10 ** rng.uniform(-2, 0.5, (k, 1))
    if hard:
        mu[:4] = x[:4] + rng.normal(size=(4, 3)) * scale * 1e-4
    var = (scale * 10 ** rng.uniform(-4, 0, k)) ** 2
    # flat clusters (the planar model's boxes) of random orientation, spread and aspect, some
    # with a little thickness
    nrm = normalize(rng.normal(size=(k, 3)))
    t, b = onb_duff(nrm)
    s1, s2 = var * rng.uniform(0.5, 1.5, k), var * 10 ** rng.uniform(-3, 0, k)
    sig = (s1[:, None, None] * t[:, :, None] * t[:, None, :] + s2[:, None, None] * b[:, :, None] * b[:, None, :]
           + (var * rng.uniform(0, 0.03, k))[:, None, None] * nrm[:, :, None] * nrm[:, None, :])
    cov = np.stack([sig[:, i, j] for i, j in vsgl.COVARIANCE_PAIRS], -1)
    vs = vsgl.VSGLSet(np.zeros(3), mu, var, normalize(rng.normal(size=(k, 3))), 10 ** rng.uniform(-3, 4, k),
                      rng.uniform(0, 1, (k, 3)), rng.integers(0, 2, k).astype(np.int8), np.ones(k),
                      variance_floor=(scale * 1e-6) ** 2, normal=nrm, covariance=cov)
    return g, vs


def kernel_radiance(g, vs, model, rough_cutoff=None):
    """max over pixels and channels of each VSGL's outgoing radiance, from the shading kernel."""
    floor = shading.variance_floor(vs, np.float64)
    wd, wg, _ = shading._chunk_kernel(model, "ggx", g.position, normalize(g.normal), normalize(g.view),
                                   np.clip(g.alpha, 2.0 ** -31, 1.0), vs.mean, vs.variance, floor,
                                   -vs.axis, vs.sharpness, vs.component == vsgl.DIFFUSE, rough_cutoff,
                                   box=shading.planar_boxes(vs, np.float64) if model == "planar" else None,
                                   spread=shading.planar_spread(vs, np.float64) if model == "planar" else None)
    j = vs.intensity
    rad = g.albedo[:, None, :] * wd[..., None] * j[None] + g.specular[:, None, :] * wg[..., None] * j[None]
    return rad.max(axis=(0, 2))


@pytest.mark.parametrize("hard", [False, True])
def test_bounds_hold_against_the_kernel_for_every_model(hard):
    rng = np.random.default_rng(11 if hard else 12)
    worst = {m: 0.0 for m in MODELS}
    for _ in range(60):
        g, vs = random_tile(rng, hard)
        stats = culling.tile_stats(g, vs.origin, np.zeros(len(g), np.int64), 1)
        for model in MODELS:
            for cutoff in (None, 0.25):
                b = culling.pair_bounds(stats, vs, shading.variance_floor(vs, np.float64), model,
                                        rough_cutoff=cutoff)[0]
                rad = kernel_radiance(g, vs, model, cutoff)
                assert np.all(rad <= b * (1 + 1e-9) + 1e-300), (model, cutoff, np.max(rad / b))
                ratio = np.divide(rad, b, out=np.zeros_like(rad), where=b > 0)
                worst[model] = max(worst[model], float(ratio.max()))
    print(worst)
    if not hard:
        # not vacuous: somewhere each bound is within a factor 3 of what the kernel reaches (with
        # 4 decades of roughness in one tile the bound follows the mirror pixel, so it is loose)
        assert min(worst.values()) > 0.3


def test_diffuse_eq3_bound_is_tight_for_a_vsgl_facing_a_small_tile():
    """A diffuse VSGL straight above a 1 mm tile facing it: Eq. 3 at d ≫ σ is 2J·G(ω_c)·cos/(π d²)
    ... and the bound min(4/σ², 2/d²)/π·e^{η(cos θ₀−1)}·cos⁺ reaches it within 1 %."""
    x = np.array([[0.0, 0.0, 0.0], [1e-3, 0.0, 0.0]])
    g = GBuffer(x, [[0, 0, 1.0]] * 2, [[0, 0, 1.0]] * 2, [[1, 1, 1.0]] * 2, [[0, 0, 0.0]] * 2, [1.0, 1.0])
    vs = vsgl.VSGLSet(np.zeros(3), np.array([[0.0, 0.0, 2.0]]), np.array([1e-4]), np.array([[0, 0, -1.0]]),
                      np.array([2.29]), np.ones((1, 3)), np.array([vsgl.DIFFUSE], np.int8), np.array([1]))
    stats = culling.tile_stats(g, vs.origin, np.zeros(2, np.int64), 1)
    b = culling.pair_bounds(stats, vs, 0.0, "pg2015")[0, 0]
    rad = kernel_radiance(g, vs, "pg2015")[0]
    assert rad <= b <= 1.01 * rad


def test_vsgl_behind_the_tile_is_bounded_to_nothing_in_diffuse():
    """Receivers facing +z, a diffuse VSGL below them emitting downwards: Eq. 3 is exactly 0 and
    so is its bound (no specular), so even ε = 0 culls it."""
    g = GBuffer([[0, 0, 0.0], [0.1, 0, 0]], [[0, 0, 1.0]] * 2, [[0, 0, 1.0]] * 2, [[1, 1, 1.0]] * 2,
                [[0, 0, 0.0]] * 2, [0.5, 0.5])
    vs = vsgl.VSGLSet(np.zeros(3), np.array([[0.0, 0.0, -1.0]]), np.array([1e-3]), np.array([[0, 0, -1.0]]),
                      np.array([2.29]), np.ones((1, 3)), np.array([vsgl.DIFFUSE], np.int8), np.array([1]))
    stats = culling.tile_stats(g, vs.origin, np.zeros(2, np.int64), 1)
    assert culling.pair_bounds(stats, vs, 0.0, "pg2015")[0, 0] == 0.0


def test_select_drops_whole_buckets_within_the_budget_in_any_order():
    b = np.array([[0.0, 1.0, 1.0, 5.0, 2.0, 1.0 + 1e-9]])
    keep, err = culling.select(b, 3.2)
    # 0, then the bucket of 1 (three entries, 3.0 together); 2 would exceed the budget
    assert keep.tolist() == [[False, False, False, True, True, False]]
    assert err[0] == pytest.approx(3.0 + 1e-9)
    perm = np.array([3, 0, 5, 2, 4, 1])
    keep_p, err_p = culling.select(b[:, perm], 3.2)
    assert np.array_equal(keep_p, keep[:, perm]) and err_p[0] == err[0]
    assert culling.select(b, 0.0)[0].tolist() == [[False, True, True, True, True, True]]
    assert culling.select(np.array([[np.inf, 1.0]]), 1e300)[0].tolist() == [[True, False]]


def test_sample_pixels_are_cell_centres_inside_the_image():
    idx = culling.sample_pixels(50, 7)
    assert idx.size == 32 * 7 and idx.min() >= 0 and idx.max() < 50 * 7
    assert len(np.unique(idx)) == idx.size


def wall_floor(w=48, h=32, offset=(0.0, 0.0, 0.0), count=64):
    quads, light, cam = synthetic.wall_and_floor(offset=offset)
    rsm = synthetic.spot_rsm(quads, light[0], light[1], light[2], 32, light[3])
    gb = synthetic.camera_gbuffer(quads, cam[0], cam[1], cam[2], w, h)
    return gb, vsgl.generate(rsm, "importance", count=count)


@pytest.mark.parametrize("model", MODELS)
def test_culled_shading_is_within_the_stated_bound(model):
    w, h = 128, 80
    gb, vs = wall_floor(w, h)
    full = shading.shade(gb, vs, model, dtype=np.float64).total
    floor = shading.variance_floor(vs, np.float64)
    for eps in (0.0, 0.02, 0.2):
        tc = culling.cull(gb, w, h, vs, floor, model, eps, shading.shade)
        culled = shading.shade(gb, vs, model, dtype=np.float64, cull=tc).total
        err = np.abs(culled - full).max(-1)
        per_pixel = tc.error_bound[tc.tile_of_pixel()]
        assert np.all(err <= per_pixel * (1 + 1e-9) + 1e-12 * np.abs(full).max())
        assert tc.error_bound.max() <= eps * tc.reference * (1 + 1e-12)
        assert np.isfinite(culled).all()
        if eps == 0.2 and model == "pg2015":
            assert tc.kept_fraction < 0.9          # it does save work on this scene
    assert tc.reference > 0


def test_culling_is_deterministic_and_translation_invariant():
    w, h = 40, 24
    a, vs_a = wall_floor(w, h)
    b, vs_b = wall_floor(w, h, offset=(1e4, -1e4, 1e4))
    run = lambda g, vs: culling.cull(g, w, h, vs, shading.variance_floor(vs, np.float64), "pg2015", 0.05,
                                     shading.shade)
    t1, t2 = run(a, vs_a), run(a, vs_a)
    assert np.array_equal(t1.keep, t2.keep) and np.array_equal(t1.error_bound, t2.error_bound)
    far = run(b, vs_b)
    assert (far.keep != t1.keep).mean() < 0.01
    assert far.kept_fraction == pytest.approx(t1.kept_fraction, abs=0.01)


def test_zero_power_and_empty_inputs_cull_everything_without_nan():
    w, h = 32, 16
    gb, vs = wall_floor(w, h)
    dark = vs.scaled(0.0)
    tc = culling.cull(gb, w, h, dark, shading.variance_floor(dark, np.float64), "pg2015", 0.01, shading.shade)
    assert not tc.keep.any() and tc.reference == 0.0
    out = shading.shade(gb, dark, cull=tc)
    assert np.isfinite(out.total).all() and not out.total.any()
    gb.valid = np.zeros(len(gb), bool)                 # nothing covered
    tc = culling.cull(gb, w, h, vs, 0.0, "pg2015", 0.01, shading.shade)
    assert tc.kept_fraction == 0.0 and not tc.keep.any()


def test_mask_words_round_trip():
    keep = np.random.default_rng(3).random((5, 130)) < 0.4
    words = culling.mask_words(keep)
    assert words.shape == (5, 3, 4) and words.max() < 2 ** 16
    bits = ((words.astype(np.uint32)[..., None] >> np.arange(16, dtype=np.uint32)) & 1).reshape(5, -1)
    assert np.array_equal(bits[:, :130].astype(bool), keep) and not bits[:, 130:].any()


def test_glossy_coefficient_bound_covers_mirrors_at_grazing_view():
    """``f·cos/(D/D_peak)`` of the ASG/SG models over light directions, and the sg2024 peak
    ``1/(4πα² max(n·v, 1e-6))``, never exceed the bound — down to α = 1e-9 at n·v = 1e-9, where
    ``s(n·v) ≈ α`` lies far below the sg2024 floor (so n·v must not be floored in ``s``)."""
    from vsgl_addon.core import brdf
    n = np.array([0.0, 0.0, 1.0])
    t = np.linspace(0.0, 0.5 * np.pi, 200)
    lights = np.stack([np.sin(t), np.zeros_like(t), np.cos(t)], -1)
    for alpha in (1e-9, 1e-4, 0.05, 0.5, 1.0):
        for nv in (1e-9, 1e-6, 1e-3, 0.3, 1.0):
            v = np.array([np.sqrt(1.0 - nv * nv), 0.0, nv])
            coef = brdf.brdf_cos_over_ndf(n, v, lights, alpha).max()
            peak_2024 = 1.0 / (4.0 * np.pi * alpha * alpha * max(nv, 1e-6))
            bound = culling.glossy_coefficient_bound(np.array(alpha), np.array(nv))
            assert coef <= bound * (1 + 1e-12) and peak_2024 <= bound * (1 + 1e-12), (alpha, nv)
