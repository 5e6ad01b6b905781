"""The visibility ratio's weights follow what each cluster contributes to the shading.

With a binary visibility per cluster the ratio of Heitz et al. 2018 is exact when its weights are
the shading's own pair contributions: ``R·U(all) = U(visible ones)``. The ratio's weights are
Eq. 3's, the ``pg2015`` receiver's (core/visibility.ratio_weights): under that model, a floor
cluster beside a wall's foot and a far wall cluster, one occluded, must share the ratio as they
share the shading. (Under the planar model a flat cluster lights a wall's foot beside it by its
rectangle's form factor, which Eq. 3 does not follow; over the visibility clusters, four to a
VSGL, that moved the standard shots' shadowed/unshadowed energy by at most 0.6 %,
docs/visibility.md.)
"""
import dataclasses

import numpy as np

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


def test_the_ratio_follows_a_nearby_flat_clusters_visibility():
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
    everything = shading.shade(g, vs, "pg2015", dtype=np.float64).diffuse[:, 0]
    visible = shading.shade(g, dataclasses.replace(vs, power=vs.power * far[:, None]), "pg2015",
                            dtype=np.float64).diffuse[:, 0]
    share = visible / everything
    floor = shading.variance_floor(vs, np.float64)
    wd, _ = visibility.ratio_weights(p - origin, nn, nn, np.ones(m), vs, floor)
    ratio = wd[:, far].sum(1) / wd.sum(1)
    print(np.c_[share, ratio])
    assert np.all(share > 0.02) and np.all(share < 0.98), share     # both clusters matter
    assert np.all(np.abs(ratio - share) < 0.01), np.c_[share, ratio]
