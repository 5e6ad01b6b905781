"""Planar VSGLs (core/planar.py) against float64 quadrature.

The case the paper's balls get wrong (issue 15): a metal floor reflecting a uniformly lit
Lambertian wall, from 2 m away down to 2 cm from its foot. The truth is the wall's radiance
``L = ρE/π`` integrated under the GGX lobe (F = 1) over the directions that meet the wall,
here in the wall's area measure ``∫ f·cos_x·L·cos_y/r² dA`` on a grid graded towards the foot.
"""
import numpy as np
import pytest

from vsgl_addon.core import brdf, planar, shading, vsgl
from vsgl_addon.core.numerics import normalize
from vsgl_addon.core.shading import GBuffer

WALL_X, HALF_Y, TOP = 2.0, 1.0, 2.0
ALBEDO, IRRADIANCE = 0.8, 1.0
CAMERA = np.array([-2.0, 0.0, 1.0])
FEET = np.array([0.0, 0.6, 1.2, 1.6, 1.8, 1.9, 1.95, 1.98])    # receivers' x on the floor


def wall_rsm(n=64, origin=(0.0, 0.0, 0.0)):
    """The wall x = 2 (facing −x, 2 × 2 m) as an n × n RSM of uniform irradiance E."""
    ys, zs = np.meshgrid((np.arange(n) + 0.5) / n * 2 * HALF_Y - HALF_Y, (np.arange(n) + 0.5) / n * TOP)
    pos = np.stack([np.full(n * n, WALL_X), ys.ravel(), zs.ravel()], -1) + np.asarray(origin)
    texel = (2 * HALF_Y / n) * (TOP / n)
    ones = np.ones((n * n, 3))
    return vsgl.RSM(pos, np.tile([-1.0, 0, 0], (n * n, 1)), ALBEDO * ones, 0 * ones, np.ones(n * n),
                    IRRADIANCE * texel * ones, np.tile([-1.0, 0, 0], (n * n, 1)), (n, n))


def floor_receivers(xs, roughness, origin=(0.0, 0.0, 0.0)):
    p = np.stack([xs, np.zeros_like(xs), np.zeros_like(xs)], -1)
    v = normalize(CAMERA - p)
    m = len(xs)
    return GBuffer(p + np.asarray(origin), np.tile([0.0, 0, 1], (m, 1)), v, np.zeros((m, 3)),
                   np.ones((m, 3)), np.full(m, roughness ** 2))


def graded(a, b, n, towards):
    """n points on [a, b] packed towards ``towards`` (midpoint weights)."""
    u = (np.arange(n) + 0.5) / n
    g = u ** 3
    pts = towards + (b - towards) * g if towards == a else towards - (towards - a) * g
    w = np.abs(np.gradient(pts))
    return pts, w


def quadrature(xs, roughness):
    """float64 ∫ f_GGX cos_x L cos_y / r² dA over the wall for each receiver."""
    out = []
    L = ALBEDO * IRRADIANCE / np.pi
    for x0 in xs:
        d = WALL_X - x0
        zs, wz = graded(0.0, TOP, 1200, 0.0)
        yn, wyn = graded(-HALF_Y, 0.0, 600, 0.0)
        ys, wy = np.r_[yn, -yn[::-1]], np.r_[wyn, wyn[::-1]]
        Y, Z = np.meshgrid(ys, zs)
        dA = np.outer(wz, wy)
        p = np.array([x0, 0.0, 0.0])
        ell = np.stack([np.full(Y.shape, d), Y, Z], -1)
        r2 = np.einsum("...i,...i", ell, ell)
        l = ell / np.sqrt(r2)[..., None]
        v = normalize(CAMERA - p)
        n = np.array([0.0, 0.0, 1.0])
        f = brdf.specular_brdf(np.broadcast_to(n, l.shape), np.broadcast_to(v, l.shape), l,
                               np.full(Y.shape, roughness ** 2))
        out.append(float(np.sum(f * l[..., 2] * L * l[..., 0] / r2 * dA)))
    return np.array(out)


@pytest.fixture(scope="module")
def truth():
    return {r: quadrature(FEET, r) for r in (0.25, 0.1)}


