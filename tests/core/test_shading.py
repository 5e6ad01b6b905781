"""Shading against quadrature and the brute-force VPL sum; hard cases of vsgl-math.md §8."""
import tracemalloc

import numpy as np
import pytest

from vsgl_addon.core import brdf, metrics, reference, sg, shading, synthetic, vsgl
from vsgl_addon.core.numerics import normalize
from vsgl_addon.core.shading import GBuffer, MODELS

F64 = np.float64


def single_vsgl(mu, var, emit_axis, eta=50.0, power=1.0, comp=vsgl.GLOSSY):
    return vsgl.VSGLSet(np.zeros(3), np.atleast_2d(mu).astype(float), np.array([var], float),
                        normalize(np.atleast_2d(emit_axis).astype(float)), np.array([eta], float),
                        np.full((1, 3), power), np.array([comp], np.int8), np.array([1]))


def pixel(n=(0, 0, 1.0), v=(0, 0, 1.0), alpha=0.3, albedo=1.0, spec=1.0, pos=(0, 0, 0.0)):
    return GBuffer([pos], [normalize(np.array(n, float))], [normalize(np.array(v, float))],
                   [[albedo] * 3], [[spec] * 3], [alpha])


def test_single_vpl_brute_force_is_the_analytic_lambert_pair():
    rsm = vsgl.RSM([[0, 0, 0.0]], [[0, 0, 1.0]], [[1, 1, 1.0]], [[0, 0, 0.0]], 0.5, [[1, 1, 1.0]],
                   [[0, 0, 1.0]], (1, 1))
    ref = reference.vpl_brute_force(pixel(n=(0, 0, -1), pos=(0, 0, 2.0), spec=0.0), rsm)
    assert ref.diffuse[0, 0] == pytest.approx(1 / np.pi / np.pi / 4, rel=1e-12)


def test_hard_case_6_zero_variance_is_the_vmf_point_light():
    # L = ρ/π · Φ e(−ω_c) · cos / d²: checks 2π, I(η), σ², J normalisations at once. The emission
    # e of a coherent diffuse cluster is the exact Lambert lobe cos⁺/π in every model (Eq. 3 and
    # the SG-light amplitude, sg.lambert_cluster_emission), not its vMF(n, 2.2925) stand-in
    for dt in (np.float32, F64):
        vs = single_vsgl([0, 0, 0.0], 0.0, [0.3, 0, 1.0], eta=sg.LAMBERT_VMF_SHARPNESS, comp=vsgl.DIFFUSE)
        for model in MODELS:
            out = shading.shade(pixel(n=(0, 0.2, -1), pos=(0.5, 0, 2.0), spec=0.0), vs, model, dtype=dt)
            wc = normalize(np.array([-0.5, 0, -2.0]))
            axis = normalize(np.array([0.3, 0, 1.0]))
            emission = max(0.0, -wc @ axis) / np.pi
            cos = max(0, normalize(np.array([0, 0.2, -1])) @ wc)
            want = emission * cos / (np.pi * (0.25 + 4.0))
            assert out.diffuse[0, 0] == pytest.approx(want, rel=1e-4 if model != "pg2015" else 1e-3)


def test_hard_case_19_far_field_energy_ratio():
    # diffuse emitter plane (64² texels), receiver ≥ 20σ on the axis: VSGL / VPL sum ≈ 1
    quads = [synthetic.Quad((-0.5, -0.5, 0.0), (1.0, 0, 0), (0, 1.0, 0), albedo=(1, 1, 1))]
    rsm = synthetic.spot_rsm(quads, (0, 0, 1.0), (0, 0, -1.0), np.radians(53.13), 64, (1, 1, 1))
    vs = vsgl.generate(rsm, "two")
    sigma = np.sqrt(vs.variance[0])
    gb = pixel(n=(0, 0, -1), pos=(0, 0, 25 * sigma), spec=0.0)
    # the coplanar cluster's exact Lambert emission: no overshoot along the normal (its vMF
    # stand-in gave 1.158 here, sg.lambert_cluster_emission)
    for model in ("pg2015", "sg2024"):
        ratio = shading.shade(gb, vs, model, dtype=F64).diffuse[0, 0] \
            / reference.vpl_brute_force(gb, rsm).diffuse[0, 0]
        assert ratio == pytest.approx(1.0, abs=0.01)


