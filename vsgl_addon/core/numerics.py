"""Numerically stable scalar building blocks shared by the SG/ASG toolbox and the shading kernels.

Every function works elementwise on numpy arrays of float32 or float64 and returns the input's
floating dtype; none of them ever returns NaN or Inf for finite input.
"""
from __future__ import annotations

import math

import numpy as np

#: Clamp for every SG/ASG sharpness (vsgl-math.md H1, ``SGLIGHT_SHARPNESS_MAX``).
SHARPNESS_MAX = 2.0 ** 41
#: Smallest normal float32; used as the guard of every division (H5, H18).
FLT_MIN = float(np.finfo(np.float32).tiny)
FLT_MAX = float(np.finfo(np.float32).max)
FLT_EPSILON = float(np.finfo(np.float32).eps)
#: Minimum GGX alpha (vsgl-math.md §2.5): alpha**4 stays a normal float32.
ALPHA_MIN = 2.0 ** -31

_SQRT_PI = float(np.sqrt(np.pi))


def fdtype(*arrays) -> np.dtype:
    """The floating dtype of the result: float32 if every input is float32, else float64."""
    for a in arrays:
        if np.asarray(a).dtype != np.float32:
            return np.dtype(np.float64)
    return np.dtype(np.float32)


def asf(a, dtype=None) -> np.ndarray:
    """``a`` as a floating array (float64 unless ``dtype`` or a float32 input says otherwise)."""
    a = np.asarray(a)
    if dtype is None:
        dtype = np.float32 if a.dtype == np.float32 else np.float64
    return a.astype(dtype, copy=False)


def expm1_over_x(x):
    """``E(x) = (e^x − 1)/x`` with ``E(0) = 1``, exact near 0 (vsgl-math.md §3.1, H4).

    numpy's ``expm1`` is correctly rounded near zero, so the quotient has no cancellation; the
    ``x == 0`` limit is taken explicitly (Higham, Accuracy and Stability §1.14.1, gives the same).
    """
    x = asf(x)
    safe = np.where(x == 0, np.ones_like(x), x)
    return np.where(x == 0, np.ones_like(x), np.expm1(safe) / safe)


# Chebyshev-fitted erfc (Press et al., Numerical Recipes §6.2, ``erfcc``): fractional error below
# 1.2e-7 for every x, including the far tail, because it is written as t·exp(−x² + poly(t)).
# This is the "precise erfc" that H13 asks for: unlike 1 − erf(x) it keeps full relative precision
# where erfc underflows towards 0. The same polynomial is portable to GLSL (no erf there).
_ERFC_COEFFS = (-1.26551223, 1.00002368, 0.37409196, 0.09678418, -0.18628806,
                0.27886807, -1.13520398, 1.48851587, -0.82215223, 0.17087277)


def erfc(x):
    """Complementary error function, relative error < 1.2e-7 everywhere (test: against math.erfc)."""
    x = asf(x)
    z = np.abs(x)
    t = 1.0 / (1.0 + 0.5 * z)
    poly = np.zeros_like(z) + _ERFC_COEFFS[-1]
    for c in _ERFC_COEFFS[-2::-1]:
        poly = poly * t + c
    # exp argument only grows negative: no overflow; underflow to 0 is the correct limit.
    r = t * np.exp(-z * z + poly)
    return np.where(x >= 0, r, 2.0 - r).astype(x.dtype, copy=False)


# Maclaurin series of erf/(2x/√π) in x², exact to < 1e-12 relative for |x| < 0.5.
_ERF_SERIES = tuple((-1.0) ** k / (math.factorial(k) * (2 * k + 1)) for k in range(9))


def erf(x):
    """Error function with small relative error near 0 as well (H13).

    |x| < 0.5: Maclaurin series (relative error < 1e-12); elsewhere ``1 − erfc(x)``
    (absolute error < 1.2e-7, i.e. relative < 2.4e-7 there).
    """
    x = asf(x)
    small = np.abs(x) < 0.5
    xs = np.where(small, x, 0.0)
    x2 = xs * xs
    series = np.zeros_like(x) + _ERF_SERIES[-1]
    for c in _ERF_SERIES[-2::-1]:
        series = series * x2 + c
    series = series * xs * (2.0 / _SQRT_PI)
    return np.where(small, series, np.sign(x) * (1.0 - erfc(np.abs(x)))).astype(x.dtype)


def dot(a, b):
    """Dot product over the last axis."""
    return np.sum(a * b, axis=-1)


def normalize(v, fallback=(0.0, 0.0, 1.0)):
    """Unit vector along ``v``; where ``|v| = 0`` (or not finite) returns ``fallback`` (H5, H17)."""
    v = asf(v)
    n2 = dot(v, v)
    ok = (n2 > FLT_MIN) & np.isfinite(n2)
    inv = 1.0 / np.sqrt(np.where(ok, n2, 1.0))
    fb = np.broadcast_to(np.asarray(fallback, dtype=v.dtype), v.shape)
    return np.where(ok[..., None], v * inv[..., None], fb)


def length(v):
    return np.sqrt(dot(v, v))


def cross(a, b):
    return np.cross(a, b)


def onb_duff(n):
    """Tangent frame (t, b) with n as +z (Duff et al. 2017, "Building an orthonormal basis, revisited").

    Branch-free and continuous except on the measure-zero seam n_z = 0⁻, and never NaN.
    """
    n = asf(n)
    sign = np.where(n[..., 2] >= 0, 1.0, -1.0).astype(n.dtype)
    a = -1.0 / (sign + n[..., 2])
    b = n[..., 0] * n[..., 1] * a
    t = np.stack([1.0 + sign * n[..., 0] ** 2 * a, sign * b, -sign * n[..., 0]], axis=-1)
    bt = np.stack([b, sign + n[..., 1] ** 2 * a, -n[..., 1]], axis=-1)
    return t.astype(n.dtype, copy=False), bt.astype(n.dtype, copy=False)


def to_local(v, t, b, n):
    """Components of ``v`` in the frame (t, b, n)."""
    return np.stack([dot(v, t), dot(v, b), dot(v, n)], axis=-1)


def reflect(v, m):
    """Mirror direction of ``v`` (pointing away from the surface) about the unit normal ``m``."""
    return 2.0 * dot(v, m)[..., None] * m - v


def safe_div(num, den, tiny=FLT_MIN):
    """``num/den`` with ``|den|`` clamped to at least ``tiny`` (keeps the sign of den)."""
    den = np.where(np.abs(den) < tiny, np.where(den < 0, -tiny, tiny), den)
    return num / den


def finite_or_zero(x):
    """Replace NaN/Inf by 0: the last line of defence before a value leaves the core."""
    return np.where(np.isfinite(x), x, 0.0).astype(np.asarray(x).dtype, copy=False)
