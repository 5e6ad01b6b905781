"""Figure 1 of the PG2015 supplement, reproduced: direct light of a sphere light on a glossy plane
with an isotropic Phong NDF (exponent 1000), the reflection lobe and the incident radiance as
(a) two SGs, (b) two ASGs, (c) ASG + SG, against numerical integration, in float32 and float64.

    python bench/figure1.py [--width 480 --height 270] [--full]   # --full: 1920×1080

The three variants are the engine's receiver models ``sg``, ``asg-asg`` and ``pg2015`` applied to
one light lobe: the sphere light (radius r, radiance L_e) is the VSGL with σ² = r²/4 and an
isotropic emission lobe, whose incident lobe G(ω; ω_c, d²/σ²) has the sphere's solid angle
(4π/|Ω| = 4d²/r², supplement Section B) and the sphere's total incident power (J = L_e r²/2).
Ground truth: Σ f(ω)·cos·L_e over a stratified quadrature of the sphere's cone (float64; the
sphere is fully above the plane, so it needs no visibility). Two close-ups: a moderate view and a
grazing one (view 3° above the plane at the highlight). Writes bench/results/figure1/*.png and figure1.json and prints
relMSE (ε = 1e-2), RMSE, mean HDR-FLIP and shading times.
"""
import argparse
import json
import os
import sys
import time

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

from imaging import hdr_flip, save_png, side_by_side, tonemap  # noqa: E402
from vsgl_addon.core import brdf, metrics, shading, synthetic, vsgl  # noqa: E402
from vsgl_addon.core.numerics import normalize  # noqa: E402

PHONG = 1000.0
ALPHA = float(brdf.alpha_from_phong(PHONG))
LIGHT_RADIUS = 0.25
LIGHT_RADIANCE = 10.0
VARIANTS = (("a", "two SGs", "sg"), ("b", "two ASGs", "asg-asg"), ("c", "ASG + SG", "pg2015"))
# camera position, light centre, vertical fov; the camera looks at the mirror point of the light
VIEWS = {"closeup": (np.array([0.0, -1.0, 1.6]), np.array([0.0, 3.0, 1.2]), np.radians(30.0)),
         "grazing": (np.array([0.0, -4.0, 0.21]), np.array([0.0, 23.0, 1.2]), np.radians(8.0))}


def mirror_point(cam, light):
    """Where the light's mirror image is seen on the plane z = 0: the view elevation there is
    atan((h_c + h_l)/D), 3.0° for the grazing view."""
    f = cam[2] / (cam[2] + light[2])
    return cam + f * (light - cam) * np.array([1.0, 1.0, 0.0]) - np.array([0.0, 0.0, cam[2]])


def plane_gbuffer(cam, target, fov, w, h):
    rays = synthetic.pinhole_rays(normalize(target - cam), fov, w, h)
    t = np.where(rays[:, 2] < -1e-9, -cam[2] / np.where(rays[:, 2] < -1e-9, rays[:, 2], -1.0), np.inf)
    ok = np.isfinite(t) & (t < 1e3)
    pos = np.where(ok[:, None], cam + t[:, None] * rays, 0.0)
    n = np.tile([0.0, 0.0, 1.0], (w * h, 1))
    return shading.GBuffer(pos, n, -rays, np.zeros((w * h, 3)), np.ones((w * h, 3)), np.full(w * h, ALPHA), ok)


def sphere_vsgl(centre):
    j = LIGHT_RADIANCE * LIGHT_RADIUS ** 2 / 2.0
    return vsgl.VSGLSet(np.zeros(3), centre[None, :], np.array([LIGHT_RADIUS ** 2 / 4.0]),
                        np.array([[0.0, 0.0, -1.0]]), np.array([0.0]), np.full((1, 3), j * 8.0 * np.pi ** 2),
                        np.array([vsgl.GLOSSY], np.int8), np.array([1]))


