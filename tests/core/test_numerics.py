import math

import numpy as np
import pytest

from vsgl_addon.core import numerics as N


def test_erfc_relative_error_everywhere_against_stdlib():
    x = np.linspace(-6.0, 26.0, 40001)
    ref = np.array([math.erfc(v) for v in x])
    got = N.erfc(x)
    ok = ref > 1e-300
    assert np.max(np.abs(got[ok] - ref[ok]) / ref[ok]) < 1.2e-7


def test_erf_precise_near_zero_and_float32():
    x = np.array([1e-30, 1e-12, 1e-5, 0.3, 0.49999, 0.5, 0.50001, 1.0, 3.9, 4.0, 10.0])
    ref = np.array([math.erf(v) for v in x])
    assert np.max(np.abs(N.erf(x) - ref) / ref) < 2.5e-7
    got32 = N.erf(x.astype(np.float32))
    assert got32.dtype == np.float32
    assert np.max(np.abs(got32 - ref) / ref) < 1e-6


@pytest.mark.parametrize("dtype", [np.float32, np.float64])
def test_expm1_over_x_limits(dtype):
    x = np.array([0.0, 1e-30, -1e-8, 1e-3, -0.5, -50.0, 5.0], dtype)
    ref = np.array([1.0] + [math.expm1(float(v)) / float(v) for v in x[1:]])
    got = N.expm1_over_x(x)
    assert got.dtype == dtype
    assert np.allclose(got, ref, rtol=2e-6 if dtype == np.float32 else 1e-14)


def test_normalize_falls_back_on_zero_and_nan():
    v = np.array([[0.0, 0.0, 0.0], [np.nan, 1.0, 0.0], [3.0, 4.0, 0.0]])
    out = N.normalize(v, fallback=(1.0, 0.0, 0.0))
    assert np.allclose(out, [[1, 0, 0], [1, 0, 0], [0.6, 0.8, 0]])


def test_duff_frame_is_orthonormal_on_the_whole_sphere():
    rng = np.random.default_rng(1)
    n = N.normalize(rng.normal(size=(5000, 3)))
    n = np.concatenate([n, [[0, 0, 1.0], [0, 0, -1.0], [1, 0, 0], [0, 0, -1 + 1e-12]]])
    n = N.normalize(n)
    t, b = N.onb_duff(n)
    for a, c in ((t, b), (t, n), (b, n)):
        assert np.max(np.abs(N.dot(a, c))) < 1e-12
    assert np.allclose(N.dot(t, t), 1) and np.allclose(N.dot(b, b), 1)
    assert np.allclose(np.cross(t, b), n, atol=1e-12)
