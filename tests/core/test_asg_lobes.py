"""ASG toolbox (Xu et al. 2013; supplement Eq. 2) and reflection / VPL lobes."""
import numpy as np
import pytest

from vsgl_addon.core import asg, brdf, lobes, sg
from vsgl_addon.core.numerics import normalize, onb_duff
from vsgl_addon.core.reference import integrate

RNG = np.random.default_rng(3)


def frame(z):
    z = normalize(np.asarray(z, float))
    x, y = onb_duff(z)
    return x, y, z


@pytest.mark.parametrize("lam,mu", [(50.0, 50.0), (200.0, 30.0), (1000.0, 100.0)])
def test_asg_approx_integral_against_quadrature(lam, mu):
    x, y, z = frame(RNG.normal(size=3))
    q = integrate(lambda w: asg.asg_eval(w, x, y, z, lam, mu), z, width=1 / np.sqrt(mu))
    # Eq. 5 drops the smoothing term's curvature: error ≈ 1/(2·min(λ, μ))
    assert asg.asg_approx_integral(lam, mu) == pytest.approx(q, rel=1.5 / min(lam, mu))


@pytest.mark.parametrize("lam,mu,eta,angle", [(100.0, 100.0, 100.0, 0.0), (200.0, 40.0, 300.0, 0.05),
                                              (50.0, 500.0, 80.0, 0.1), (1e4, 100.0, 1e3, 0.02)])
def test_asg_sg_product_integral_against_quadrature(lam, mu, eta, angle):
    x, y, z = frame(RNG.normal(size=3))
    xi = normalize(z + angle * (0.6 * x + 0.8 * y))
    q = integrate(lambda w: asg.asg_eval(w, x, y, z, lam, mu) * sg.sg_eval(w, xi, eta), z,
                  width=1 / np.sqrt(min(mu, lam, eta)), n_theta=400, n_phi=400)
    got = asg.asg_sg_product_integral(x, y, z, lam, mu, xi, eta)
    assert got == pytest.approx(q, rel=0.05)


def test_asg_sg_isotropic_reduces_to_iwasaki():
    x, y, z = frame([0.2, -0.4, 0.9])
    for ang in (0.0, 0.01, 0.05):
        xi = normalize(z + ang * x)
        a = asg.asg_sg_product_integral(x, y, z, 150.0, 150.0, xi, 80.0)
        b = sg.sg_approx_product_integral(z, 300.0, xi, 80.0)
        assert a == pytest.approx(b, rel=1e-6 if ang == 0 else 2e-3)


def test_asg_asg_product_against_quadrature_and_single_lobe_limit():
    f1 = frame([0.1, 0.2, 1.0])
    f2 = frame(normalize(np.array([0.1, 0.2, 1.0]) + [0.05, 0.0, 0.0]))
    q = integrate(lambda w: asg.asg_eval(w, *f1, 300.0, 60.0) * asg.asg_eval(w, *f2, 100.0, 100.0),
                  f1[2], width=0.05, n_theta=400, n_phi=400)
    got = asg.asg_asg_product_integral(f1, (300.0, 60.0), f2, (100.0, 100.0))
    assert got == pytest.approx(q, rel=0.05)
    single = asg.asg_asg_product_integral(f1, (300.0, 60.0), f1, (0.0, 0.0))
    assert single == pytest.approx(asg.asg_approx_integral(300.0, 60.0), rel=1e-9)


def test_reflection_asg_frame_and_grazing_anisotropy():
    n = np.array([0.0, 0.0, 1.0])
    for theta in (0.0, 0.3, 1.0, 1.5, np.pi / 2 - 1e-6):
        v = np.array([np.sin(theta), 0.0, np.cos(theta)])
        (x, y, z), (lx, ly) = lobes.reflection_asg(n, v, 0.2)
        m = np.stack([x, y, z])
        assert np.allclose(m @ m.T, np.eye(3), atol=1e-9)                  # H15: defined at v = n
        assert np.allclose(z, [-v[0], 0, v[2]], atol=1e-9)
        lam_h = 0.5 * (2 / 0.2 ** 2 - 2)
        assert ly == pytest.approx(lam_h / 4)
        assert lx == pytest.approx(min(lam_h / (4 * max(np.cos(theta), 1e-7) ** 2), 2.0 ** 41))
        assert np.isfinite(lx)                                               # H16
    _, eta = lobes.reflection_sg(n, np.array([0.6, 0, 0.8]), 0.2)
    assert eta == pytest.approx((2 / 0.04 - 2) / (4 * 0.8))                  # Wang 2009 warp


def test_vpl_glossy_lobe_mirror_axis_and_hard_cases():
    n = np.array([[0.0, 0.0, 1.0]])
    to_light = normalize(np.array([[0.5, 0.0, 0.8]]))
    axis, eta = lobes.vpl_glossy_lobe(n, to_light, np.array([0.01]))
    assert np.allclose(axis, [[-to_light[0, 0], 0, to_light[0, 2]]], atol=1e-3)
    assert eta[0] == pytest.approx((2 / 1e-4 - 2) / (4 * 0.8 / np.linalg.norm([0.5, 0, 0.8])),
                                   rel=1e-2)
    # hard cases 9 and 18: mirror-like α and back-facing (normal-mapped) texels stay finite
    for alpha in (2.0 ** -31, 1e-3, 1.0):
        for tl in ([[0, 0, 1.0]], [[0.0, 0.6, -0.8]], [[1.0, 0, 0]]):
            for dt in (np.float32, np.float64):
                a, e = lobes.vpl_glossy_lobe(n.astype(dt), np.array(tl, dt), np.array([alpha], dt))
                assert np.all(np.isfinite(a)) and np.all(np.isfinite(e)) and 0 <= e[0] <= 2.0 ** 41


def test_dominant_visible_normal_below_horizon_is_finite_and_unit():
    w = normalize(np.array([[0.3, 0.1, -1e-3], [0.0, 0.0, -1.0], [1.0, 0.0, 0.0], [0.2, 0.3, 0.9]]))
    for dt in (np.float32, np.float64):
        m = lobes.dominant_visible_normal(w.astype(dt), dt(0.3))
        assert np.all(np.isfinite(m)) and np.allclose(np.linalg.norm(m, axis=-1), 1, atol=1e-6)


def test_brdf_cos_over_ndf_matches_its_definition():
    n = np.array([0.0, 0.0, 1.0])
    v = normalize(np.array([0.4, 0.1, 0.9]))
    l = normalize(np.array([-0.5, 0.2, 0.7]))
    for ndf in brdf.NDFS:
        a = 0.3
        h = normalize(v + l)
        want = brdf.specular_brdf(n, v, l, a, ndf) * l[2] / (brdf.ndf(h[2], a, ndf) / brdf.ndf_peak(a, ndf))
        assert brdf.brdf_cos_over_ndf(n, v, l, a, ndf) == pytest.approx(want, rel=1e-10)


@pytest.mark.parametrize("ndf", ["ggx", "phong"])
def test_ndf_normalisation(ndf):
    n = np.array([0.0, 0.0, 1.0])
    for a in (0.05, 0.3, 0.9):
        q = integrate(lambda w: brdf.ndf(w[:, 2], a, ndf) * np.maximum(w[:, 2], 0), n,
                      width=a / 4, n_theta=400, n_phi=64, splits=(np.pi / 2,))
        assert q == pytest.approx(1.0, rel=1e-4)
