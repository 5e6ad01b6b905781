"""Diffuse receivers near a large flat cluster (issue 27) against float64 quadrature.

A uniformly lit Lambertian floor rectangle (4 × 2 m, radiance L = ρE/π) is one VSGL cluster; the
truth at a diffuse receiver is ``E/π = (1/π)∫ L cos_e cos_r⁺/r² dA`` over the rectangle, on grids
graded towards the receiver's foot point. The paper's ball at the cluster's centre lights a
receiver beside it by the 1/d² and grazing emission cosine of that centre (a wall's foot by a
sunlit floor got 0.28 of the truth); the planar model's box form factor is exact near the box and
fades into the ball farther out.
"""
import numpy as np
import pytest

from vsgl_addon.core import planar, sg, shading, vsgl
from vsgl_addon.core.numerics import normalize
from vsgl_addon.core.shading import GBuffer

HX, HY = 2.0, 1.0                 # the floor's half sides along x and y, at z = 0, facing +z
ALBEDO, IRRADIANCE = 0.8, 1.0
RADIANCE = ALBEDO * IRRADIANCE / np.pi

# (position, normal): a wall's foot at the floor's edge, above it facing down, tilted, grazing
# from the side, far away, and on the floor's plane beyond and just above its edge
RECEIVERS = [
    ((HX, 0.0, 0.02), (-1.0, 0.0, 0.0)),
    ((HX, 0.0, 0.3), (-1.0, 0.0, 0.0)),
    ((HX, 0.5, 1.5), (-1.0, 0.0, 0.0)),
    ((HX + 0.5, 0.0, 0.2), (-1.0, 0.0, 0.0)),
    ((0.5, 0.3, 0.05), (0.0, 0.0, -1.0)),
    ((0.0, 0.0, 1.0), (0.0, 0.0, -1.0)),
    ((1.0, -0.5, 0.4), (-0.6, 0.3, -0.7)),
    ((-0.5, 0.2, 0.3), (0.9, 0.0, 0.1)),          # standing on the floor, facing along it
    ((0.0, HY + 3.0, 0.3), (0.0, -1.0, 0.0)),      # grazing, 3 m beside the floor
    ((0.0, HY + 12.0, 1.0), (0.0, -1.0, -0.2)),    # in the fade to the ball
    ((0.0, 0.0, 25.0), (0.0, 0.0, -1.0)),          # far: the ball alone
    ((HX + 0.4, 0.0, 0.0), (-0.7, 0.0, 0.7)),      # on the floor's plane beyond its edge: 0
    ((HX, 0.0, 0.005), (-1.0, 0.0, 0.0)),          # 5 mm above the edge
]


def floor_rsm(n=64):
    xs, ys = np.meshgrid((np.arange(n) + 0.5) / n * 2 * HX - HX, (np.arange(n) + 0.5) / n * 2 * HY - HY)
    pos = np.stack([xs.ravel(), ys.ravel(), np.zeros(n * n)], -1)
    texel = (2 * HX / n) * (2 * HY / n)
    ones = np.ones((n * n, 3))
    up = np.tile([0.0, 0.0, 1.0], (n * n, 1))
    return vsgl.RSM(pos, up, ALBEDO * ones, 0 * ones, np.ones(n * n), IRRADIANCE * texel * ones, up, (n, n))


def graded_axis(lo, hi, foot, n):
    """Midpoint nodes and weights on [lo, hi], cells packed cubically towards ``foot`` (clamped
    into the interval) from both sides."""
    f = min(max(foot, lo), hi)
    pts, wts = [], []
    for a, b in ((lo, f), (f, hi)):
        if b - a <= 0:
            continue
        m = max(8, int(n * (b - a) / (hi - lo)))
        u = np.arange(m + 1) / m
        edges = f + (b - f) * u ** 3 if a == f else f - (f - a) * u[::-1] ** 3
        pts.append(0.5 * (edges[1:] + edges[:-1]))
        wts.append(np.diff(edges))
    return np.concatenate(pts), np.concatenate(wts)


