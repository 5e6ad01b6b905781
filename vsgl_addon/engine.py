"""The VSGL ``RenderEngine``: thin — it delegates to export → frame (raster, VSGL, shading) →
passes, and reports progress, stats and errors. Never calls ``bpy.ops`` and never writes
``bpy.data``: under F12 ``update()`` and ``render()`` run on the render job's thread while the UI
goes on (screen_render.cc render_startjob, run by wm_jobs.cc do_job_thread). ``render()`` reads
the depsgraph's evaluated scene only; the original data it needs (the EEVEE twin, in ``bpy.data``)
is read in ``update()``, which Blender calls under the UI's draw lock "so scene data can be
accessed safely" (render/intern/engine.cc, engine_render_view_layer). The render_pre handler is no
such place: it runs on the job thread too, unlocked (pipeline.cc, RE_RenderFrame)."""
from __future__ import annotations

import time
import traceback

import bpy
import numpy as np

from . import backend, eevee_twin
from .frame import run_frame
from .memory import FrameMemory
from .properties import frame_settings, world_samples
from .scene.cache import free_released, release_render_cache, render_cache
from .scene.export import PANORAMIC_MESSAGE, export_scene, panoramic
from .scene.lights import eevee_node_mismatch

#: the last F12 frame's timings (export included), statistics, cache sync, peak resident memory and
#: (with VSGL_TRACE_MEMORY=1, memory.py) peak Python memory: bench/scene_scale.py and tests read it
LAST_FRAME = {}

PASSES = (("VSGL Indirect", 3, "RGB", "COLOR"), ("VSGL Diffuse", 3, "RGB", "COLOR"),
          ("VSGL Glossy", 3, "RGB", "COLOR"), ("VSGL Direct", 3, "RGB", "COLOR"), ("Depth", 1, "Z", "VALUE"),
          ("Normal", 3, "XYZ", "VECTOR"))

REFERENCE_NO_DIRECT = "Brute-force VPLs draw no direct light: the image holds the indirect light only"


