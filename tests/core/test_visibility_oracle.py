"""The visibility oracle: the brute-force VPL sum with per-VPL ray-cast visibility
(core.reference + core.raycast), against scenes whose answer is known — an open room (V = 1
everywhere), a closed wall (V = 0 behind it) and an edge's penumbra (float64 quadrature)."""
import math

import numpy as np
import pytest

from vsgl_addon.core import raycast, reference, synthetic
from vsgl_addon.core.shading import GBuffer
from vsgl_addon.core.vsgl import RSM

pytest.importorskip("embreex")


def _occluders(quads):
    return raycast.Occluders(synthetic.quad_triangles(quads), engine="embree")


def test_segments_blocked_only_strictly_inside():
    occ = raycast.Occluders([[[0, -1, -1], [0, 1, -1], [0, 0, 2]]], engine="embree")
    a = np.array([[-1.0, 0, 0], [-1.0, 0, 0], [-1.0, 0, 0], [0.5, 0, 0]])
    b = np.array([[1.0, 0, 0], [-0.1, 0, 0], [0.0, 0, 0], [1.0, 0, 0]])
    # through the triangle; stops short of it; ends on it (within ε: its own surface); beside it
    assert occ.blocked(a, b, eps=1e-3).tolist() == [True, False, False, False]
    assert not raycast.Occluders(np.zeros((0, 3, 3)), engine="embree").blocked(a, b).any()


def test_open_room_is_fully_visible():
    """Wall and floor meet at a corner; no pair is blocked, so the sum does not change — the
    offsets ε keep segments that start and end on the surfaces from hitting them."""
    quads, light, cam = synthetic.wall_and_floor()
    rsm = synthetic.spot_rsm(quads, light[0], light[1], light[2], 24, light[3])
    gb = synthetic.camera_gbuffer(quads, cam[0], cam[1], cam[2], 32, 20)
    free = reference.vpl_brute_force(gb, rsm)
    shadowed = reference.vpl_brute_force(gb, rsm, occluders=_occluders(quads))
    assert free.total.sum() > 0
    np.testing.assert_array_equal(shadowed.diffuse, free.diffuse)
    np.testing.assert_array_equal(shadowed.glossy, free.glossy)


def test_closed_wall_blocks_everything():
    """A spot lights the back wall of room A; a wall at x = 0 closes it; room B's floor gets no
    bounce light at all with visibility, and plenty without."""
    floor = synthetic.Quad((-4.0, -2.0, 0.0), (8.0, 0, 0), (0, 4.0, 0), albedo=(0.8, 0.8, 0.8))
    back = synthetic.Quad((-3.0, -2.0, 0.0), (0, 4.0, 0), (0, 0, 3.0), albedo=(0.8, 0.8, 0.8))
    wall = synthetic.Quad((0.0, -3.0, -0.5), (0, 6.0, 0), (0, 0, 4.0))
    rsm = synthetic.spot_rsm([floor, back], (-1.0, 0.0, 2.0), (-1.0, 0.0, -0.4), math.radians(50), 24,
                             (50.0, 50.0, 50.0))
    assert rsm.valid.all() and (rsm.position[:, 0] < 0).all()
    gb = synthetic.camera_gbuffer([floor], (2.0, 0.0, 2.0), (0.4, 0.0, -1.0), math.radians(60), 24, 16)
    assert (gb.position[gb.valid, 0] > 0).all()
    free = reference.vpl_brute_force(gb, rsm)
    shadowed = reference.vpl_brute_force(gb, rsm, occluders=_occluders([floor, back, wall]))
    assert free.diffuse[gb.valid].min() > 0
    assert np.all(shadowed.total == 0.0)


def _gaussian_emitter(sigma, n=256, span=4.5):
    """A Lambertian emitter at z = 0 facing +z whose flux is the planar Gaussian N(0, σ²I₂),
    as RSM texels on an n × n grid over ±span·σ (its staircase in the shadow line: ≤ 0.006)."""
    u = (np.arange(n) + 0.5) / n * 2.0 - 1.0
    gx, gy = np.meshgrid(span * sigma * u, span * sigma * u, indexing="ij")
    pos = np.stack([gx.ravel(), gy.ravel(), np.zeros(n * n)], -1)
    pdf = np.exp(-(gx.ravel() ** 2 + gy.ravel() ** 2) / (2 * sigma ** 2))
    flux = np.repeat(pdf[:, None], 3, 1)
    nz = np.tile([0.0, 0.0, 1.0], (n * n, 1))
    return RSM(pos, nz, np.ones((n * n, 3)), np.zeros((n * n, 3)), np.ones(n * n), flux, nz,
               (n, n), np.ones(n * n, bool))


def penumbra_quadrature(a, sigma, d, t_b, nodes=96):
    """V(a) of a receiver at (a, 0, d) facing the emitter, for the half-plane occluder
    {x < 0, z = t_b}: the shadowed over the unshadowed irradiance from the Gaussian emitter,
    each a float64 quadrature of pdf·cos·cos/r² — Gauss–Legendre in y₁ over ±10σ, split at the
    shadow line, where y's segment to the receiver crosses z = t_b at x = 0
    (y₁ = −a·t_b/(d − t_b)), and Gauss–Hermite in y₂."""
    xl, wl = np.polynomial.legendre.leggauss(nodes)
    z2, w2 = np.polynomial.hermite_e.hermegauss(nodes)
    y2 = sigma * z2

    def part(lo, hi):
        if hi <= lo:
            return 0.0
        y1 = 0.5 * (hi - lo) * xl + 0.5 * (hi + lo)
        w1 = 0.5 * (hi - lo) * wl * np.exp(-0.5 * (y1 / sigma) ** 2)
        dx = ai - y1[:, None]
        r2 = dx * dx + y2[None, :] ** 2 + d * d
        return float(np.sum(w1[:, None] * w2[None, :] * d * d / (r2 * r2)))
    out = []
    for ai in np.atleast_1d(a):
        c = min(max(-ai * t_b / (d - t_b), -10 * sigma), 10 * sigma)
        lit = part(c, 10 * sigma)
        out.append(lit / (lit + part(-10 * sigma, c)))
    return np.array(out)


