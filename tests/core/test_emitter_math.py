"""Area emitters (core/lights.py, projection.emitter_faces) against float64 quadrature."""
import numpy as np
import pytest

from vsgl_addon.frame import projection
from vsgl_addon.core import lights as L


def quad_hemisphere(f, n=4000):
    """∫ f(cos θ) dω over the hemisphere by the midpoint rule in θ."""
    t = (np.arange(n) + 0.5) / n * 0.5 * np.pi
    return float(np.sum(f(np.cos(t)) * np.sin(t)) * 2.0 * np.pi * (0.5 * np.pi / n))


@pytest.mark.parametrize("spread", [np.pi, 2.5, 1.2, 0.5, 0.08])
def test_spread_keeps_the_power(spread):
    """Cycles' spread normalisation: ∫ g(θ) cos θ dω = π for every spread (viewport-and-lights §3.1)."""
    got = quad_hemisphere(lambda c: L.spread_profile(c, spread) * c, n=200000)
    assert got == pytest.approx(np.pi, rel=2e-3)


def test_spread_is_one_sided_and_zero_outside_its_cone():
    assert np.all(L.spread_profile(np.array([-0.5, -1e-6, 0.0]), np.pi) == 0)
    assert L.spread_profile(np.cos(0.31), 0.6) == 0.0 and L.spread_profile(np.cos(0.29), 0.6) > 0.0


@pytest.mark.parametrize("shape,su,sv", [("SQUARE", 1.0, 1.0), ("RECTANGLE", 1.2, 0.5), ("DISK", 0.8, 0.8),
                                         ("ELLIPSE", 1.2, 0.4)])
@pytest.mark.parametrize("k", [1, 3])
def test_pieces_cover_the_light(shape, su, sv, k):
    off, area = L.area_light_pieces(shape, su, sv, k)
    full = su * sv * (np.pi / 4 if shape in ("DISK", "ELLIPSE") else 1.0)
    assert off.shape == (k * k, 2) and area * k * k == pytest.approx(full)
    assert np.allclose(off.mean(0), 0.0, atol=1e-12)
    inside = (off[:, 0] / (0.5 * su)) ** 2 + (off[:, 1] / (0.5 * sv)) ** 2 if shape in ("DISK", "ELLIPSE") \
        else np.maximum(np.abs(off[:, 0]) / (0.5 * su), np.abs(off[:, 1]) / (0.5 * sv))
    assert np.all(inside < 1.0)


