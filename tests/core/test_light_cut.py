"""Point and spot lights cut into pieces where geometry comes within their radius
(core.lights.point_triangle_distance, cut_spread, cut_offsets): the distance against a dense
sampling of each triangle, and the cut's continuity and its sum."""
import numpy as np

from vsgl_addon.core.lights import (CUT_FRONT, CUT_PIECES, CUT_REACH, cut_distance, cut_offsets, cut_spread,
                                    point_triangle_distance)


def test_point_triangle_distance_matches_dense_sampling():
    rng = np.random.default_rng(3)
    tri = rng.normal(size=(40, 3, 3))
    tri[0, 2] = tri[0, 0] + 2.0 * (tri[0, 1] - tri[0, 0])        # a degenerate (collinear) triangle
    n = 300
    u, v = np.meshgrid(np.linspace(0, 1, n), np.linspace(0, 1, n))
    keep = u + v <= 1.0
    u, v = u[keep], v[keep]
    for p in rng.normal(size=(5, 3)) * 1.5:
        got = point_triangle_distance(p, tri)
        pts = tri[:, None, 0] + u[None, :, None] * (tri[:, None, 1] - tri[:, None, 0]) \
            + v[None, :, None] * (tri[:, None, 2] - tri[:, None, 0])
        brute = np.linalg.norm(pts - p, axis=2).min(1)
        assert np.all(got <= brute + 1e-12) and np.all(brute - got < 0.02)


def test_cut_grows_continuously_from_the_whole_light():
    r = 0.3
    d = np.linspace(0.0, 3.0 * r, 601)
    s = np.array([cut_spread(x, r) for x in d])
    assert np.all(s[d >= CUT_REACH * r] == 0.0) and np.allclose(s[d <= r], 1.0, atol=1e-12)
    assert np.max(np.abs(np.diff(s))) <= (d[1] - d[0]) / ((CUT_REACH - 1.0) * r) + 1e-12
    assert cut_spread(np.inf, r) == 0.0 and cut_spread(0.0, 0.0) == 0.0
    frame = np.eye(3)
    off, radius = cut_offsets(r, 0.0, frame)
    assert off.shape == (CUT_PIECES, 3) and np.all(off == 0.0) and radius == r     # n copies of the light
    off, radius = cut_offsets(r, 1.0, frame)
    assert np.allclose(off.sum(0), 0.0) and np.allclose(np.linalg.norm(off, axis=1), r / np.sqrt(2.0))
    assert radius == r


def test_a_surface_counts_from_behind_and_continuously_across_its_plane():
    """A big triangle facing +Z in the plane z = 0: behind it (z < 0) the light's cut distance is
    its depth; in front, CUT_FRONT + 1 times its height; across the plane no jump, also beside
    the triangle's edge (x = 2: the distance to the edge on both sides)."""
    tri = np.array([[[-1.0, -1.0, 0.0], [1.0, -1.0, 0.0], [0.0, 1.0, 0.0]]])
    for z in (-0.3, -0.05):
        assert np.isclose(cut_distance([0.0, 0.0, z], tri)[0], -z)
    assert np.isclose(cut_distance([0.0, 0.0, 0.1], tri)[0], (CUT_FRONT + 1.0) * 0.1)
    for x in (0.0, 2.0):
        below, above = (cut_distance([x, 0.0, z], tri)[0] for z in (-1e-7, 1e-7))
        assert abs(above - below) < 1e-5
