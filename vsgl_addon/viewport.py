"""The Rendered viewport: one :class:`ViewportSession` per 3D-view region, fed by the engine's
``view_update`` (scene changes) and ``view_draw`` (redraws); both stay thin (engine.py).

* **Sync on change only.** ``view_update`` reads the depsgraph through the session's own
  scene cache (scene/cache.py): a geometry update re-reads that mesh, a material update recompiles
  that material, a light or object move re-reads matrices only. Navigation never calls it.
* **Per view, per redraw.** ``view_draw`` hands the region's view and projection matrices
  (:class:`View`) to :meth:`ViewportSession.draw`, which swaps them into the last snapshot as
  its camera — navigating re-exports nothing and reuses every light view.
* **Progressive.** After any change (view, scene, settings) the first image is coarse (a
  fraction of the resolution, a quarter of the VSGLs, no indirect shadows: :func:`steps`); the
  refined image follows over the next redraws, which the engine asks for with ``tag_redraw``.
  The refined step runs in slices of about :data:`REFINE_SLICE` seconds (:class:`Slice`), so the
  UI never waits a whole frame: what a slice finished (light views, shading bands) is kept and
  the next slice goes on from there. Each step keeps its own light views (frame.run_frame
  ``store``), so a light move re-renders only that light's RSM faces in both, and a camera move
  none. A view_update that changes nothing the frame reads (a selection change) keeps the
  refinement going; a failure is reported once, not on every redraw, until something changes.
* **Direct light of its own.** EEVEE cannot be layered under a Python engine
  (viewport-and-lights.md §1.6), so the image is the VSGL direct path: lights shadowed by their
  RSM depths, the world as ambient light and background, emission, plus the VSGL indirect term
  (frame.run_frame with ``direct`` and ``present``).
* **The shading popover.** With *Scene Lights* off the scene's lights cast nothing (the world
  still does); with *Scene World* off a uniform grey world of :data:`STUDIO_RADIANCE` × the
  popover's studio-light strength stands in for the HDRI Blender shows there.
"""
from __future__ import annotations

import dataclasses
import time

import numpy as np

from .core.shading import Cancelled
from .reuse import snapshot_key
from .scene.cache import SceneCache
from .scene.world import CONSTANT_GRID

#: radiance of the grey world that stands in when the popover's Scene World is off
STUDIO_RADIANCE = 0.25
#: seconds one redraw spends on the refined step before it hands the UI back
REFINE_SLICE = 0.1


@dataclasses.dataclass(frozen=True)
class View:
    """What one redraw looks through: the region's world → view and projection matrices
    (row-major 4×4 tuples), its size in pixels, and the popover's scene-lights / scene-world
    toggles with its studio-light strength."""
    view_matrix: tuple
    window_matrix: tuple
    width: int
    height: int
    scene_lights: bool = True
    scene_world: bool = True
    studio_strength: float = 1.0


def view_of(context):
    """The :class:`View` of a 3D-view redraw (``context.region_data``, ``region``, shading)."""
    rv3d, region = context.region_data, context.region
    shading = getattr(context.space_data, "shading", None)
    return View(tuple(tuple(r) for r in rv3d.view_matrix), tuple(tuple(r) for r in rv3d.window_matrix),
                int(region.width), int(region.height),
                bool(getattr(shading, "use_scene_lights_render", True)),
                bool(getattr(shading, "use_scene_world_render", True)),
                float(getattr(shading, "studiolight_intensity", 1.0)))


def view_camera(view):
    """A camera dict (scene/export.camera_view's form) of a view's matrices; orthographic when
    the projection's last row is (0, 0, 0, 1)."""
    world = np.linalg.inv(np.array(view.view_matrix, np.float64))
    proj = np.array(view.window_matrix, np.float64)
    return {"projection": proj, "world": world, "position": world[:3, 3].copy(),
            "ortho": bool(abs(proj[3, 3] - 1.0) < 1e-9 and abs(proj[3, 2]) < 1e-9), "forward": -world[:3, 2]}


