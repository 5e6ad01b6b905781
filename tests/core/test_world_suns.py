"""The world's suns (scene/world.world_suns) and its turned map (scene/world.Environment), pure
numpy: against float64 quadrature over the map's pixels (Cycles' equirectangular directions,
written out here), np.interp's periodic linear interpolation, and a bounded memory."""
import tracemalloc

import numpy as np
import pytest

from vsgl_addon.scene.world import SUN_GRID, Environment, world_suns


def pixel_directions(h, w):
    """Directions (h, w, 3) and solid angles (h, w) of an equirectangular map's pixel centres,
    rows from −Z up: Cycles' direction_to_equirectangular inverted (u = ½ − atan2(y, x)/2π,
    v = ½ + asin(z)/π)."""
    u, v = np.meshgrid((np.arange(w) + 0.5) / w, (np.arange(h) + 0.5) / h)
    azimuth, elevation = 2 * np.pi * (0.5 - u), np.pi * (v - 0.5)
    d = np.stack([np.cos(elevation) * np.cos(azimuth), np.cos(elevation) * np.sin(azimuth), np.sin(elevation)], -1)
    return d, np.cos(elevation) * (2 * np.pi / w) * (np.pi / h)


def env(rgb, shift=0.0):
    return Environment(("test",), np.asarray(rgb, np.float32), 1.0, shift)


@pytest.mark.parametrize("h,w", [(32, 64), (512, 1024)])      # cut at pixels / at 2×2 blocks
def test_suns_sum_the_maps_irradiance_exactly(h, w):
    rng = np.random.default_rng(3)
    rgb = rng.random((h, w, 3)) ** 4 * np.linspace(0.2, 3.0, h)[:, None, None]
    d, omega = pixel_directions(h, w)
    suns = world_suns(env(rgb), 16)
    assert len(suns) == 16
    total = (rgb.astype(np.float32).astype(np.float64) * omega[..., None]).reshape(-1, 3).sum(0)
    assert np.allclose(sum(s["irradiance"] for s in suns), total, rtol=1e-9)
    # every sun within a factor 2.5 of an equal share of the luminance power (a median cut)
    lum = np.array([s["irradiance"] @ [0.2126, 0.7152, 0.0722] for s in suns])
    assert lum.max() < 2.5 * lum.mean() and lum.min() > lum.mean() / 2.5


@pytest.mark.parametrize("h,w", [(32, 64), (512, 1024)])
def test_a_bright_texel_is_one_exact_sun(h, w):
    """One lit pixel in a black map: one sun, the pixel's irradiance along its direction (the
    whole block around it is black, so a block cut loses nothing)."""
    i, j = int(0.7 * h), int(0.3 * w)
    rgb = np.zeros((h, w, 3))
    rgb[i, j] = (4.0, 2.0, 1.0)
    d, omega = pixel_directions(h, w)
    suns = world_suns(env(rgb), 8)
    assert len(suns) == 1
    assert np.allclose(suns[0]["irradiance"], rgb[i, j] * omega[i, j], rtol=1e-12)
    assert np.allclose(-suns[0]["axis"], d[i, j], atol=1e-12)


@pytest.mark.parametrize("color", [(0.4, 0.6, 1.0), (0.3, 0.5, 1.0), (0.05, 0.05, 0.05)])
def test_constant_sky_is_eight_equal_octants(color):
    """A constant sky (its colour float32, as Blender's sockets hold it) as 8 suns: the octants,
    each 4π/8 of the colour, along the octant's mean direction (1, 1, 1)/√3 — whatever the
    rounding of the power sums (a cut always taking the line past the median gave suns of 0.85
    to 1.17 of an octant's share)."""
    c = np.array(color, np.float32).astype(np.float64)
    suns = world_suns(Environment(("constant",), np.broadcast_to(c, (32, 64, 3)), 1.0), 8)
    assert len(suns) == 8
    for s in suns:
        assert np.allclose(s["irradiance"], 4 * np.pi / 8 * c, rtol=2e-3)
        assert np.allclose(np.abs(s["axis"]), 1 / np.sqrt(3), atol=2e-3)


@pytest.mark.parametrize("shift", [0.0, 5.0, 13.37, 63.9])
def test_turned_map_is_the_periodic_linear_interpolation(shift):
    """The radiance at column j is the map's at j + shift, linearly interpolated between pixel
    centres and periodic in u (Cycles' Linear interpolation of an environment)."""
    h, w = 4, 64
    rgb = np.random.default_rng(1).random((h, w, 3))
    got = env(rgb, shift).radiance()
    x = np.arange(w) + shift
    want = np.stack([[np.interp(x, np.arange(w), rgb[r, :, c].astype(np.float32), period=w) for c in range(3)]
                     for r in range(h)], 0).transpose(0, 2, 1)
    assert np.allclose(got, want, rtol=0, atol=1e-12)


def peak_bytes(h, w):
    rgb = np.random.default_rng(0).random((h, w, 4), dtype=np.float32)
    tracemalloc.start()
    try:
        world_suns(env(rgb), 32)
        return tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()


def test_suns_of_a_large_map_take_bounded_memory():
    """A map beyond SUN_GRID is read in row chunks into block sums: the peak does not grow with
    the map (the float64 cut this replaces held several float64 copies of it: 8K, GBs)."""
    small, large = peak_bytes(512, 1024), peak_bytes(1024, 2048)
    assert 1024 > SUN_GRID[0]
    assert large < 16 * 2 ** 20 and large < 1.25 * small, (small, large)