def test_edge_penumbra_matches_quadrature():
    sigma, d, t_b = 0.2, 2.0, 0.6
    a = np.linspace(-1.0, 1.0, 21)
    rsm = _gaussian_emitter(sigma)
    nrm = np.tile([0.0, 0.0, -1.0], (a.size, 1))
    gb = GBuffer(np.stack([a, np.zeros_like(a), np.full_like(a, d)], -1), nrm, nrm,
                 np.ones((a.size, 3)), np.zeros((a.size, 3)), 0.5)
    half_plane = synthetic.Quad((-20.0, -20.0, t_b), (20.0, 0, 0), (0, 40.0, 0))
    free = reference.vpl_brute_force(gb, rsm).diffuse[:, 0]
    shadowed = reference.vpl_brute_force(gb, rsm, occluders=_occluders([half_plane])).diffuse[:, 0]
    v = shadowed / free
    expect = penumbra_quadrature(a, sigma, d, t_b)
    np.testing.assert_allclose(v, expect, atol=0.01)
    # and the closed form of visibility.md §2 at small σ/d: V = Φ(a·t_b/((d − t_b)σ))
    phi = 0.5 * (1.0 + np.vectorize(math.erf)(a * t_b / ((d - t_b) * sigma) / math.sqrt(2.0)))
    np.testing.assert_allclose(expect, phi, atol=0.03)
    assert v[0] < 0.05 and v[-1] > 0.95


def test_occlusion_possible_only_outside_convex_rooms():
    """core.visibility.occlusion_possible: False (visibility skipped, exactly) only where every
    vertex lies in front of every triangle's plane; the oracle agrees on those scenes."""
    from vsgl_addon.core.visibility import occlusion_possible
    quads, light, cam = synthetic.wall_and_floor()
    assert not occlusion_possible(synthetic.quad_triangles(quads))
    blocker = synthetic.Quad((0.3, -1.2, 0.0), (0, 0, 1.2), (0, 1.5, 0))
    assert occlusion_possible(synthetic.quad_triangles(quads + [blocker]))
    flipped = [synthetic.Quad(q.corner, q.edge_v, q.edge_u) for q in quads]      # normals outward
    assert occlusion_possible(synthetic.quad_triangles(flipped))
    Q = synthetic.Quad                                                     # normals inward
    box = [Q((0, 0, 0), (4, 0, 0), (0, 4, 0)), Q((0, 0, 3), (0, 4, 0), (4, 0, 0)),
           Q((0, 0, 0), (0, 0, 3), (4, 0, 0)), Q((0, 4, 0), (4, 0, 0), (0, 0, 3)),
           Q((0, 0, 0), (0, 4, 0), (0, 0, 3)), Q((4, 0, 0), (0, 0, 3), (0, 4, 0))]
    assert not occlusion_possible(synthetic.quad_triangles(box))          # inside a closed box
    assert not occlusion_possible(np.zeros((0, 3, 3)))


def test_caster_proxy_keeps_walls_and_surfaces():
    """core.visibility.caster_proxy: a finely meshed floor stays exactly on its plane, a thin
    (1 cm) wall simplified at a 5 cm cell still blocks every segment through it (ray cast), and
    the triangle count drops."""
    from vsgl_addon.core.visibility import caster_proxy

    def grid(n, o, u, v):
        i, j = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
        p = lambda a, b: o + np.multiply.outer(a / n, u) + np.multiply.outer(b / n, v)  # noqa: E731
        a, b, c, d = p(i, j), p(i + 1, j), p(i + 1, j + 1), p(i, j + 1)
        return np.concatenate([np.stack([a, b, c], -2).reshape(-1, 3, 3), np.stack([a, c, d], -2).reshape(-1, 3, 3)])
    floor = grid(64, np.array([-2.0, -2.0, 0.0]), np.array([4.0, 0, 0]), np.array([0, 4.0, 0]))
    tri, nrm = caster_proxy(floor, 0.2)
    assert len(tri) < len(floor) / 10 and np.all(tri[..., 2] == 0.0) and np.allclose(np.abs(nrm[:, 2]), 1.0)
    wall = np.concatenate([grid(40, np.array([0.0, -2, 0]), np.array([0, 4.0, 0]), np.array([0, 0, 2.5])),
                           grid(40, np.array([0.01, -2, 0]), np.array([0, 0, 2.5]), np.array([0, 4.0, 0]))])
    tri, _ = caster_proxy(wall, 0.05)
    assert len(tri) < len(wall)
    rng = np.random.default_rng(1)
    a = np.stack([np.full(500, -1.0), rng.uniform(-1.8, 1.8, 500), rng.uniform(0.1, 2.4, 500)], -1)
    b = a * np.array([-1.0, 1.0, 1.0]) + rng.normal(0, 0.2, (500, 3)) * np.array([0, 1, 1])
    b[:, 1:] = np.clip(b[:, 1:], [-1.8, 0.1], [1.8, 2.4])
    assert raycast.Occluders(tri, engine="embree").blocked(a, b).all()