def steps(settings, coarse):
    """The refinement steps after a change: ``[(pixel scale, FrameSettings)]``, coarse first.
    ``coarse`` is the First Image divisor (1: the refined step only). The image stays on the GPU,
    so both steps are GLSL (:meth:`ViewportSession.draw` checks once that this GPU runs it)."""
    refined = dataclasses.replace(settings, direct=True, present=True, backend="glsl", indirect="vsgl")
    if coarse <= 1:
        return [(1, refined)]
    budget = None if refined.budget is None else (refined.budget[0] / 4.0, refined.budget[1])
    first = dataclasses.replace(refined, vsgl_count=max(2, refined.vsgl_count // 4), budget=budget, visibility="off",
                                area_samples=max(1, refined.area_samples // 2))
    return [(coarse, first), (1, refined)]


def shaded_snapshot(snapshot, view):
    """The snapshot as the popover's toggles light it: without the scene's lights, and/or with
    the stand-in grey world (its bounce suns dropped)."""
    lights, world, key = snapshot.lights, snapshot.world, snapshot.world_key
    if not view.scene_lights:
        lights = [light for light in lights if light.get("world")]
    if not view.scene_world:
        lights = [light for light in lights if not light.get("world")]
        grey = STUDIO_RADIANCE * view.studio_strength
        world, key = np.full(CONSTANT_GRID[::-1] + (3,), grey), ("studio", grey)
    return dataclasses.replace(snapshot, lights=lights, world=world, world_key=key)


class Slice:
    """The ``should_stop`` of one redraw's share of a sliced step: it stops once ``seconds`` have
    passed — but never before it has been polled more often than the slice before it was. The
    frame's polls come in the same order every slice (what a slice finished is reused by the next
    and polled all the same; only reused visibility maps skip their few polls), so every slice
    gets at least one unit of new work done and the step always ends."""

    def __init__(self, seconds, after=0, outer=None):
        self.end, self.after, self.outer, self.polls = time.perf_counter() + seconds, after, outer, 0

    def __call__(self):
        self.polls += 1
        if self.outer is not None and self.outer():
            return True
        return self.polls > self.after and time.perf_counter() > self.end


class ViewportSession:
    """The state one region keeps between redraws: its scene cache, the last snapshot, the light
    views of each refinement step, what the refined step's slices finished, and the image of the
    last step drawn."""

    def __init__(self):
        self.cache = SceneCache()
        self.snapshot = None
        self.key = None                  # the snapshot's content (reuse.snapshot_key)
        self.version = 0                 # bumped by every view_update that changed the content
        self.state = None                # (version, view, settings) of the image in progress
        self.step = -1
        self.image = None
        self.stores = []
        self.partial = {}                # the sliced step's progress (frame.run_frame ``partial``)
        self.polls = 0                   # polls the last cancelled slice got through
        self.failed = False              # the state in progress failed: not retried until it changes
        self.glsl = None                 # None, or why this GPU cannot run the GLSL backend
        self.last = {}                   # the last step's timings and statistics (bench, tests)
        self.messages = []

    def update(self, depsgraph, world_samples):
        """``view_update``: read what changed (scene/cache.py) into a new snapshot; a change the
        frame does not read (selection, a UI property) leaves the image in progress alone."""
        from .scene.export import export_scene
        t0 = time.perf_counter()
        self.snapshot = export_scene(depsgraph, 4, 4, None, world_samples, cache=self.cache, world=True)
        key = snapshot_key(self.snapshot)
        if key != self.key:
            self.key = key
            self.version += 1
        self.last = {"export": time.perf_counter() - t0}

    def draw(self, view, settings, coarse=2, should_stop=None, slice_seconds=REFINE_SLICE):
        """``view_draw``: the image to present (a GPUTexture, or None before any update) and
        whether a refinement step remains (the engine then calls ``tag_redraw``). The refined
        step runs for about ``slice_seconds`` per call (None: whole); a failure raises once and
        then returns the last image until the view, the scene or the settings change."""
        if self.snapshot is None:
            return None, False
        plan = steps(settings, coarse)
        state = (self.version, view, plan)
        if state != self.state:
            self.state, self.step, self.partial, self.polls, self.failed = state, -1, {}, 0, False
        if self.failed or self.step + 1 >= len(plan):
            return self.image, False
        step = self.step + 1
        sliced = step > 0 and slice_seconds is not None
        stop = Slice(slice_seconds, self.polls, should_stop) if sliced else should_stop
        try:
            self._check_glsl(plan[-1][1].model)
            image = self.render(view, plan, step, stop, self.partial if sliced else None)
        except Cancelled:
            if not sliced or (should_stop is not None and should_stop()):
                raise
            self.polls = stop.polls              # the next slice goes further than this one
            return self.image, True
        except Exception:
            self.failed = True
            raise
        self.step, self.image, self.partial, self.polls = step, image, {}, 0
        return self.image, self.step + 1 < len(plan)

    def _check_glsl(self, model):
        """Whether this GPU runs the GLSL backend (backend.resolve), asked once per session: the
        viewport's image stays on the GPU, so without it there is nothing to draw."""
        if self.glsl is None:
            from .backend import resolve
            self.glsl = resolve("GLSL", "float32", model)[1] or ""
        if self.glsl:
            raise RuntimeError(f"the Rendered viewport needs the GLSL backend: {self.glsl}")

    def render(self, view, plan, step, should_stop=None, partial=None):
        """Render refinement step ``step`` of ``plan`` for ``view`` (GPU context required);
        ``partial``: what earlier slices of this step finished (frame.run_frame)."""
        from .frame import run_frame
        from .gpu.raster import rasterize
        scale, settings = plan[step]
        while len(self.stores) < len(plan):
            self.stores.append({})
        w, h = max(1, view.width // scale), max(1, view.height // scale)
        snap = dataclasses.replace(shaded_snapshot(self.snapshot, view), camera=view_camera(view), width=w,
                                   height=h)
        t0 = time.perf_counter()
        result = run_frame(snap, rasterize, settings, should_stop=should_stop, store=self.stores[step],
                           partial=partial)
        self.last = dict(self.last, step=step, size=(w, h), total=time.perf_counter() - t0,
                         timings=result.timings, stats=result.stats, sync=dict(self.cache.last))
        self.messages = result.messages
        return result.image


def feed_updates(session, scene, edit):
    """Apply ``edit`` (main thread) and feed the depsgraph updates it causes to ``session`` as
    Blender feeds ``view_update`` in the UI (a depsgraph_update_post handler): how headless tests
    and bench/viewport_latency.py drive a session. Returns the sync's seconds."""
    import bpy
    spent = []

    def handler(_scene, depsgraph):
        t0 = time.perf_counter()
        session.update(depsgraph, scene.vsgl.world_samples)
        spent.append(time.perf_counter() - t0)
    bpy.app.handlers.depsgraph_update_post.append(handler)
    try:
        edit()
        bpy.context.view_layer.update()
    finally:
        bpy.app.handlers.depsgraph_update_post.remove(handler)
    return sum(spent)


def present(engine, scene, image, width, height):
    """Draw the image over the region (scene-linear; Blender colour-manages the viewport), as the
    RenderEngine template does: display-space shader bound, premultiplied blending."""
    import gpu
    from gpu_extras.presets import draw_texture_2d
    gpu.state.blend_set("ALPHA_PREMULT")
    engine.bind_display_space_shader(scene)
    draw_texture_2d(image, (0, 0), width, height)
    engine.unbind_display_space_shader()
    gpu.state.blend_set("NONE")