def _exact_glossy(vs, gb, ndf="ggx"):
    """∫ f_s cos L_i dω of the VSGL's own incident lobe (§4.1) by quadrature."""
    mu, var, eta = vs.mean[0], vs.variance[0], vs.sharpness[0]
    x = gb.position[0]
    d2 = float((mu - x) @ (mu - x))
    wc = (mu - x) / np.sqrt(d2)
    e = vs.intensity[0, 0] / var
    axis, kap, _ = sg.sg_product(-vs.axis[0], eta, wc, d2 / var)
    n, v, a = gb.normal[0], gb.view[0], gb.alpha[0]

    def f(om):
        return (brdf.specular_brdf(n, v, om, a, ndf) * np.maximum(om @ n, 0) * e
                * sg.sg_eval(om, -vs.axis[0], eta) * sg.sg_eval(om, wc, d2 / var))
    return reference.integrate(f, axis, width=1 / np.sqrt(max(kap, 1e-3)), n_theta=300, n_phi=300)


# Worst receiver error against quadrature, relative to the mirror-configuration value, over view
# angles ≤ 57°, roughness 0.1–0.6, light offsets 0–0.2 rad and σ/d 0.025–0.15 (measured).
# A VSGL without a covariance is a ball under the planar model too (tests/core/test_planar.py
# measures its boxes).
GLOSSY_TOL = {"pg2015": 0.45, "sg": 0.45, "asg-asg": 0.45, "sg2024": 0.45, "planar": 0.45}
MIRROR_BAND = {"pg2015": (0.95, 1.3), "sg": (0.95, 1.3), "asg-asg": (0.95, 1.3), "sg2024": (0.9, 1.3),
               "planar": (0.95, 1.3)}


@pytest.mark.parametrize("model", MODELS)
def test_glossy_receivers_against_quadrature(model):
    n = np.array([0, 0, 1.0])
    for tv in (0.2, 0.6, 1.0):
        v = np.array([np.sin(tv), 0, np.cos(tv)])
        for rough in (0.1, 0.3, 0.6):
            for sigma in (0.05, 0.3):
                vals = []
                for off in (0.0, 0.05, 0.2):
                    ang = np.arctan2(-v[0], v[2]) + off
                    wc = normalize(np.array([np.sin(ang), 0.3 * off, np.cos(ang)]))
                    vs = single_vsgl(2.0 * wc, sigma ** 2, -wc)
                    gb = pixel(n, v, brdf.ggx_alpha(rough), albedo=0.0)
                    got = shading.shade(gb, vs, model, dtype=F64).glossy[0, 0]
                    vals.append((got, _exact_glossy(vs, gb)))
                peak = vals[0][1]
                lo, hi = MIRROR_BAND[model]
                assert lo <= vals[0][0] / peak <= hi
                for got, want in vals:
                    assert abs(got - want) <= GLOSSY_TOL[model] * peak


@pytest.fixture(scope="module")
def scene():
    quads, light, cam = synthetic.wall_and_floor()
    rsm = synthetic.spot_rsm(quads, light[0], light[1], light[2], 16, light[3])
    gb = synthetic.camera_gbuffer(quads, cam[0], cam[1], cam[2], 32, 20)
    return rsm, gb, reference.vpl_brute_force(gb, rsm)


@pytest.mark.parametrize("model", ["pg2015", "asg-asg", "sg2024", "planar"])
def test_converges_to_brute_force_as_clusters_shrink(scene, model):
    rsm, gb, ref = scene
    floor = gb.valid & (gb.normal[:, 2] > 0.5)     # receivers off the emitter plane of the wall
    err = []
    for clustering, kw in (("two", {}), ("texels", {})):
        out = shading.shade(gb, vsgl.generate(rsm, clustering, **kw), model, dtype=F64)
        err.append(metrics.relmse(out.total[floor], ref.total[floor]))
    assert err[1] < 0.5 * err[0]
    assert err[1] < (0.02 if model == "sg2024" else 0.05)