class VSGLRenderEngine(bpy.types.RenderEngine):
    bl_idname = "VSGL"
    bl_label = "VSGL"
    bl_use_preview = False
    bl_use_postprocess = True          # the compositor adds EEVEE's direct pass
    bl_use_gpu_context = True          # the gpu module rasterizes G-buffer and RSMs
    bl_use_shading_nodes_custom = False
    bl_use_eevee_viewport = True

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self.viewport = None     # viewport.ViewportSession of this region (Rendered mode)
        self.twin = eevee_twin.TwinState()   # what compositing does with the EEVEE twin (update())

    # ---- the Rendered viewport (viewport.py): thin glue ----------------------------------

    def view_update(self, context, depsgraph):
        from .viewport import ViewportSession
        if self.viewport is None:
            self.viewport = ViewportSession()
        try:
            self.viewport.update(depsgraph, world_samples(depsgraph.scene))
        except Exception as exc:   # the viewport shows nothing rather than raising every redraw
            self._viewport_failed(exc)
        self.tag_redraw()

    def view_draw(self, context, depsgraph):
        from .viewport import present, view_of
        free_released()          # F12 caches a render handler let go: a GPU context is current here
        if self.viewport is None:
            return
        scene = depsgraph.scene
        try:
            image, more = self.viewport.draw(view_of(context), frame_settings(scene, scene.vsgl.viewport_quality),
                                             int(scene.vsgl.viewport_coarse))
        except Exception as exc:
            self._viewport_failed(exc)
            return
        if image is not None:
            present(self, scene, image, context.region.width, context.region.height)
        last = self.viewport.last
        w, h = last.get("size", (0, 0))
        self.update_stats("", f"VSGL | {'refining' if more else 'done'} | {w}×{h} | "
                          f"{1000 * last.get('total', 0.0):.0f} ms")
        if more:
            self.tag_redraw()

    def _viewport_failed(self, exc):
        msg = f"VSGL viewport failed: {type(exc).__name__}: {exc}"
        print(msg)
        traceback.print_exception(exc)   # the log keeps where it failed; the status bar the message
        self.update_stats("", msg)

    def update_render_passes(self, scene=None, renderlayer=None):
        self.register_pass(scene, renderlayer, "Combined", 4, "RGBA", "COLOR")
        for name, channels, chan_id, kind in PASSES:
            self.register_pass(scene, renderlayer, name, channels, chan_id, kind)

    def update(self, data, depsgraph):
        """Blender's data phase, under the UI's draw lock: read what compositing will do with the
        EEVEE twin (the twin scene and the compositor group are original data, not in the depsgraph)."""
        self.twin = eevee_twin.state(depsgraph.scene)

    def render(self, depsgraph):
        # the render's own evaluated copy: the UI may edit the original scene while this runs
        scene = depsgraph.scene_eval
        # resolution_x/y are the full frame (percentage applied) even with a render border, but
        # the result holds the border's pixels only: w × h is what is written
        region = border_region(scene.render, self.resolution_x, self.resolution_y)
        w, h = region[2:] if region else (self.resolution_x, self.resolution_y)
        layer = depsgraph.view_layer.name
        transparent = scene.render.film_transparent
        memory = FrameMemory().__enter__()
        t_start = time.perf_counter()
        free_released()
        try:
            if panoramic(scene.camera):
                # nothing to rasterize: say so, and write the same black frame every time
                self.report({"WARNING"}, PANORAMIC_MESSAGE)
                return self._write({}, w, h, layer, transparent)
            settings = frame_settings(scene)
            settings.direct, notes = direct_light(scene.vsgl.direct_source, settings.indirect == "reference",
                                                  self.twin)
            for level, msg in notes:
                self.report({level}, msg)
            self.update_stats("", "VSGL | exporting scene")
            t_export = time.perf_counter()
            snapshot = export_scene(depsgraph, self.resolution_x, self.resolution_y, region,
                                    world_samples(scene), cache=render_cache(scene.name, layer),
                                    world=settings.direct)
            t_export = time.perf_counter() - t_export
            mismatch = eevee_node_mismatch(snapshot.lights) if eevee_direct(scene.vsgl.direct_source, self.twin) else None
            if mismatch:
                self.report({"WARNING"}, mismatch)
            memory.sample()
            if self.test_break():
                return self._write({}, w, h, layer, transparent)
            from .gpu.raster import rasterize
            why = None
            if settings.indirect == "reference":
                settings.backend = "numpy"   # the brute-force VPL sum is the core's (numpy) reference
            else:
                settings.backend, why = backend.resolve(settings.backend, settings.precision, settings.model)
            self.update_stats("", f"VSGL | rasterizing, generating, shading ({settings.backend})")
            result = run_frame(snapshot, rasterize, settings,
                               should_stop=self.test_break,
                               progress=lambda f: self.update_progress(0.1 + 0.9 * f))
            for msg in result.messages + ([why] if why else []):
                self.report({"WARNING"}, msg)
            self._write(result.passes, w, h, layer, transparent)
            used, peak, python_peak = memory.figures()
            self.update_memory_stats(memory_used=used, memory_peak=peak)
            t = {"export": t_export, **result.timings}
            LAST_FRAME.clear()
            LAST_FRAME.update(timings=t, stats=result.stats, sync=dict(snapshot.cache.last),
                              peak_mib=python_peak, rss_mib=peak, total=time.perf_counter() - t_start)
            self.update_stats("", "VSGL | {} | {} VSGLs | raster {:.2f}s gen {:.2f}s shade {:.2f}s | total {:.2f}s"
                              .format(settings.backend, result.stats.get("vsgls", 0), t.get("raster", 0), t.get("generate", 0),
                                      t.get("shade", 0), time.perf_counter() - t_start))
            print(f"VSGL timings ({settings.backend}): " + ", ".join(f"{k} {v * 1000:.1f} ms" for k, v in t.items())
                  + f", VSGLs {result.stats.get('vsgls', 0)}, light views {result.stats.get('rsm_faces', 0)}, "
                  + (f"peak Python memory {python_peak:.1f} MiB" if python_peak is not None
                     else f"resident memory {peak:.0f} MiB")
                  + _reuse_note(snapshot.cache.last, result.stats)
                  + _culling_note(result.stats))
        except Exception as exc:  # the image stays valid (black passes) and the user is told why
            from .core.shading import Cancelled
            if isinstance(exc, Cancelled):
                self._write({}, w, h, layer, transparent)
                return
            msg = f"VSGL render failed: {type(exc).__name__}: {exc}"
            traceback.print_exception(exc)   # the log keeps where it failed; the report the message
            self.report({"ERROR"}, msg)
            self.error_set(msg)
            self._write({}, w, h, layer, transparent)
        finally:
            memory.__exit__(None, None, None)
            if self._last_frame_of_job(scene):
                release_render_cache(scene.name, layer)

    def _last_frame_of_job(self, scene):
        """A still, or an animation's last frame: the job's scene cache can go."""
        if not self.is_animation:
            return True
        return scene.frame_current + max(scene.frame_step, 1) > scene.frame_end

    def _write(self, passes, w, h, layer, transparent=False):
        """Write every registered pass (black where missing); never NaN/Inf. With ``transparent``
        (Film > Transparent) Combined's alpha is the camera raster's coverage — 0 on background,
        1 on geometry, as EEVEE and Cycles give — else 1."""
        result = self.begin_result(0, 0, w, h, layer=layer)
        try:
            rl = result.layers[0]
            n = result.resolution_x * result.resolution_y   # the border's pixels when one is set
            depth = passes.get("Depth")
            # no raster (black frame): nothing covered
            covered = depth[:, 0] < 1e10 if depth is not None else np.zeros(n, bool)
            # derived passes (frame/output.Passes) first, so the arrays they are formed from still exist
            for p in sorted(rl.passes, key=lambda q: q.name not in ("Combined", "VSGL Indirect")):
                arr = passes.get(p.name)
                if arr is None:
                    arr = np.zeros((n, p.channels), np.float32)
                    if p.name == "Depth":
                        arr[:] = 1e10
                    elif p.name == "Combined":
                        arr[:, 3] = 1.0
                if p.name == "Combined" and transparent:
                    arr[:, 3] = covered
                arr = np.ascontiguousarray(arr, np.float32)
                np.nan_to_num(arr, copy=False, nan=0.0, posinf=0.0, neginf=0.0)   # in place: no copy
                p.rect.foreach_set(arr.reshape(-1))
                passes.pop(p.name, None)   # release each pass once Blender holds it
        finally:
            self.end_result(result)


