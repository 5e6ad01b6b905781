"""SG / vMF closed forms against float64 quadrature and the hard cases of vsgl-math.md §8."""
import numpy as np
import pytest

from vsgl_addon.core import sg
from vsgl_addon.core.numerics import SHARPNESS_MAX, dot, normalize
from vsgl_addon.core.reference import integrate

RNG = np.random.default_rng(7)


def rand_dir(n=None):
    return normalize(RNG.normal(size=(3,) if n is None else (n, 3)))


def rotate_towards(axis, angle):
    """A unit vector at ``angle`` from ``axis``."""
    t = normalize(np.cross(axis, [0.3, 0.5, 0.7]))
    return np.cos(angle) * axis + np.sin(angle) * t


def test_eval_stable_form_float32_sharp_lobe():
    # vsgl-math.md §3.1 [CHECK]: angle 3e-4 rad, η = 1e7 → 0.6376 (naive float32 gives 0.551)
    axis = np.array([0.0, 0.0, 1.0])
    om = rotate_towards(axis, 3e-4)
    ref = np.exp(1e7 * (np.cos(3e-4) - 1.0))
    got = sg.sg_eval(om.astype(np.float32), axis.astype(np.float32), np.float32(1e7))
    assert abs(got - ref) < 2e-3 and abs(ref - 0.6376) < 1e-4


@pytest.mark.parametrize("eta", [0.0, 1e-30, 1e-8, 1e-3, 0.5, 1.0, 10.0, 1e3, 1e5])
def test_integral_against_quadrature(eta):
    axis = rand_dir()
    q = integrate(lambda w: sg.sg_eval(w, axis, eta), axis, width=1 / np.sqrt(max(eta, 1e-3)))
    assert sg.sg_integral(np.float64(eta)) == pytest.approx(q, rel=1e-9)


def test_integral_kappa_ladder_monotone_and_limits():
    # hard cases 3 and 4
    etas = np.array([0.0, 1e-30, 1e-12, 1e-8, 1e-4, 0.5, np.nextafter(0.5, 1), 2.0, 2.0 ** 41, 1e30])
    for dt in (np.float32, np.float64):
        i = sg.sg_integral(etas.astype(dt))
        assert np.all(np.isfinite(i)) and np.all(np.diff(i) <= 0)
        assert i[0] == pytest.approx(4 * np.pi, rel=1e-7)
        assert i[-2] == pytest.approx(2 * np.pi / 2.0 ** 41, rel=1e-6)
        assert i[-1] == i[-2]  # 1e30 is clamped to 2^41


def test_product_identical_axes_extreme_sharpness():
    # hard case 1
    xi = rand_dir()
    for dt in (np.float32, np.float64):
        ax, k, la = sg.sg_product(xi.astype(dt), dt(1e6), xi.astype(dt), dt(1e6))
        assert la == 0 and k == pytest.approx(2e6, rel=1e-6) and np.all(np.isfinite(ax))
    xi2 = rotate_towards(xi, 1e-4)
    truth = -1e6 * 1e6 * dot(xi - xi2, xi - xi2) / (np.linalg.norm(1e6 * xi + 1e6 * xi2) + 2e6)
    _, _, la32 = sg.sg_product(xi.astype(np.float32), np.float32(1e6), xi2.astype(np.float32),
                               np.float32(1e6))
    _, _, la64 = sg.sg_product(xi, 1e6, xi2, 1e6)
    assert la64 == pytest.approx(truth, rel=1e-12)
    assert la32 == pytest.approx(truth, rel=1e-3)


@pytest.mark.parametrize("eta", [1e-3, 1.0, 37.0])
def test_product_opposite_axes(eta):
    # hard case 2: κ = 0, finite axis, log a = −2η
    xi = rand_dir()
    for dt in (np.float32, np.float64):
        ax, k, la = sg.sg_product(xi.astype(dt), dt(eta), (-xi).astype(dt), dt(eta))
        assert np.all(np.isfinite(ax)) and abs(np.linalg.norm(ax) - 1) < 1e-6
        assert k == pytest.approx(0.0, abs=1e-5 * eta)
        assert la == pytest.approx(-2 * eta, rel=1e-6)
    assert sg.sg_clamped_cosine_integral(np.float64(0.3), np.float64(0.0)) == pytest.approx(1.0)


def test_product_float32_cancellation_cases():
    # vsgl-math.md §3.2 [CHECK]: naive κ − η1 − η2 gives 0; the stable form does not
    cases = [(1e6, 1.0, 1e-3), (2.0, 1e7, 0.05), (1e4, 1e4, 1e-3)]
    for e1, e2, ang in cases:
        a = np.array([0.0, 0.0, 1.0])
        b = rotate_towards(a, ang)
        _, _, la64 = sg.sg_product(a, e1, b, e2)
        _, _, la32 = sg.sg_product(a.astype(np.float32), np.float32(e1), b.astype(np.float32),
                                   np.float32(e2))
        assert la64 < 0 and la32 == pytest.approx(la64, rel=1e-3)


def test_product_integral_exact_and_approx_against_quadrature():
    for _ in range(12):
        a, b = rand_dir(), rand_dir()
        e1, e2 = 10 ** RNG.uniform(-2, 3), 10 ** RNG.uniform(-2, 3)
        ax, k, _ = sg.sg_product(a, e1, b, e2)
        q = integrate(lambda w: sg.sg_eval(w, a, e1) * sg.sg_eval(w, b, e2), ax,
                      width=1 / np.sqrt(max(k, 1e-3)), n_theta=300, n_phi=300)
        assert sg.sg_product_integral(a, e1, b, e2) == pytest.approx(q, rel=1e-7, abs=1e-300)
    # Iwasaki approximation: within 1 % once both lobes are sharp and close
    a = rand_dir()
    b = rotate_towards(a, 0.05)
    q = sg.sg_product_integral(a, 200.0, b, 300.0)
    assert sg.sg_approx_product_integral(a, 200.0, b, 300.0) == pytest.approx(q, rel=1e-2)