def test_isotropic_sg_receiver_fails_where_the_asg_does_not(scene):
    """Supplement Fig. 1(a) vs (c): with point-like VSGLs on a glossy floor seen at grazing angles,
    the isotropic reflection SG is far worse than the paper's ASG lobe."""
    rsm, gb, ref = scene
    floor = gb.valid & (gb.normal[:, 2] > 0.5)
    vs = vsgl.generate(rsm, "texels")
    err = {m: metrics.relmse(shading.shade(gb, vs, m, dtype=F64).glossy[floor], ref.glossy[floor])
           for m in ("sg", "pg2015")}
    assert err["sg"] > 3 * err["pg2015"]


@pytest.mark.parametrize("model", MODELS)
def test_float32_agrees_with_float64(scene, model):
    rsm, gb, _ = scene
    vs = vsgl.generate(rsm, "tiles", level=2)
    a = shading.shade(gb, vs, model, dtype=np.float32)
    b = shading.shade(gb, vs, model, dtype=F64)
    assert a.total.dtype == np.float32
    assert metrics.relative_l2(a.total, b.total) < 1e-4


@pytest.mark.parametrize("model", MODELS)
@pytest.mark.parametrize("dt", [np.float32, F64])
def test_hard_case_21_translation_rotation_invariance(model, dt):
    rng = np.random.default_rng(11)
    q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    results = []
    for offset, rot in ((np.zeros(3), np.eye(3)), (np.full(3, 1e4), np.eye(3)), (np.array([3e3, -1e4, 7e3]), q)):
        quads, light, cam = synthetic.wall_and_floor()
        tq = [synthetic.Quad(rot @ np.asarray(s.corner) + offset, rot @ np.asarray(s.edge_u, float),
                             rot @ np.asarray(s.edge_v, float), s.albedo, s.specular, s.roughness)
              for s in quads]
        rsm = synthetic.spot_rsm(tq, rot @ light[0] + offset, rot @ light[1], light[2], 16, light[3])
        gb = synthetic.camera_gbuffer(tq, rot @ cam[0] + offset, rot @ cam[1], cam[2], 24, 16)
        # camera "up" follows the rotation only approximately; compare the pixel sums per surface
        out = shading.shade(gb, vsgl.generate(rsm, "tiles", level=2), model, dtype=dt)
        results.append((out.total.sum(0), np.sort(out.total.sum(1))))
    base = results[0]
    for r in results[1:2]:
        assert np.allclose(r[1], base[1], rtol=1e-3, atol=1e-6)            # same image at 1e4
    for r in results[2:]:
        assert np.allclose(r[0], base[0], rtol=5e-2)                        # rotated: same energy


def test_linearity_in_power(scene):
    rsm, gb, _ = scene
    vs = vsgl.generate(rsm, "tiles", level=2)
    a = shading.shade(gb, vs, dtype=F64).total
    b = shading.shade(gb, vs.scaled(3.0), dtype=F64).total
    assert np.allclose(b, 3 * a, rtol=1e-12)


def test_chunk_size_does_not_change_the_result_and_memory_is_bounded(scene):
    rsm, gb, _ = scene
    vs = vsgl.generate(rsm, "texels")
    a = shading.shade(gb, vs, dtype=F64, chunk_pairs=1 << 12).total
    b = shading.shade(gb, vs, dtype=F64, chunk_pairs=1 << 16).total
    assert np.allclose(a, b, rtol=1e-12, atol=0)
    big = GBuffer(np.tile(gb.position, (8, 1)), np.tile(gb.normal, (8, 1)), np.tile(gb.view, (8, 1)),
                  np.tile(gb.albedo, (8, 1)), np.tile(gb.specular, (8, 1)), np.tile(gb.alpha, 8),
                  np.tile(gb.valid, 8))
    peaks = []
    for g in (gb, big):
        tracemalloc.start()
        shading.shade(g, vs, dtype=np.float32, chunk_pairs=1 << 14)
        peaks.append(tracemalloc.get_traced_memory()[1] - 32 * len(g))   # minus the O(P) outputs
        tracemalloc.stop()
    assert peaks[1] < 1.5 * peaks[0]       # 8× the pixels, same O(chunk) working set


