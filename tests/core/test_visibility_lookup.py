"""The visibility lookup's two rules besides the texel's depth (core/visibility.py): a texel whose
surface lies beyond the receiver's plane is compared with the receiver itself, and a receiver
behind a cluster gets nothing from it. The truth is the geometry of each case, built by hand."""
import numpy as np

from vsgl_addon.core import visibility as cvis
from vsgl_addon.core.vsgl import DIFFUSE, VSGLSet

R = 32


def _maps(depth_px):
    """One map at the origin, resolution 32, empty but for its +x face at axial depth ``depth_px``
    (a wall x = depth_px across that face)."""
    atlas = np.full((R, 6 * R), cvis.FAR, np.float32)
    atlas[:, 0:R] = depth_px
    return cvis.Maps(np.zeros((1, 3)), np.array([[1.0, 0.0, 0.0]]), np.array([0]), R, 1e-6, atlas=atlas)


def test_a_surface_beyond_the_receivers_plane_is_compared_with_the_receiver():
    """A receiver on a floor z = −0.464 at x = 7.14, behind a wall x = 6.55: its texel's centre ray
    (v = −0.094 against the receiver's −0.065) meets the floor's plane at depth 4.95, before the
    wall, so the plane's depth alone says nothing blocks (a table top against a wall was lit
    through it on Veach Ajar). The texel holds the wall, beyond that plane: not the receiver's own
    surface, so the receiver's depth less a texel's width (7.14 · (1 − 2/32) = 6.69) decides —
    blocked. Where the texel holds the floor itself (depth 4.95, the plane's), nothing blocks: the
    receiver-plane depth keeps its purpose; nor where the wall lies within a texel's width of the
    receiver (6.8) or past it (7.5)."""
    x = np.array([[7.14, 0.0, -0.065 * 7.14]])
    n = np.array([[0.0, 0.0, 1.0]])
    ray = np.array([1.0, 0.0, -0.09375])                   # the texel's centre ray (texel 14)
    plane = -x[0, 2] / 0.09375
    assert np.floor((x[0, 2] / x[0, 0] * 0.5 + 0.5) * R) == 14 and np.isclose(-plane * ray[2], -x[0, 2])
    assert cvis.pairwise_visibility(_maps(6.55), np.array([0]), x, n)[0] == 0.0
    assert cvis.pairwise_visibility(_maps(plane), np.array([0]), x, n)[0] == 1.0
    assert cvis.pairwise_visibility(_maps(6.8), np.array([0]), x, n)[0] == 1.0    # within a texel
    assert cvis.pairwise_visibility(_maps(7.5), np.array([0]), x, n)[0] == 1.0    # the wall past it


def _cluster(thickness):
    """One diffuse cluster on a wall x = 0 facing +x (σ² 0.5 in its plane), ``thickness`` its
    texels' deviation along the normal (0: flat; a fold over an edge has some)."""
    cov = np.array([[thickness ** 2, 0.5, 0.5, 0.0, 0.0, 0.0]])
    return VSGLSet(origin=np.zeros(3), mean=np.zeros((1, 3)), variance=np.array([0.5]),
                   axis=np.array([[1.0, 0.0, 0.0]]), sharpness=np.array([2.0]), power=np.ones((1, 3)),
                   component=np.array([DIFFUSE]), texels=np.array([16]), normal=np.array([[1.0, 0.0, 0.0]]),
                   covariance=cov)


def test_nothing_is_lit_behind_a_cluster():
    """An empty map sees nothing (V = 1 everywhere) — also past the wall the cluster lies on, where
    the map's own culled surface is the wall's other face. Behind a flat cluster's plane V = 0;
    a folded cluster of thickness s keeps its light within κs (κ = BEHIND_SPREADS) behind it."""
    xs = np.array([[1.0, 0.0, 0.0], [-0.05, 0.0, 0.0], [-0.5, 0.3, 0.0], [-3.0, 0.0, 1.0]])
    n = np.tile([[1.0, 0.0, 0.0]], (4, 1))
    for thickness, want in ((0.0, [1, 0, 0, 0]), (0.2, [1, 1, 0, 0]), (1.0, [1, 1, 1, 0])):
        maps = cvis.build_maps(_cluster(thickness), resolution=R, max_maps=1)
        maps.atlas = np.full(maps.shape, cvis.FAR, np.float32)
        v = cvis.pairwise_visibility(maps, np.zeros(4, int), xs, n)
        assert v.tolist() == want, (thickness, v)
