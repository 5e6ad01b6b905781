"""Camera-aware light views (issue 27, deliverable 4): a sun's RSM fitted to where its bounce
reaches the camera's visible receivers (frame/views.sun_views), the whole scene behind it.

    python bench/light_views.py [--scenes window_room sponza_sun] [--truth-res 256] [--frames 3]

Per scene — ``window_room`` (bench/window_room.py, 96×54) and ``sponza_sun``
(../shared/scenes/README.md, 192×108; skipped where the folder is absent) — before (the sun's
view fitted to the whole scene: ``fit_camera=False``) and after (the default):

* the VSGL default image with indirect shadows off against the truth of the bounce: the engine's
  brute force over a ``--truth-res``² whole-scene RSM, fitting off, shadows off — image-mean
  ratio and relMSE (core.metrics.relmse of both images over the truth's mean: ε is then 1 % of
  the mean²); in the window room also with indirect shadows on (visibility maps) against the
  ray-cast brute force;
* the sun's texels that land on surfaces the camera sees (the texel's point is the G-buffer's
  point of the pixel it projects to, within 2 % of its depth), and in the window room those on
  the sunlit floor patch; what the whole view behind carries (the brute force's share from it:
  what a view without it would cut);
* the cost: the camera, raster and generate stages (GLSL, median of ``--frames``);
* continuity: the camera moved 1 cm a frame for 4 frames — the mean |ΔI| between frames over the
  image mean, after and before (the before column is the motion's own change).
GLSL backend throughout (the product's); the brute force is NumPy's.
"""
import argparse
import os
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
sys.path.insert(0, ROOT)
sys.path.insert(0, HERE)

import real_shots  # noqa: E402


def sponza_sun(width, height):
    """The standard shot ``sponza_sun`` (real_shots), rendered as a still at ``width × height``."""
    from vsgl_addon.demo import still_settings
    scene = real_shots.build("sponza_sun")
    still_settings(scene, width, height)
    return scene


def normalised_relmse(img, truth):
    from vsgl_addon.core.metrics import relmse
    m = max(float(truth.mean()), 1e-30)
    return relmse(img / m, truth / m)


def camera_seen(snapshot, origin, gbuf, points):
    """Which frame-local ``points`` the camera sees: the pixel each projects to holds a point
    within 2 % of its depth (5 mm at least)."""
    from vsgl_addon.frame.drawlist import camera_view_proj
    w, h = snapshot.width, snapshot.height
    clip = points @ camera_view_proj(snapshot, origin)[:, :3].T + camera_view_proj(snapshot, origin)[:, 3]
    ok = clip[:, 3] > 1e-9
    ndc = clip[:, :2] / np.where(ok, clip[:, 3], 1.0)[:, None]
    ok &= np.all(np.abs(ndc) < 1.0, axis=1)
    px = np.clip(((ndc[:, 0] + 1) * 0.5 * w).astype(int), 0, w - 1)
    py = np.clip(((ndc[:, 1] + 1) * 0.5 * h).astype(int), 0, h - 1)
    k = py * w + px
    eye = snapshot.camera["position"] - origin
    depth = np.linalg.norm(points - eye, axis=1)
    near = np.linalg.norm(gbuf.position[k] - points, axis=1) <= np.maximum(0.02 * depth, 5e-3)
    return ok & gbuf.valid[k] & near


def texel_counts(snapshot, settings, patch=None):
    """(texels with flux, those the camera sees, those on ``patch`` or None) over the sun's views,
    a texel the whole view shares with the fitted one counted by the share it keeps."""
    from vsgl_addon.gpu.context import call_with_gpu_context
    from vsgl_addon.gpu.raster import rasterize
    from vsgl_addon.frame import frame_buffers
    origin, gbuf, rsms = call_with_gpu_context(lambda: frame_buffers(snapshot, rasterize, settings))
    lit = seen = on_patch = 0.0
    for rsm in rsms:
        keep = rsm.valid & (rsm.flux.sum(1) > 0)
        share = rsm.flux.sum(1)[keep] / max(float(rsm.flux.sum(1)[keep].max()), 1e-30)
        pts = rsm.position[keep]
        lit += share.sum()
        seen += share[camera_seen(snapshot, origin, gbuf, pts)].sum()
        if patch is not None:
            x0, x1, y0, y1 = patch
            world = pts + origin
            inside = (world[:, 0] > x0) & (world[:, 0] < x1) & (world[:, 1] > y0) & (world[:, 1] < y1) \
                & (world[:, 2] < 0.01)
            on_patch += share[inside].sum()
    return lit, seen, (on_patch if patch is not None else None)


def run(snapshot, settings, frames=1, keep=False):
    from vsgl_addon.gpu.context import call_with_gpu_context
    from vsgl_addon.gpu.raster import rasterize
    from vsgl_addon.frame import run_frame
    results = call_with_gpu_context(lambda: [run_frame(snapshot, rasterize, settings, keep_intermediates=keep)
                                             for _ in range(frames)])
    img = results[-1].passes["VSGL Indirect"][:, :3].astype(np.float64)
    timed = results[1:] if frames > 1 else results
    stages = {k: 1e3 * float(np.median([r.timings.get(k, 0.0) for r in timed]))
              for k in ("camera", "raster", "generate")}
    return img, stages, results[-1]