def test_cancel_between_chunks(scene):
    rsm, gb, _ = scene
    with pytest.raises(shading.Cancelled):
        shading.shade(gb, vsgl.generate(rsm, "two"), should_stop=lambda: True)


HARD_VIEWS = [1e-2, 1e-4, 1e-7, 0.0, -1e-3]


@pytest.mark.parametrize("model", MODELS)
@pytest.mark.parametrize("dt", [np.float32, F64])
def test_hard_cases_stay_finite(model, dt):
    n = np.array([0, 0, 1.0])
    pix = []
    for wz in HARD_VIEWS:                                                     # case 11
        pix.append(((0, 0, 0), n, (np.sqrt(1 - wz * wz), 0, wz), 0.3))
    pix.append(((0, 0, 0), n, n, 0.3))                                        # case 14: v = n
    pix.append(((0, 0, 0), n, (0.6, 0, 0.8), 2.0 ** -31))                     # case 10: α → 0
    pix.append(((0, 0, 0), n, (0.6, 0, 0.8), 1.0))                            # case 10: α = 1
    pix.append(((0, 0, 1.0), n, (0.6, 0, 0.8), 0.3))                          # case 7: d = 0
    pix.append(((0, 0, 1.0 - 1e-20), n, (0.6, 0, 0.8), 0.3))                  # d = 1e-20
    pix.append(((0, 0, 0.9), n, (0.6, 0, 0.8), 0.3))                          # case 8: d < σ
    pos, nrm, view, alpha = (np.array(c, float) for c in zip(*pix))
    gb = GBuffer(pos, nrm, normalize(view), np.ones((len(pix), 3)), np.ones((len(pix), 3)), alpha)
    sets = [single_vsgl([0, 0, 1.0], 0.04, [0, 0, -1.0]),                     # ordinary
            single_vsgl([0, 0, 1.0], 0.0, [0, 0, -1.0], eta=2.0 ** 41),        # case 6 + mirror
            single_vsgl([0, 0, 1.0], 1e6, [0, 0, -1.0], eta=1e-6)]            # case 12: κ → 0
    for vs in sets:
        out = shading.shade(gb, vs, model, dtype=dt)
        assert np.all(np.isfinite(out.diffuse)) and np.all(np.isfinite(out.glossy))
        assert np.all(out.diffuse >= 0) and np.all(out.glossy >= 0)
        assert np.all(out.glossy[3:5] == 0)                                   # no glossy below the horizon
    # case 8: smooth as the receiver approaches the mean from inside the cluster
    near = [shading.shade(pixel(pos=(0, 0, 1 - d), spec=0.0), sets[0], model, dtype=F64).diffuse[0, 0]
            for d in (1e-3, 1e-5, 1e-7)]
    assert np.allclose(near, near[-1], rtol=1e-2)


def test_hard_case_10_fully_rough_filtered_pdf_is_uniform():
    from vsgl_addon.core.shading import ndf_filter
    fxx, fyy, fxy = ndf_filter(np.array(1e30), np.array(1e30), np.array(0.1), np.array(0.3),
                               np.array(0.3), np.array(0.0), np.array(0.36))
    assert fxx == pytest.approx(1.0) and fyy == pytest.approx(1.0) and fxy == 0


def test_hard_case_13_anisotropic_determinant_cross_term():
    from vsgl_addon.core.shading import ndf_filter
    bx, by, s2 = 0.01, 0.5, 0.2
    w = normalize(np.array([0.6, 0.3, 0.4]))
    wxy = np.hypot(w[0], w[1])
    vx, vy = w[0] / wxy, w[1] / wxy
    rot = np.array([[vx, -vy], [vy, vx]])
    j = rot @ np.diag([0.5, 0.5 / w[2]])
    m = j @ j.T
    a = np.diag([bx, by]) + 2 * s2 * m
    want = a @ np.linalg.inv(np.eye(2) + a)
    fxx, fyy, fxy = ndf_filter(bx, by, s2, m[0, 0], m[1, 1], m[0, 1], 4 * np.linalg.det(m))
    assert np.allclose([[fxx, fxy], [fxy, fyy]], want, rtol=1e-12)