@pytest.mark.parametrize("roughness", [0.25, 0.1])
def test_a_uniform_wall_reflects_uniformly_down_to_its_foot(truth, roughness):
    """Planar VSGLs at 16 and 64 clusters within 13 % of quadrature at every distance, from 2 m to
    2 cm, on the seam between two columns of boxes (measured: ≤ 6.7 % at roughness 0.25, the
    paper's ASG lobe integral at this grazing view; ≤ 12.1 % at 0.1, 2 cm from the foot); the
    paper's balls are 4× further off at least (its streaks and its fade at the foot)."""
    ref = truth[roughness]
    g = floor_receivers(FEET, roughness)
    rsm = wall_rsm()
    worst = {}
    for model in ("planar", "pg2015"):
        for count in (16, 64):
            vs = vsgl.generate(rsm, "importance", count=count)
            out = shading.shade(g, vs, model, dtype=np.float64).glossy[:, 0]
            worst[(model, count)] = float(np.max(np.abs(out / ref - 1.0)))
    print(worst)
    assert worst[("planar", 16)] < 0.13 and worst[("planar", 64)] < 0.13
    assert min(worst[("pg2015", 16)], worst[("pg2015", 64)]) > 4 * max(worst[("planar", 16)], worst[("planar", 64)])


def test_box_frames_recover_a_tilted_rectangle_and_reject_a_fold():
    rng = np.random.default_rng(3)
    n = normalize(rng.normal(size=3))
    t = normalize(np.cross(n, [0.3, 0.5, 0.8]))
    b = np.cross(n, t)
    u, v = np.meshgrid(np.linspace(-1.5, 1.5, 301), np.linspace(-0.4, 0.4, 81))
    y = u.reshape(-1, 1) * t + v.reshape(-1, 1) * b
    d = y - y.mean(0)
    cov = np.array([[np.mean(d[:, i] * d[:, j]) for i, j in vsgl.COVARIANCE_PAIRS]])
    e1, e2, half, w = planar.box_frames(cov, n[None], np.array([True]), np.array([u.size]))
    assert abs(abs(e1[0] @ t) - 1) < 1e-9 and abs(abs(e2[0] @ b) - 1) < 1e-9
    # texel centres 0.01 apart from −1.5 to 1.5: the texels' own rectangle reaches 0.005 further
    assert np.allclose(half[0], [1.505, 0.405], rtol=2e-3) and w[0] == 1.0
    # the same texels folded 90° along the middle: not a plane, no box; and glossy clusters none
    fold = np.where((u.reshape(-1, 1) > 0), u.reshape(-1, 1) * n, u.reshape(-1, 1) * t) + v.reshape(-1, 1) * b
    d = fold - fold.mean(0)
    cov_f = np.array([[np.mean(d[:, i] * d[:, j]) for i, j in vsgl.COVARIANCE_PAIRS]])
    nf = normalize(-t + n)
    assert planar.box_frames(cov_f, nf[None], np.array([True]), np.array([1]))[3][0] == 0.0
    assert planar.box_frames(cov, n[None], np.array([False]), np.array([u.size]))[3][0] == 0.0


def test_rectangle_mass_matches_quadrature_with_correlation():
    rng = np.random.default_rng(5)
    worst = 0.0
    for _ in range(40):
        a1, a2 = rng.uniform(0.2, 2.0, 2)
        u0, v0 = rng.normal(size=2) * 1.5
        s = rng.uniform(0.05, 1.5, 2)
        rho = rng.uniform(-0.6, 0.6)
        cuu, cvv, cuv = s[0] ** 2, s[1] ** 2, rho * s[0] * s[1]
        g = np.linspace(-1, 1, 801)
        uu, vv = np.meshgrid(g * a1, g * a2)
        c = np.array([[cuu, cuv], [cuv, cvv]])
        ci = np.linalg.inv(c)
        du, dv = uu - u0, vv - v0
        dens = np.exp(-0.5 * (ci[0, 0] * du * du + 2 * ci[0, 1] * du * dv + ci[1, 1] * dv * dv)) \
            / (2 * np.pi * np.sqrt(np.linalg.det(c)))
        ref = np.trapz(np.trapz(dens, g * a1, axis=1), g * a2)
        got = planar.rectangle_mass(np.float64(u0), np.float64(v0), cuu, cvv, cuv, a1, a2)
        worst = max(worst, abs(float(got) - ref))
    assert worst < 0.03, worst          # measured 0.017 (|ρ| ≤ 0.6); exact without correlation