def test_disk_strata_are_equal_area():
    """The concentric map's cells: k² points, one per cell; the square rings of cells map to the
    disk's rings r ∈ [2i/k, 2(i+1)/k], so an equal-area map puts a share r² of the points inside
    every ring boundary r, and the points of a ring at equal angles."""
    k = 8
    p = L.disk_strata(k)
    r = np.sqrt((p ** 2).sum(1))
    assert np.all(r < 1.0)
    for i in range(1, k // 2 + 1):
        edge = 2.0 * i / k
        assert np.mean(r < edge) == pytest.approx(edge ** 2)
    ring = np.sort(np.arctan2(p[r > 0.75][:, 1], p[r > 0.75][:, 0]))
    assert np.allclose(np.diff(ring), 2 * np.pi / ring.size)


def brute_rect(x, n, corners, m=600):
    """E/L of a rectangle by midpoint quadrature over its area (cos θ_x⁺ cos θ_e / r²)."""
    c0, c1, c3 = corners[0], corners[1], corners[3]
    u, v = c1 - c0, c3 - c0
    g = (np.arange(m) + 0.5) / m
    a, b = np.meshgrid(g, g)
    p = c0 + a.reshape(-1, 1) * u + b.reshape(-1, 1) * v
    ne = np.cross(u, v)
    area = np.linalg.norm(ne)
    ne = ne / area
    d = p - x
    r2 = (d * d).sum(1)
    cx = np.maximum(d @ n, 0) / np.sqrt(r2)
    ce = np.abs(d @ ne) / np.sqrt(r2)
    return float(np.sum(cx * ce / r2) * area / m ** 2)


@pytest.mark.parametrize("x,n", [((0.3, 0.2, -0.05), (0, 0, 1)), ((0.1, -0.4, -1.0), (0.3, 0.1, 0.9)),
                                 ((0.0, 0.0, -0.5), (1, 0, 0)), ((0.9, 0.0, -0.2), (-0.7, 0, 0.7)),
                                 ((0.0, 0.0, -20.0), (0, 0, 1))])
def test_polygon_irradiance_matches_quadrature(x, n):
    """Lambert's formula with the horizon clip: near, oblique, straddling the receiver's plane, far."""
    sq = L.piece_rectangle([0, 0, 0], [1, 0, 0], [0, 1, 0], 1.0, 1.0)
    x, n = np.array([x], float), np.array([n], float) / np.linalg.norm(n)
    got = L.polygon_irradiance(x, n, sq)[0]
    assert got == pytest.approx(brute_rect(x[0], n[0], sq), rel=3e-3, abs=1e-7)


def test_near_field_flux_is_the_far_field_far_away_and_exact_near():
    """L·E·dA with dA = Δω·d²/cos θ_x from the eye: the far field L·A·cos θ_e·Δω far away, the
    quadrature of the rectangle's irradiance near it, from the piece's centre or a moved eye."""
    c, ax = np.zeros(3), np.array([0.0, 0.0, -1.0])
    sq = L.piece_rectangle(c, [1, 0, 0], [0, -1, 0], 1.0, 1.0)
    up = np.array([[0.0, 0.0, 1.0]])
    one = np.ones(1)
    far = L.near_field_flux(one, (1.0, 1.0, 1.0), np.array([[0.0, 0.0, -50.0]]), up, c, ax, sq)
    assert far[0, 0] == pytest.approx(1.0, rel=1e-3)
    x = np.array([0.2, 0.1, -0.1])
    for eye in (c, np.array([0.1, 0.0, 0.3])):
        d = x - eye
        cos_x = -(d @ up[0]) / np.linalg.norm(d)
        got = L.near_field_flux(one, (1.0, 1.0, 1.0), x[None], up, eye, ax, sq)[0, 0]
        assert got == pytest.approx(brute_rect(x, up[0], sq) * (d @ d) / cos_x, rel=3e-3)
    # behind the emitter's plane: nothing
    assert L.near_field_flux(one, (1.0, 1.0, 1.0), np.array([[0, 0, 0.3]]), -up, c, ax, sq)[0, 0] == 0.0
    # an opaque emitter's contact shadow: a texel right above it bounces almost nothing
    at = np.array([[0.0, 0.0, -0.01]])
    touch = L.near_field_flux(one, (1.0, 1.0, 1.0), at, up, c, ax, sq, occluding=True)
    free = L.near_field_flux(one, (1.0, 1.0, 1.0), at, up, c, ax, sq)
    assert touch[0, 0] < 0.05 * free[0, 0]


def test_pieces_rule():
    d, w = np.full(100, 1.0), np.ones(100)
    assert L.near_field_splits(1.0, np.pi, d, w) == 1            # Lambertian: exact flux, one piece
    k = L.near_field_splits(1.0, 0.5, d, w)                      # a 29° beam 1 m off is 0.5 m wide
    assert 1 < k <= L.NEAR_FIELD_MAX
    assert L.near_field_splits(0.01, 0.5, d, w) == 1             # a tiny light stays a point


@pytest.mark.parametrize("spread", [np.pi, 2.0, 1.0])
def test_emitter_faces_cover_its_hemisphere_once(spread):
    """Σ over the faces' texels of I(θ)·Δω = the emitter's power π·L·A (spread conserves it): no
    direction missed or counted twice by the hemicube (or the single spread face)."""
    light = {"axis": np.array([0.2, -0.3, -0.9]), "right": None, "spread": spread}
    light["axis"] /= np.linalg.norm(light["axis"])
    right = np.cross(light["axis"], [0.0, 0.0, 1.0])
    light["right"] = right / np.linalg.norm(right)
    eye = np.zeros(3)
    corners = np.array([[x, y, z] for x in (-5, 5) for y in (-5, 5) for z in (-5, 5)], float)
    n = 256
    total = 0.0
    for f in projection.emitter_faces(light, eye, corners):
        inv = np.linalg.inv(f["view_proj"])
        t = (np.arange(n) + 0.5) / n * 2.0 - 1.0
        x, y = np.meshgrid(t, t)
        ndc = np.stack([x.ravel(), y.ravel(), np.zeros(x.size), np.ones(x.size)], 1)
        w = ndc @ inv.T
        pts = w[:, :3] / w[:, 3:4]
        if f.get("front_half"):
            keep = y.ravel() >= 0.0
        else:
            keep = np.ones(x.size, bool)
        flux, _ = L.area_texel_flux(pts, eye, light["axis"], f["axis"], f["fov"], n, (1.0, 1.0, 1.0), spread)
        total += flux[keep, 0].sum()
    assert total == pytest.approx(np.pi, rel=1e-2)