def direct_light(source, reference, twin):
    """``(draw, notes)`` for Direct Light ``source``: whether the frame draws VSGL's direct light, and
    the ``(report level, message)`` lines that say what the image holds, given what compositing does
    with the EEVEE twin (``twin``, eevee_twin.TwinState). The brute-force reference draws no direct
    light (frame/reference.reference_frame), so it never falls back to VSGL's; a group of an older VSGL
    adds EEVEE's light whatever ``source`` says, which only a warning can tell."""
    if source == "EEVEE":
        if twin.problem not in (eevee_twin.NOT_SET_UP, eevee_twin.NO_COMPOSITING):
            return False, [("WARNING", twin.problem)] if twin.problem else []
        # nothing adds EEVEE's direct light: VSGL draws its own where the frame can, and says so
        if reference:
            return False, [("WARNING", f"{twin.problem}. {REFERENCE_NO_DIRECT}")]
        return True, [("INFO", eevee_twin.FALLBACK)]
    notes = []
    if twin.ungated:
        notes.append(("WARNING", eevee_twin.ADDED_ANYWAY[source]))
    elif twin.active:
        notes.append(("INFO", eevee_twin.NOT_ADDED))
    if source == "VSGL" and reference:
        notes.append(("WARNING", REFERENCE_NO_DIRECT))
    return source == "VSGL" and not reference, notes


def eevee_direct(source, twin):
    """Whether the composite adds the EEVEE twin's direct light (:func:`direct_light`'s cases)."""
    return twin.ungated or (source == "EEVEE" and twin.problem not in (eevee_twin.NOT_SET_UP,
                                                                       eevee_twin.NO_COMPOSITING))


def border_region(render, width, height):
    """``(x, y, w, h)`` pixels of the render border in a ``width × height`` frame (bottom-left
    origin), or None without one. Blender crops the result to
    ``int(border_min · size) … int(border_max · size)`` in float32 (checked against the size
    ``begin_result`` returns and where an uncropped border lands); a full-frame border is None."""
    if not render.use_border:
        return None
    f = np.float32
    x0, x1 = (int(f(v) * f(width)) for v in (render.border_min_x, render.border_max_x))
    y0, y1 = (int(f(v) * f(height)) for v in (render.border_min_y, render.border_max_y))
    if (x0, y0, x1, y1) == (0, 0, width, height):
        return None
    return x0, y0, max(x1 - x0, 1), max(y1 - y0, 1)


def _reuse_note(sync, stats):
    """The timings line's scene-cache part: meshes read again, RSM faces reused."""
    return (f", meshes read {sync.get('meshes_read', 0)}/{sync.get('meshes', 0)}, "
            f"RSM faces reused {stats.get('rsm_faces_reused', 0)}/{stats.get('rsm_faces', 0)}")


def _culling_note(stats):
    """The timings line's tile-culling part: the share of pairs shaded, or why all were."""
    if "kept_pairs" not in stats:
        return ""
    if stats["kept_pairs"] < 1.0 or stats["cull_would_keep"] >= 1.0:
        return f", tile culling shaded {100 * stats['kept_pairs']:.1f}% of pairs"
    return f", tile culling would shade {100 * stats['cull_would_keep']:.1f}% of pairs: shaded all"