def test_background_pixels_and_empty_sets_are_zero(scene):
    rsm, gb, _ = scene
    out = shading.shade(gb, vsgl.generate(rsm, "two"))
    assert np.all(out.total[~gb.valid] == 0)
    empty = shading.shade(gb, vsgl.empty_set())
    assert np.all(empty.total == 0)


@pytest.mark.parametrize("model", MODELS)
def test_near_mirror_receivers_reach_the_mirror_limit(model):
    """α → 2^-31: the glossy term tends to the incident radiance at the mirror direction,
    L_i(r) = (J/σ²)·G(r; −ξ_e, η)·G(r; ω_c, d²/σ²), at any view angle — the 2^41 bandwidth clamps
    must not leak into the result (lobes.reflection_cap_ratio; 10^10 too bright without it)."""
    from vsgl_addon.core.numerics import reflect
    n = np.array([0.0, 0.0, 1.0])
    for nv in (0.7, 0.05, 1e-4):
        tv = np.arccos(nv)
        v = np.array([np.sin(tv), 0.0, nv])
        r = reflect(v, n)
        sigma = 0.1
        vs = single_vsgl(2.0 * r, sigma ** 2, -r)
        li = vs.intensity[0, 0] / sigma ** 2   # both SGs peak at r
        for alpha in (1e-7, 2.0 ** -31) if nv < 1e-3 else (1e-5, 1e-7, 2.0 ** -31):
            got = shading.shade(pixel(n, v, alpha, albedo=0.0), vs, model, dtype=F64).glossy[0, 0]
            assert got == pytest.approx(li, rel=0.01), (nv, alpha, got / li)


def test_rough_receiver_shortcut_against_quadrature():
    """The shortcut f(v, ξ_m)·cos·a·I(κ) on rough receivers (roughness 0.8–1): within 6 % of the
    quadrature of the VSGL's incident lobe for σ/d ≤ 0.15 (measured worst 4.5 %; 15 % at roughness
    0.6, where the ASG path itself is 8 % off), and used only at or above the cutoff. The exact ASG
    path at roughness 1 (α = 1: zero bandwidths) is checked too."""
    n = np.array([0, 0, 1.0])
    worst = 0.0
    for tv in (0.2, 0.6, 1.0):
        v = np.array([np.sin(tv), 0, np.cos(tv)])
        for rough in (0.8, 1.0):
            for sigma in (0.05, 0.3):
                for off in (0.0, 0.2, 0.5):
                    ang = np.arctan2(-v[0], v[2]) + off
                    wc = normalize(np.array([np.sin(ang), 0.0, np.cos(ang)]))
                    vs = single_vsgl(2.0 * wc, sigma ** 2, -wc)
                    gb = pixel(n, v, brdf.ggx_alpha(rough), albedo=0.0)
                    got = shading.shade(gb, vs, "pg2015", dtype=F64, rough_cutoff=0.6).glossy[0, 0]
                    want = _exact_glossy(vs, gb)
                    worst = max(worst, abs(got / want - 1.0))
                    if rough == 1.0 and off == 0.0:
                        exact = shading.shade(gb, vs, "pg2015", dtype=F64).glossy[0, 0]
                        assert exact == pytest.approx(want, rel=0.05)
    assert worst < 0.06, worst
    # below the cutoff nothing changes
    gb = pixel(n, np.array([0.3, 0, 0.95]), brdf.ggx_alpha(0.3), albedo=0.0)
    vs = single_vsgl(normalize(np.array([-0.3, 0, 0.95])) * 2.0, 0.01, -normalize(np.array([-0.3, 0, 0.95])))
    a = shading.shade(gb, vs, "pg2015", dtype=F64).glossy
    b = shading.shade(gb, vs, "pg2015", dtype=F64, rough_cutoff=0.6).glossy
    assert np.array_equal(a, b)
