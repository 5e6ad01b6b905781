"""Objects' ray visibility against Cycles one bounce, on the material bench's lit wall + floor
(bench/material_scene.py: the floor is lit only by the wall's bounce): an object hidden from
glossy (diffuse) rays casts no glossy (diffuse) bounce, and one hidden from the camera is not in
the G-buffer but still bounces light.

Cycles decides visibility by the lobe a ray was *sampled* from but splits a path into the Diffuse
and Glossy passes by the closures' *evaluations* in that direction, so with the wall hidden from
glossy rays 30 % of its Glossy pass survives (diffuse-sampled rays that the glossy closure also
reflects) and its Diffuse pass loses 13 % (glossy-sampled rays the diffuse closure evaluated).
Per pass Cycles is therefore no oracle here; what the image shows — the total — is: VSGL drops
the hidden term entirely, and its total falls by the same fraction as Cycles' (measured 0.69
against 0.71 for glossy, 0.31 against 0.30 for diffuse)."""
import os
import sys

import bpy
import numpy as np
import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(ROOT, "bench"))
import material_response as mr  # noqa: E402

W, H, SPP = 48, 27, 128


@pytest.fixture
def room(vsgl_module):
    bpy.ops.wm.read_homefile(use_empty=True)
    scene = mr.build_scene(0.0, 0.3, 1.5, 30.0, W, H)
    if bpy.context.window is not None:
        bpy.context.window.scene = scene
    return scene


def means(scene, tmp, engine):
    if engine == "CYCLES":
        halves, _ = mr.cycles_components(scene, str(tmp), SPP)
        return {k: float(np.mean(v[0] + v[1]) / 2) for k, v in halves.items()}
    imgs, _, _, _ = mr.vsgl_components(scene, str(tmp), "VSGL")
    return {k: float(np.mean(v)) for k, v in imgs.items()}


@pytest.mark.parametrize("hidden, gone, kept", [("visible_glossy", "glossy", "diffuse"),
                                                ("visible_diffuse", "diffuse", "glossy")])
def test_hidden_object_casts_no_such_bounce(room, tmp_path, hidden, gone, kept):
    base = {e: means(room, tmp_path / e, e) for e in ("VSGL", "CYCLES")}
    setattr(bpy.data.objects["Wall"], hidden, False)
    got = {e: means(room, tmp_path / f"{e}h", e) for e in ("VSGL", "CYCLES")}
    assert base["VSGL"][gone] > 0 and base["CYCLES"][gone] > 0
    assert got["VSGL"][gone] == 0.0                                  # the wall was the only source
    # the same light, clustered with half the budget (frame/drawlist.receiver_faces splits it by class):
    # the planar model's boxes follow the clusters (measured 1.7 % on the glossy term, 0.1 % with
    # the paper's balls)
    assert got["VSGL"][kept] == pytest.approx(base["VSGL"][kept], rel=2.5e-2)
    assert got["CYCLES"][gone] < 0.5 * base["CYCLES"][gone]           # Cycles drops it too (see above)

    def kept_share(e):
        return (got[e]["diffuse"] + got[e]["glossy"]) / (base[e]["diffuse"] + base[e]["glossy"])
    assert kept_share("VSGL") == pytest.approx(kept_share("CYCLES"), rel=0.1)


def frame(scene, path):
    """(VSGL Diffuse, Normal) of one VSGL render."""
    from run import read_exr_layer
    mr.render_exr(scene, str(path))
    return read_exr_layer(str(path), "VSGL Diffuse"), read_exr_layer(str(path), "Normal", ("X", "Y", "Z"))


def test_object_hidden_from_camera_still_bounces(room, tmp_path):
    room.render.engine = "VSGL"
    room.vsgl.direct_source = "NONE"
    room.vsgl.tile_culling = False              # culling's tiles would see different pixels
    base, n_base = frame(room, tmp_path / "a.exr")
    bpy.data.objects["Wall"].visible_camera = False
    got, n_got = frame(room, tmp_path / "b.exr")
    wall = n_base[..., 1] < -0.5                 # the wall faces −y, the floor +z
    floor = (n_base[..., 2] > 0.5) & (n_got[..., 2] > 0.5)
    assert wall.any() and floor.any()
    assert not np.any(n_got[wall][:, 1] < -0.5)  # no wall pixel is left
    # the wall still bounces light onto the floor, exactly as before
    assert got[floor].mean() > 0
    np.testing.assert_allclose(got[floor], base[floor], rtol=1e-5, atol=1e-9)