def quadrature(x, n, count=1500):
    """float64 E/π at receiver x with normal n from the uniformly lit floor rectangle."""
    x, n = np.asarray(x, float), normalize(np.asarray(n, float))
    px, wx = graded_axis(-HX, HX, x[0], count)
    py, wy = graded_axis(-HY, HY, x[1], count)
    X, Y = np.meshgrid(px, py, indexing="ij")
    ell = np.stack([X - x[0], Y - x[1], -np.full(X.shape, x[2])], -1)       # receiver → floor point
    r2 = np.einsum("...i,...i", ell, ell)
    cos_e = np.maximum(x[2], 0.0) / np.sqrt(r2)
    cos_r = np.maximum(ell @ n, 0.0) / np.sqrt(r2)
    return float(np.sum(RADIANCE * cos_e * cos_r / r2 * np.outer(wx, wy)) / np.pi)


@pytest.fixture(scope="module")
def truth():
    return np.array([quadrature(p, nn) for p, nn in RECEIVERS])


def receivers(offset=(0.0, 0.0, 0.0)):
    p = np.array([r[0] for r in RECEIVERS]) + np.asarray(offset)
    nn = normalize(np.array([r[1] for r in RECEIVERS], float))
    m = len(RECEIVERS)
    return GBuffer(p, nn, nn, np.ones((m, 3)), np.zeros((m, 3)), np.ones(m))


def test_quadrature_is_converged(truth):
    """The truth's own error: the graded grid against one of twice its nodes per side."""
    finer = np.array([quadrature(p, nn, 3000) for p, nn in RECEIVERS[:6]])
    assert np.allclose(truth[:6], finer, rtol=2e-4, atol=1e-7)


def test_one_large_cluster_lights_nearby_diffuse_receivers_as_its_rectangle(truth):
    """One VSGL for the whole floor: within 0.5 % of quadrature at every receiver the box covers
    (wall foot at 2 cm to 1.5 m, above, tilted, standing on the floor, 3 m beside it; 5 mm above
    its edge) and within 5 % in the fade to the ball and beyond; 0 on its plane. The ball alone
    (pg2015) is off by up to a factor of several at the foot."""
    g = receivers()
    vs = vsgl.generate(floor_rsm(), "two")
    out = shading.shade(g, vs, "planar", dtype=np.float64).diffuse[:, 0]
    ball = shading.shade(g, vs, "pg2015", dtype=np.float64).diffuse[:, 0]
    ratio = out / np.maximum(truth, 1e-30)
    print(np.c_[truth, ratio, ball / np.maximum(truth, 1e-30)])
    near = np.r_[0:9, 12]
    assert np.all(np.abs(ratio[near] - 1.0) < 0.005), ratio[near]
    assert np.all(np.abs(ratio[9:11] - 1.0) < 0.05), ratio[9:11]
    assert truth[11] == 0.0 and out[11] == 0.0
    assert np.min(ball[near] / truth[near]) < 0.5          # what the ball alone gives


def test_float32_and_far_from_the_origin_agree(truth):
    """float32 with the scene 1e4 m from the origin (local-origin positions): within 1e-3 of the
    float64 result relative to the largest, finite everywhere."""
    off = (1.0e4, -2.0e4, 3.0e3)
    rsm = floor_rsm()
    rsm = vsgl.RSM(rsm.position + np.asarray(off), rsm.normal, rsm.albedo, rsm.specular, rsm.alpha,
                   rsm.flux, rsm.to_light, rsm.shape)
    vs = vsgl.generate(rsm, "two")
    g = receivers(off)
    f32 = shading.shade(g, vs, "planar", dtype=np.float32).diffuse[:, 0]
    f64 = shading.shade(g, vs, "planar", dtype=np.float64).diffuse[:, 0]
    assert np.isfinite(f32).all()
    assert np.max(np.abs(f32 - f64)) <= 1e-3 * np.max(f64)