def far_share(snapshot, res, shadowed):
    """The share of the brute-force bounce (RSM ``res``², the default views) that comes from the
    whole view behind the fitted one, unshadowed or ray cast."""
    from vsgl_addon.core import reference
    from vsgl_addon.frame import FrameSettings
    from vsgl_addon.frame.casters import occluders
    _, _, r = run(snapshot, FrameSettings(indirect="reference", visibility="off", rsm_resolution=res), keep=True)
    if len(r.rsms) < 2:
        return 0.0
    lo, hi = snapshot.bounds()
    occ = occluders(snapshot, 0.5 * (lo + hi)) if shadowed else None
    parts = [reference.vpl_brute_force(r.gbuffer, rsm, occluders=occ) for rsm in r.rsms]
    sums = [float((p.diffuse + p.glossy).sum()) for p in parts]
    return sums[-1] / max(sum(sums), 1e-30)


def moved_camera(scene, snapshot_of, settings, steps=4, step=0.01):
    """Mean |ΔI| between frames over the image mean, the camera moved ``step`` m a frame along its
    right axis; the camera is put back after."""
    cam = scene.camera
    start = cam.location.copy()
    right = cam.matrix_world.to_3x3().col[0].normalized()
    imgs = []
    for i in range(steps + 1):
        cam.location = start + right * (step * i)
        imgs.append(run(snapshot_of(), settings)[0])
    cam.location = start
    return float(np.mean([np.abs(b - a).mean() / max(0.5 * (a.mean() + b.mean()), 1e-30)
                          for a, b in zip(imgs, imgs[1:])]))


def measure(name, scene, width, height, args):
    import window_room
    from vsgl_addon.frame import FrameSettings
    snap = real_shots.snapshot(scene, width, height)
    truth = run(snap, FrameSettings(indirect="reference", visibility="off", fit_rsm=False,
                                    rsm_resolution=args.truth_res))[0]
    patch = window_room.floor_patch() if name == "window_room" else None
    print(f"\n## {name} ({width}×{height}; truth: brute force, whole-scene RSM {args.truth_res}², shadows off)\n")
    print("| views | mean / truth | relMSE | sun texels lit | seen by the camera | on the floor patch "
          "| camera ms | raster ms | generate ms | mean abs frame change, camera 1 cm/frame |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    rows = {}
    for label, fit_camera in (("before: whole scene", False), ("after: camera-fitted", True)):
        s = FrameSettings(backend="glsl", visibility="off", fit_camera=fit_camera)
        img, t, res = run(snap, s, args.frames)
        lit, seen, on_patch = texel_counts(snap, FrameSettings(visibility="off", fit_camera=fit_camera), patch)
        change = moved_camera(scene, lambda: real_shots.snapshot(scene, width, height), s)
        rows[label] = img
        print(f"| {label} ({res.stats['rsm_faces']} views) | {img.mean() / truth.mean():.3f} | "
              f"{normalised_relmse(img, truth):.3f} | {lit:.0f} | {seen:.0f} ({100 * seen / max(lit, 1e-9):.1f} %) | "
              f"{'–' if on_patch is None else f'{on_patch:.0f}'} | {t['camera']:.1f} | {t['raster']:.1f} | "
              f"{t['generate']:.1f} | {change:.4f} |", flush=True)
    print(f"\nThe whole view behind the fitted one carries {100 * far_share(snap, 128, False):.1f} % of the "
          f"unshadowed brute-force bounce (RSM 128²)", end="")
    if name == "window_room":
        print(f", {100 * far_share(snap, 128, True):.1f} % of the ray-cast one.")
        shadow_truth = run(snap, FrameSettings(indirect="reference", visibility="maps", fit_rsm=False,
                                               rsm_resolution=args.truth_res))[0]
        print(f"\nIndirect shadows on (visibility maps) against the ray-cast brute force (whole-scene RSM "
              f"{args.truth_res}²):\n")
        print("| views | mean / truth | relMSE |\n|---|---|---|")
        for label, fit_camera in (("before: whole scene", False), ("after: camera-fitted", True)):
            img = run(snap, FrameSettings(backend="glsl", fit_camera=fit_camera))[0]
            print(f"| {label} | {img.mean() / shadow_truth.mean():.3f} | {normalised_relmse(img, shadow_truth):.3f} |",
                  flush=True)
    else:
        print(".")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--scenes", nargs="*", default=["window_room", "sponza_sun"])
    ap.add_argument("--truth-res", type=int, default=256)
    ap.add_argument("--frames", type=int, default=3)
    args = ap.parse_args()
    import bpy
    import window_room
    for name in args.scenes:
        if name == "window_room":
            bpy.ops.wm.read_homefile(use_empty=True)
            w, h = 96, 54
            scene = window_room.build(w, h)
        elif name == "sponza_sun":
            if not real_shots.available():
                print(f"\n{name}: skipped, {real_shots.SCENES} is absent")
                continue
            w, h = 192, 108
            scene = sponza_sun(w, h)
        else:
            raise SystemExit(f"unknown scene {name!r}")
        measure(name, scene, w, h, args)


if __name__ == "__main__":
    main()