def test_float32_far_from_the_origin_and_hard_geometry_stay_finite():
    """Shaded about a local origin 1e4 away, float32 matches float64 within 1e-4; receivers on the
    wall's plane, a lobe axis parallel to it, a mirror lobe and a zero-extent cluster give finite
    weights (H1, H8)."""
    rsm = wall_rsm(32, origin=(1e4, -1e4, 3e3))
    vs = vsgl.generate(rsm, "importance", count=16)
    g = floor_receivers(FEET, 0.25, origin=(1e4, -1e4, 3e3))
    a = shading.shade(g, vs, "planar", dtype=np.float64).glossy
    b = shading.shade(g, vs, "planar", dtype=np.float32).glossy
    assert np.max(np.abs(b - a)) <= 1e-4 * np.max(a)
    # hard receivers: on the plane, view grazing (lobe ∥ plane), a mirror
    p = np.array([[WALL_X, 0.0, 1.0], [0.5, 0.0, 0.0], [1.0, 0.0, 0.0]]) + vs.origin
    nrm = np.array([[-1.0, 0, 0], [0, 0, 1.0], [0, 0, 1.0]])
    view = normalize(np.array([[-1.0, 0, 0.1], [-1.0, 0.0, 1e-7], [-1.0, 0.0, 0.3]]))
    gh = GBuffer(p, nrm, view, np.ones((3, 3)), np.ones((3, 3)), np.array([0.0625, 0.0625, 2.0 ** -31]))
    for dt in (np.float32, np.float64):
        out = shading.shade(gh, vs, "planar", dtype=dt)
        assert np.all(np.isfinite(out.glossy)) and np.all(out.glossy >= 0)
    point = vsgl.VSGLSet(vs.origin, vs.mean[:1], np.zeros(1), vs.axis[:1], vs.sharpness[:1], vs.power[:1],
                         vs.component[:1], vs.texels[:1], vs.variance_floor, normal=vs.normal[:1],
                         covariance=np.zeros((1, 6)))
    assert np.all(np.isfinite(shading.shade(g, point, "planar", dtype=np.float32).glossy))


@pytest.mark.parametrize("clustering,kw", [("tiles", {"level": 2}), ("importance", {"count": 64}), ("texels", {})])
def test_planar_shading_is_scale_invariant(clustering, kw):
    """The synthetic wall and floor at mm and km scale shade like the metre scene to 1e-5 (float32):
    clusters of one texel, or one row, get no box whatever rounding makes of their covariance
    (measured before that rule: 5.6e-3 with 4 × 4 tiles)."""
    from vsgl_addon.core import synthetic
    out = {}
    for scale in (1.0, 1e-3, 1e3):
        quads, light, cam = synthetic.wall_and_floor()
        rsm = synthetic.spot_rsm(quads, light[0], light[1], light[2], 64, light[3])
        g = synthetic.camera_gbuffer(quads, cam[0], cam[1], cam[2], 48, 32)
        rsm.position *= scale
        g.position *= scale
        rsm.flux *= scale * scale
        vs = vsgl.generate(rsm, clustering, **kw)
        # one texel per cluster: no boxes at all; else boxes
        assert np.any(shading.planar_boxes(vs)[4] > 0) == (clustering != "texels")
        out[scale] = shading.shade(g, vs, "planar", dtype=np.float32).total
    for scale in (1e-3, 1e3):
        assert np.linalg.norm(out[scale] - out[1.0]) <= 1e-5 * np.linalg.norm(out[1.0])


def test_an_empty_light_keeps_the_other_lights_boxes():
    """A light whose RSM yields no VSGL (an empty set) concatenated with a lit one: the boxes stay
    (measured: the emissive room's glossy term went from 0.79 to 0.83 of Cycles once they did)."""
    vs = vsgl.generate(wall_rsm(16), "importance", count=8)
    both = vsgl.VSGLSet.concatenate([vsgl.empty_set(), vs])
    assert both.covariance is not None and both.grid is not None
    assert np.array_equal(shading.planar_boxes(both)[4], shading.planar_boxes(vs)[4])
    assert np.all(shading.planar_boxes(both)[4] > 0)
