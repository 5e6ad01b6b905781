"""The visibility maps always fit their atlas (issue 26, defect 4): Shadow Maps × Shadow Map Size
beyond the atlas gives fewer, shared maps and a message, never ValueError. The truth is the atlas
layout itself — the largest map count :func:`atlas_layout` accepts at a resolution, found here by
bisection — not the rule build_maps uses."""
import numpy as np
import pytest

from vsgl_addon.core import visibility as cvis
from vsgl_addon.core.vsgl import DIFFUSE, VSGLSet


def _vsgls(k, seed=0):
    rng = np.random.default_rng(seed)
    axis = rng.normal(size=(k, 3))
    axis /= np.linalg.norm(axis, axis=1, keepdims=True)
    return VSGLSet(origin=np.zeros(3), mean=rng.uniform(-2.0, 2.0, (k, 3)), variance=rng.uniform(1e-3, 0.05, k),
                   axis=axis, sharpness=np.full(k, 2.0), power=rng.uniform(0.1, 1.0, (k, 3)),
                   component=np.full(k, DIFFUSE), texels=np.full(k, 4))


def _most_that_fit(resolution):
    """The largest map count atlas_layout accepts at ``resolution`` (bisection on its ValueError)."""
    lo, hi = 1, 1 << 24
    while lo < hi:
        mid = (lo + hi + 1) // 2
        try:
            cvis.atlas_layout(mid, resolution)
            lo = mid
        except ValueError:
            hi = mid - 1
    return lo


@pytest.mark.parametrize("k,resolution,max_maps", [(1536, 256, 1024), (1200, 256, 1024), (700, 224, 1024),
                                                   (2000, 200, 1024), (1536, 128, 1024), (300, 256, 1024)])
def test_clamped_maps_fit_the_atlas_and_every_vsgl_keeps_a_map(k, resolution, max_maps):
    vs = _vsgls(k)
    fit = _most_that_fit(resolution)
    maps = cvis.build_maps(vs, resolution=resolution, max_maps=max_maps)
    h, w = maps.shape                                   # raised ValueError before the clamp
    assert h <= 16384 and w <= 16384
    assert 0 < maps.count <= fit
    assert maps.index.shape == (k,) and maps.index.min() >= 0 and maps.index.max() < maps.count
    assert np.all(np.bincount(maps.index, minlength=maps.count) > 0)     # no empty map
    org = maps.tile_origins()
    assert org[:, 0].max() + 6 * resolution <= w and org[:, 1].max() + resolution <= h
    clamped = min(k, max_maps) > fit
    assert bool(maps.warnings) == clamped
    if clamped:
        # as many maps as fit (k-means keeps them all on well-spread VSGLs), and the message says so
        assert maps.count == fit
        assert f"{maps.count}" in maps.warnings[0] and f"{max_maps}" in maps.warnings[0]


def test_clamp_is_deterministic_and_shrinks_with_the_map_size():
    vs = _vsgls(1536, seed=3)
    a = cvis.build_maps(vs, resolution=256, max_maps=1024)
    b = cvis.build_maps(vs, resolution=256, max_maps=1024)
    np.testing.assert_array_equal(a.index, b.index)
    np.testing.assert_array_equal(a.centre, b.centre)
    fit = cvis.build_maps(vs, resolution=256, max_maps=cvis.atlas_capacity(256))   # the same rule
    np.testing.assert_array_equal(a.index, fit.index)
    np.testing.assert_array_equal(a.centre, fit.centre)
    counts = [cvis.build_maps(vs, resolution=r, max_maps=1024).count for r in (224, 240)] + [a.count]
    assert counts == [_most_that_fit(r) for r in (224, 240, 256)] and counts == sorted(counts, reverse=True)