@pytest.mark.parametrize("eta", [0.1, 1.0, 10.0, 100.0, 3000.0])
def test_hemispherical_integrals_against_quadrature(eta):
    n = np.array([0.0, 0.0, 1.0])
    for z in (1.0, 0.5, 0.0, -0.5, -1.0):
        xi = rotate_towards(n, np.arccos(z)) if abs(z) < 1 else n * z
        q = integrate(lambda w: sg.sg_eval(w, xi, eta) * (w[:, 2] > 0), n, n_theta=400,
                      n_phi=600, splits=(np.pi / 2,))
        h = sg.sg_hemispherical_integral(np.float64(z), np.float64(eta))
        # measured worst case of the normalised form: 3.7e-3 at η = 10, z = ±0.5
        assert abs(h - q) / sg.sg_integral(eta) < 4e-3
        hv = sg.vmf_hemispherical_integral(np.float64(z), np.float64(eta))
        assert abs(hv - q / sg.sg_integral(eta)) < 4e-3
        if abs(z) == 1:
            assert h == pytest.approx(q, rel=1e-6)


# Accuracy reached by C_2024 against quadrature, stated in the README table.
CLAMPED_COSINE_TOL = [(0.01, 2e-5), (0.5, 2e-5), (2.0, 1e-3), (10.0, 1e-2)]


@pytest.mark.parametrize("eta,tol", CLAMPED_COSINE_TOL)
def test_clamped_cosine_against_quadrature(eta, tol):
    n = np.array([0.0, 0.0, 1.0])
    for z in (1.0, 0.7, 0.3, 0.0, -0.3):
        xi = rotate_towards(n, np.arccos(z))
        q = integrate(lambda w: sg.sg_eval(w, xi, eta) * np.maximum(w[:, 2], 0) / np.pi, n,
                      n_theta=400, n_phi=600, splits=(np.pi / 2,))
        c = sg.sg_clamped_cosine_integral(np.float64(z), np.float64(eta))
        assert c == pytest.approx(q, rel=tol)


def test_clamped_cosine_hard_case_15_positive_and_continuous():
    zs = np.array([1.0, 0.0, -1e-3, -0.3, -1.0])
    for eta in (0.01, 2.0, 10.0, 100.0, 1e4):
        for dt in (np.float32, np.float64):
            c = sg.sg_clamped_cosine_integral(zs.astype(dt), np.full(5, eta, dt))
            assert np.all(np.isfinite(c)) and np.all(c >= 0)
            # unbiased constraint: > 0 wherever e^{-η(1−z)}-sized values are representable
            if dt == np.float64 and eta <= 100:
                assert np.all(c > 0)
    lo = sg.sg_clamped_cosine_integral(np.linspace(-1, 1, 9), np.full(9, 0.5))
    hi = sg.sg_clamped_cosine_integral(np.linspace(-1, 1, 9), np.full(9, np.nextafter(0.5, 1)))
    assert np.max(np.abs(lo - hi) / lo) < 1e-6
    for f in (sg.clamped_cosine_pole, sg.clamped_cosine_antipole):
        assert abs(f(np.float64(0.5)) - f(np.nextafter(0.5, 1))) / f(np.float64(0.5)) < 1e-9


def _bisect_inverse(eta):
    lo, hi = 0.0, 1.0
    for _ in range(200):
        m = 0.5 * (lo + hi)
        lo, hi = (m, hi) if m * (3 - m * m) / ((1 - m) * (1 + m)) < eta else (lo, m)
    return lo


@pytest.mark.parametrize("eta", [1e-6, 0.5, 2.292504, 8.0, 16.0, 16.1, 100.0, 999.0, 1001.0, 1e4, 1e6])
def test_banerjee_inverse_stable_in_both_precisions(eta):
    # H10: float32 closed form gave round trip 1e4 → 4.1e3; the asymptote fixes it
    r = _bisect_inverse(eta)
    e64 = 1 - sg.banerjee_mean_length(np.float64(eta))
    e32 = 1 - np.float64(sg.banerjee_mean_length(np.float32(eta)))
    assert e64 == pytest.approx(1 - r, rel=1e-9)
    # float32 can only resolve 1 − r to an ulp of 1 (6e-8)
    assert e32 == pytest.approx(1 - r, rel=2e-5, abs=1.2e-7)
    if eta <= 1e5:
        back = sg.banerjee_sharpness(sg.banerjee_mean_length(np.float32(eta)))
        assert back == pytest.approx(eta, rel=1e-2 if eta < 1e4 else 0.2)


def test_banerjee_forward_clamps_and_lambert_constant():
    assert sg.banerjee_sharpness(np.float32(1.0)) == SHARPNESS_MAX
    assert np.isfinite(sg.banerjee_sharpness(np.float64(1 - 1e-17)))
    assert sg.LAMBERT_MEAN_LENGTH == pytest.approx(0.5749255543539332, rel=1e-12)
    assert sg.toksvig_sharpness(sg.toksvig_mean_length(np.float64(42.0))) == pytest.approx(42.0)