def ground_truth(gb, centre, n_theta=24, n_phi=48, chunk=2048):
    """Σ f cos L_e dω over the light's cone, stratified in (cos θ, φ) — uniform in solid angle."""
    out = np.zeros(len(gb))
    idx = np.flatnonzero(gb.valid)
    u = (np.arange(n_theta) + 0.5) / n_theta
    ph = (np.arange(n_phi) + 0.5) / n_phi * 2.0 * np.pi
    for s in range(0, idx.size, chunk):
        sel = idx[s:s + chunk]
        x = gb.position[sel]
        d_vec = centre - x
        d = np.linalg.norm(d_vec, axis=1)
        wc = d_vec / d[:, None]
        cos_max = np.sqrt(1.0 - (LIGHT_RADIUS / d) ** 2)
        t = normalize(np.cross(wc, [1.0, 0.0, 0.0]))
        b = np.cross(wc, t)
        ct = 1.0 - u[None, :] * (1.0 - cos_max[:, None])                    # (C, T)
        st = np.sqrt(np.maximum(1.0 - ct * ct, 0.0))
        w = (st[:, :, None, None] * (np.cos(ph)[None, None, :, None] * t[:, None, None, :]
                                     + np.sin(ph)[None, None, :, None] * b[:, None, None, :])
             + ct[:, :, None, None] * wc[:, None, None, :]).reshape(sel.size, -1, 3)
        omega = 2.0 * np.pi * (1.0 - cos_max)                                # cone solid angle
        n = gb.normal[sel][:, None, :]
        v = gb.view[sel][:, None, :]
        f = brdf.specular_brdf(n, v, w, ALPHA, "phong")
        cos = np.maximum(np.sum(n * w, -1), 0.0)
        out[sel] = LIGHT_RADIANCE * omega * np.mean(f * cos, axis=1)
    return out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--width", type=int, default=480)
    ap.add_argument("--height", type=int, default=270)
    ap.add_argument("--full", action="store_true", help="1920×1080 as in the supplement")
    ap.add_argument("--out", default=os.path.join(ROOT, "bench", "results", "figure1"))
    args = ap.parse_args()
    w, h = (1920, 1080) if args.full else (args.width, args.height)
    os.makedirs(args.out, exist_ok=True)
    report = {"phong_exponent": PHONG, "alpha": ALPHA, "resolution": [w, h], "views": {}}
    print(f"Phong {PHONG:.0f} (α = {ALPHA:.4f}), {w}×{h}\n")
    print("| view | variant | precision | relMSE | RMSE | HDR-FLIP | shade ms |")
    print("|---|---|---|---|---|---|---|")
    for view, (cam, centre, fov) in VIEWS.items():
        light = sphere_vsgl(centre)
        gb = plane_gbuffer(cam, mirror_point(cam, centre), fov, w, h)
        t0 = time.perf_counter()
        gt = ground_truth(gb, centre)
        t_gt = time.perf_counter() - t0
        gt_rgb = np.repeat(gt[:, None], 3, 1).reshape(h, w, 3)
        exposure = -np.log2(max(np.percentile(gt[gb.valid], 99.9), 1e-6))
        images = [tonemap(gt_rgb, exposure)]
        rows = {"ground_truth_seconds": t_gt}
        for tag, label, model in VARIANTS:
            for dt in (np.float32, np.float64):
                t0 = time.perf_counter()
                img = shading.shade(gb, light, model, ndf="phong", dtype=dt).glossy
                t = time.perf_counter() - t0
                img = np.asarray(img, np.float64).reshape(h, w, 3)
                e_rel = metrics.relmse(img, gt_rgb)
                e_rmse = metrics.rmse(img, gt_rgb)
                flip_mean, flip_map = hdr_flip(gt_rgb * 2.0 ** exposure, img * 2.0 ** exposure)
                prec = np.dtype(dt).name
                rows[f"{tag}-{prec}"] = {"variant": label, "model": model, "precision": prec,
                                         "relmse": e_rel, "rmse": e_rmse, "flip": flip_mean,
                                         "shade_seconds": t, "finite": bool(np.isfinite(img).all())}
                print(f"| {view} | ({tag}) {label} | {prec} | {e_rel:.4f} | {e_rmse:.4g} | {flip_mean:.4f} |"
                      f" {t * 1e3:.0f} |")
                if dt is np.float32:
                    images.append(tonemap(img, exposure))
                    save_png(os.path.join(args.out, f"{view}_{tag}_flip.png"), flip_map)
        save_png(os.path.join(args.out, f"{view}.png"), side_by_side(images))
        report["views"][view] = rows
    with open(os.path.join(args.out, "figure1.json"), "w") as fh:
        json.dump(report, fh, indent=1)
    print(f"\nimages (ground truth, (a), (b), (c); float32) and FLIP maps in {args.out}")


if __name__ == "__main__":
    main()