def test_the_near_field_is_continuous_in_the_receiver():
    """A receiver walked from the floor's centre out to 12 half-diagonals (through the fade) and
    one lowered through the floor's plane beside it: no step larger than the smooth trend's."""
    vs = vsgl.generate(floor_rsm(32), "two")
    ts = np.linspace(0.0, 30.0, 601)
    p = np.stack([ts, 0.3 * ts, 0.5 + 0.05 * ts], -1)
    nn = normalize(np.tile([-1.0, -0.3, -0.6], (ts.size, 1)))
    m = ts.size
    out = shading.shade(GBuffer(p, nn, nn, np.ones((m, 3)), np.zeros((m, 3)), np.ones(m)), vs, "planar",
                        dtype=np.float64).diffuse[:, 0]
    step = np.abs(np.diff(out))
    # a jump is a step far above both its neighbours'; a smooth curve's steps vary slowly
    assert np.all(step[1:-1] <= 1.5 * np.maximum(step[:-2], step[2:]) + 1e-6 * out.max()) and out.min() > 0
    hs = np.linspace(-0.2, 0.2, 401)
    p = np.stack([np.full(hs.size, HX + 0.3), np.zeros(hs.size), hs], -1)
    nn = np.tile([-1.0, 0.0, 0.0], (hs.size, 1))
    m = hs.size
    out = shading.shade(GBuffer(p, nn, nn, np.ones((m, 3)), np.zeros((m, 3)), np.ones(m)), vs, "planar",
                        dtype=np.float64).diffuse[:, 0]
    assert np.all(out[hs <= 0] == 0.0) and np.max(np.abs(np.diff(out))) < 0.02 * out.max()


def test_box_diffuse_is_zero_coplanar_and_behind():
    """On the box's plane (any normal) and behind it the form factor is 0; facing it from just
    above its centre, 1 (the whole hemisphere)."""
    normal, e1, e2, half = np.array([0, 0, 1.0]), np.array([1.0, 0, 0]), np.array([0, 1.0, 0]), np.array([2.0, 1.0])
    rel = np.array([[0.3, 0.2, 0.0], [3.0, 0.0, 0.0], [0.3, 0.2, -0.1], [0.0, 0.0, 1e-3]])
    n = normalize(np.array([[0.5, 0.0, -0.8], [-1.0, 0, 0], [0, 0, 1.0], [0, 0, -1.0]]))
    f = planar.box_diffuse(rel, n, normal, e1, e2, half)
    assert np.allclose(f, [0.0, 0.0, 0.0, 1.0], atol=1e-6)


# --- a cluster spread along its normal: two lit slabs at different heights (a stepped floor) ---
STEP = [((-0.5, 0.0), 0.0), ((0.0, 0.5), 0.3)]        # (x range, height), y in [−0.5, 0.5], facing +z
STEP_HY = 0.5
# receivers 2–2.5 m away on walls and pillars, most below the cluster's mean height 0.15 m
STEP_RECEIVERS = [
    ((-2.5, 0.0, 0.02), (1.0, 0.0, 0.0)), ((-2.5, 0.0, 0.1), (1.0, 0.0, 0.0)),
    ((-2.5, 0.5, 0.2), (1.0, 0.0, 0.0)), ((2.5, 0.0, 0.1), (-1.0, 0.0, 0.0)),
    ((2.5, 0.0, 0.25), (-1.0, 0.0, 0.0)), ((0.0, 2.5, 0.05), (0.0, -1.0, 0.0)),
    ((0.3, 2.5, 0.15), (0.0, -1.0, 0.0)), ((-1.5, -1.5, 0.1), (0.7, 0.7, 0.0)),
    ((0.0, 0.0, 3.0), (0.0, 0.0, -1.0)), ((-2.0, 0.0, 1.0), (0.7, 0.0, -0.7)),
]


