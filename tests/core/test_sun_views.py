"""A sun's camera-fitted view and the whole view behind it (frame/views.sun_views,
core/lights.hole_weight): exact tiling of the beam, continuity, the fall-back to the whole scene."""
import numpy as np
import pytest

from vsgl_addon.core import lights as L
from vsgl_addon.frame import views
from vsgl_addon.frame.projection import look_at, orthographic

RADIUS, RES = 20.0, 64


def sun_face():
    axis = np.array([0.3, 0.2, -1.0]) / np.linalg.norm([0.3, 0.2, -1.0])
    return orthographic(RADIUS, 0.02, 80.0) @ look_at(-2.0 * RADIUS * axis, axis, (0, 0, 1)), axis


@pytest.mark.parametrize("hole", [(3.2, 10.7, 40.1, 33.9), (0.0, 0.0, 64.0, 64.0), (-5.0, 60.5, 70.0, 90.0)])
def test_hole_weight_removes_exactly_the_hole_area(hole):
    """Σ(1 − w) over the face is the hole's area inside the face, and 0 ≤ w ≤ 1."""
    w = L.hole_weight(RES, hole)
    x0, y0, x1, y1 = np.clip(hole, 0.0, RES)
    assert w.min() >= 0.0 and w.max() <= 1.0
    assert float((1.0 - w).sum()) == pytest.approx(max(x1 - x0, 0.0) * max(y1 - y0, 0.0), abs=1e-9)


def test_fitted_view_holds_the_receivers_and_moves_continuously():
    """Receivers in a 2 m blob: the fitted window holds their quantile box grown by the reach, the
    whole view keeps the rest (its share of the VSGLs below FAR_SHARE); moving the receivers 1 mm
    moves the window by about 1 mm (no jump), in world units."""
    vp, axis = sun_face()
    rng = np.random.default_rng(1)
    rec = rng.uniform(-1.0, 1.0, (4000, 3))
    whole = (np.array([-0.9, -0.8]), np.array([0.9, 1.0]))
    out = views.sun_views(vp, whole, rec, axis, RADIUS, RES)
    assert len(out) == 2
    (lo, hi, share, hole), (lo_w, hi_w, far, far_hole) = out
    assert hole is None and far_hole is not None and 0.0 < far < views.FAR_SHARE and share == pytest.approx(1 - far)
    ndc = rec @ vp[:2, :3].T + vp[:2, 3]
    q = np.quantile(ndc, views.RECEIVER_QUANTILES, axis=0)
    assert np.all(lo <= q[0]) and np.all(hi >= q[1])
    moved = views.sun_views(vp, whole, rec + 1e-3, axis, RADIUS, RES)[0]
    assert np.abs(np.concatenate([moved[0] - lo, moved[1] - hi])).max() * RADIUS < 3e-3


def test_receivers_filling_the_scene_fall_back_to_one_view_continuously():
    """As the receivers spread over the whole window the fitted view grows to it: the whole
    view's share falls to 0 with its uncovered area, then only the whole view is left."""
    vp, axis = sun_face()
    rng = np.random.default_rng(2)
    base = rng.uniform(-1.0, 1.0, (4000, 3))
    whole = (np.array([-0.5, -0.5]), np.array([0.5, 0.5]))
    shares = []
    for spread in np.linspace(0.5, 6.0, 400):
        out = views.sun_views(vp, whole, base * spread, axis, RADIUS, RES)
        shares.append(out[1][2] if len(out) == 2 else 0.0)
    assert shares[-1] == 0.0 and shares[0] > 0.0
    assert np.all(np.abs(np.diff(shares)) < 0.01)      # no jump: small steps of the spread move it little
