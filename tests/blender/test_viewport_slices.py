"""The Rendered viewport's refinement (viewport.py), headless: the refined step in bounded slices
that add up to the unsliced image, a selection change that does not restart it, and a failure
reported once instead of on every redraw."""
import numpy as np
import pytest

bpy = pytest.importorskip("bpy")

from test_direct_light import camera_view, lit_scene  # noqa: E402

PKG = "bl_ext.user_default.vsgl.vsgl_addon"


def _session(scene):
    from bl_ext.user_default.vsgl.vsgl_addon.viewport import ViewportSession
    session = ViewportSession()
    session.update(bpy.context.evaluated_depsgraph_get(), scene.vsgl.world_samples)
    return session


def test_refined_step_runs_in_slices_that_add_up_to_the_whole(vsgl_module):
    from bl_ext.user_default.vsgl.vsgl_addon.gpu.context import call_with_gpu_context
    from bl_ext.user_default.vsgl.vsgl_addon.gpu.textures import download
    from bl_ext.user_default.vsgl.vsgl_addon.properties import frame_settings
    scene = lit_scene(occluder=True, world_strength=0.3)
    view, settings = camera_view(scene), frame_settings(scene)

    def whole():
        session = _session(scene)
        session.draw(view, settings, coarse=2, slice_seconds=None)
        image, more = session.draw(view, settings, coarse=2, slice_seconds=None)
        assert not more
        return download(image)

    def sliced():
        session = _session(scene)
        _, more = session.draw(view, settings, coarse=2, slice_seconds=0.0)   # the coarse step: whole
        assert more and session.step == 0
        draws, polls = 0, []
        while more:
            image, more = session.draw(view, settings, coarse=2, slice_seconds=0.0)
            draws += 1
            polls.append(session.polls)
            assert draws < 500, "the refined step never ends"
        return download(image), draws, polls
    ref = call_with_gpu_context(whole)
    img, draws, polls = call_with_gpu_context(sliced)
    # a zero-second slice does one unit of work per redraw: many redraws, each further than the last
    assert draws > 5
    assert all(b > a for a, b in zip(polls[:-2], polls[1:-1]))
    assert np.array_equal(img, ref)


def test_selection_change_does_not_restart_refinement(vsgl_module):
    from bl_ext.user_default.vsgl.vsgl_addon.gpu.context import call_with_gpu_context
    from bl_ext.user_default.vsgl.vsgl_addon.properties import frame_settings
    from bl_ext.user_default.vsgl.vsgl_addon.viewport import feed_updates
    scene = lit_scene(occluder=True)
    view, settings = camera_view(scene), frame_settings(scene)
    session = _session(scene)
    call_with_gpu_context(lambda: session.draw(view, settings, coarse=2))
    version = session.version

    def select():
        for ob in scene.objects:
            ob.select_set(not ob.select_get())
    feed_updates(session, scene, select)
    assert session.version == version
    _, more = call_with_gpu_context(lambda: session.draw(view, settings, coarse=2, slice_seconds=None))
    assert session.step == 1 and not more            # went on to the refined step, not back to coarse

    def move():
        bpy.data.objects["SPOT"].location.x += 0.2
    feed_updates(session, scene, move)
    assert session.version == version + 1             # a real change restarts it

    def hide_from_glossy():
        next(ob for ob in scene.objects if ob.type == "MESH").visible_glossy = False
    feed_updates(session, scene, hide_from_glossy)
    assert session.version == version + 2             # so does a ray-visibility change


def test_cancelled_slices_keep_one_frames_views(vsgl_module):
    """A light dragged while the refined step is sliced: each cancelled slice keeps what it
    finished, but never more than one frame's light views (its faces and visibility maps)."""
    from bl_ext.user_default.vsgl.vsgl_addon.gpu.context import call_with_gpu_context
    from bl_ext.user_default.vsgl.vsgl_addon.properties import frame_settings
    from bl_ext.user_default.vsgl.vsgl_addon.viewport import feed_updates
    scene = lit_scene(occluder=True)
    view, settings = camera_view(scene), frame_settings(scene)
    session = _session(scene)
    sizes, faces = [], []
    for _ in range(4):
        call_with_gpu_context(lambda: session.draw(view, settings, coarse=2))            # coarse, whole
        faces.append(session.last["stats"]["rsm_faces"])  # the refined step has the same faces
        for _ in range(15):                 # zero-second slices: past its light views, not to its end
            call_with_gpu_context(lambda: session.draw(view, settings, coarse=2, slice_seconds=0.0))
        sizes.append(len(session.stores[1].get("views", {})))

        def drag():
            bpy.data.objects["SPOT"].location.x += 0.05
        feed_updates(session, scene, drag)
    assert 0 < max(sizes) <= max(faces) + 1, (sizes, faces)


def test_a_failure_is_reported_once(vsgl_module):
    from bl_ext.user_default.vsgl.vsgl_addon.gpu.context import call_with_gpu_context
    from bl_ext.user_default.vsgl.vsgl_addon.properties import frame_settings
    from bl_ext.user_default.vsgl.vsgl_addon.viewport import View
    scene = lit_scene()
    view, settings = camera_view(scene), frame_settings(scene)
    session = _session(scene)
    calls = []

    def broken(*args, **kw):
        calls.append(1)
        raise RuntimeError("shader exploded")
    session.render = broken
    with pytest.raises(RuntimeError):
        session.draw(view, settings)
    assert session.draw(view, settings) == (None, False) and session.draw(view, settings) == (None, False)
    assert len(calls) == 1
    m = np.array(view.view_matrix)
    m[0, 3] += 0.1
    with pytest.raises(RuntimeError):                  # the view changed: tried again
        session.draw(View(tuple(map(tuple, m)), view.window_matrix, view.width, view.height), settings)
    assert len(calls) == 2

    # a GPU that cannot run the GLSL backend: one clear error, then nothing until a change
    session = _session(scene)
    session.glsl = "no compute shaders"
    with pytest.raises(RuntimeError, match="GLSL backend.*no compute shaders"):
        call_with_gpu_context(lambda: session.draw(view, settings))
    assert call_with_gpu_context(lambda: session.draw(view, settings)) == (None, False)
