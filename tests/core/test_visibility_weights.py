"""The visibility ratio's weights follow what each VSGL contributes to the shading (issue 27).

With a binary visibility per VSGL the ratio of Heitz et al. 2018 is exact when its weights are
the shading's own pair contributions: ``R·U(all) = U(visible ones)``. A flat floor cluster lights
a wall's foot beside it by its rectangle's form factor (tests/core/test_near_field.py), where
Eq. 3's ball at its centre, grazing, gives it almost nothing; occluding it there must darken
the foot by its share of the shading, not leave the far cluster's visibility alone in the ratio.
"""
import dataclasses

import numpy as np
import pytest

from vsgl_addon.core import shading, visibility, vsgl
from vsgl_addon.core.numerics import normalize
from vsgl_addon.core.shading import GBuffer

from test_near_field import RECEIVERS, floor_rsm

# the wall's foot at 2 cm and 0.3 m, a tilted receiver above the floor, 5 mm above its edge
NEAR = [0, 1, 6, 12]


def wall_rsm(n=16):
    """A 2 × 2 m wall at x = −6 facing +x, lit uniformly: the far cluster."""
    ys, zs = np.meshgrid((np.arange(n) + 0.5) / n * 2 - 1, (np.arange(n) + 0.5) / n * 2)
    pos = np.stack([np.full(n * n, -6.0), ys.ravel(), zs.ravel()], -1)
    ones = np.ones((n * n, 3))
    nx = np.tile([1.0, 0.0, 0.0], (n * n, 1))
    return vsgl.RSM(pos, nx, 0.8 * ones, 0 * ones, np.ones(n * n), 3.0 * (4.0 / (n * n)) * ones, nx, (n, n))


@pytest.mark.parametrize("model", ["planar", "pg2015"])
def test_the_ratio_follows_a_nearby_flat_clusters_visibility(model):
    """Floor cluster occluded (V = 0), far wall cluster visible (V = 1): the diffuse ratio at the
    receivers beside the floor is the far cluster's share of the shading within 0.01."""
    floor_vs = vsgl.generate(floor_rsm(), "two")
    wall_vs = vsgl.generate(wall_rsm(), "two")
    origin = floor_vs.origin
    vs = vsgl.VSGLSet.concatenate([floor_vs, wall_vs.about(origin)])
    far = np.arange(len(vs)) >= len(floor_vs)
    p = np.array([RECEIVERS[i][0] for i in NEAR])
    nn = normalize(np.array([RECEIVERS[i][1] for i in NEAR], float))
    m = len(NEAR)
    g = GBuffer(p, nn, nn, np.ones((m, 3)), np.zeros((m, 3)), np.ones(m))
    everything = shading.shade(g, vs, model, dtype=np.float64).diffuse[:, 0]
    visible = shading.shade(g, dataclasses.replace(vs, power=vs.power * far[:, None]), model,
                            dtype=np.float64).diffuse[:, 0]
    share = visible / everything
    floor = shading.variance_floor(vs, np.float64)
    box = shading.planar_boxes(vs, np.float64) if model == "planar" else None
    spread = shading.planar_spread(vs, np.float64) if model == "planar" else None
    wd, _ = visibility.ratio_weights(p - origin, nn, nn, np.ones(m), vs, floor, box, spread)
    ratio = wd[:, far].sum(1) / wd.sum(1)
    print(np.c_[share, ratio])
    assert np.all(share > 0.02) and np.all(share < 0.98), share     # both clusters matter
    assert np.all(np.abs(ratio - share) < 0.01), np.c_[share, ratio]