def step_rsm(n=48):
    pos, area = [], []
    for (x0, x1), z in STEP:
        xs, ys = np.meshgrid(x0 + (np.arange(n) + 0.5) / n * (x1 - x0), (np.arange(n) + 0.5) / n * 2 * STEP_HY - STEP_HY)
        pos.append(np.stack([xs.ravel(), ys.ravel(), np.full(n * n, z)], -1))
        area.append(np.full(n * n, (x1 - x0) * 2 * STEP_HY / (n * n)))
    pos, area = np.concatenate(pos), np.concatenate(area)
    m = len(pos)
    ones, up = np.ones((m, 3)), np.tile([0.0, 0.0, 1.0], (m, 1))
    return vsgl.RSM(pos, up, ALBEDO * ones, 0 * ones, np.ones(m), IRRADIANCE * area[:, None] * ones, up, (m, 1))


def step_quadrature(x, n, count=600):
    """float64 E/π at x (normal n): the sum of the two slabs' midpoint-rule integrals."""
    x, n = np.asarray(x, float), normalize(np.asarray(n, float))
    total = 0.0
    u = (np.arange(count) + 0.5) / count
    for (x0, x1), z in STEP:
        gx, gy = np.meshgrid(x0 + (x1 - x0) * u, STEP_HY * (2 * u - 1), indexing="ij")
        ell = np.stack([gx - x[0], gy - x[1], np.full(gx.shape, z - x[2])], -1)
        r2 = np.einsum("...i,...i", ell, ell)
        cos_e, cos_r = np.maximum(x[2] - z, 0.0) / np.sqrt(r2), np.maximum(ell @ n, 0.0) / np.sqrt(r2)
        total += np.sum(RADIANCE * cos_e * cos_r / r2) * (x1 - x0) * 2 * STEP_HY / count ** 2
    return total / np.pi


def test_a_cluster_spread_along_its_normal_lights_the_receivers_below_its_mean():
    """One VSGL for a stepped floor (two 0.5 × 1 m slabs 0.3 m apart in height: a cluster that is
    not flat, so no box): the clamped cosine at its mean lit every receiver below the mean's
    height by 0 (5 of these 10); the emission cosine's expectation over the texels' spread along
    the axis (core/sg.spread_cosine) is within a factor 2 of quadrature everywhere (measured
    0.56–1.33: a Gaussian for two heights), float32 as float64."""
    pts = np.array([p for p, _ in STEP_RECEIVERS])
    nn = normalize(np.array([q for _, q in STEP_RECEIVERS], float))
    m = len(pts)
    g = GBuffer(pts, nn, nn, np.ones((m, 3)), np.zeros((m, 3)), np.ones(m))
    vs = vsgl.generate(step_rsm(), "two")
    assert len(vs) == 1 and planar.box_frames(vs.covariance, vs.normal, [True], vs.texels)[3][0] == 0.0
    truth = np.array([step_quadrature(p, q) for p, q in STEP_RECEIVERS])
    out = shading.shade(g, vs, "planar", dtype=np.float64).diffuse[:, 0]
    f32 = shading.shade(g, vs, "planar", dtype=np.float32).diffuse[:, 0]
    ratio = out / truth
    print(np.c_[truth, ratio])
    assert np.all((ratio > 0.5) & (ratio < 2.0)), ratio
    assert np.allclose(f32, out, rtol=1e-4, atol=1e-6 * out.max())


@pytest.mark.parametrize("r", [1e-3, 0.1, 0.5, 1.0, 3.0, 30.0])
def test_the_spread_cosine_keeps_the_clusters_power(r):
    """Over every direction the smoothed emission cosine carries what the clamped cosine does,
    2∫₋₁¹ E[clamp(c + rZ, 0, 1)]/N(r) dc = 2∫₋₁¹ max(0, c) dc = 1 (float64 trapezoid quadrature):
    unnormalised it carried N(r), up to 2 — a sky-lit exterior at 1.375 of Cycles, its brute
    force at 1.156."""
    c = np.linspace(-1.0, 1.0, 400001)
    v = sg.spread_cosine(c, np.full_like(c, r))
    assert abs(2.0 * np.trapz(v, c) - 1.0) < 1e-4        # G cancels its r² terms: 6e-6 at r = 30
