"""Worst error of each closed form against float64 quadrature (the README's accuracy table).

    python bench/closed_form_accuracy.py
"""
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from vsgl_addon.core import asg, sg  # noqa: E402
from vsgl_addon.core.numerics import normalize, onb_duff  # noqa: E402
from vsgl_addon.core.reference import integrate  # noqa: E402

N = np.array([0.0, 0.0, 1.0])


def tilt(z):
    return normalize(np.array([np.sqrt(max(0.0, 1 - z * z)), 0.0, z]))


def rel(a, b):
    return abs(a - b) / abs(b)


def main():
    rows = []
    e = max(rel(sg.sg_integral(np.float64(h)), integrate(lambda w: sg.sg_eval(w, N, h), N, 1 / np.sqrt(max(h, 1e-3))))
            for h in (0.0, 1e-8, 1e-3, 0.5, 10.0, 1e3, 1e5))
    rows.append(("SG integral I(η), η ∈ [0, 1e5]", f"{e:.1e} rel"))
    rng = np.random.default_rng(0)
    worst = 0.0
    for _ in range(8):
        a, b = normalize(rng.normal(size=3)), normalize(rng.normal(size=3))
        e1, e2 = 10 ** rng.uniform(-2, 3), 10 ** rng.uniform(-2, 3)
        ax, k, _ = sg.sg_product(a, e1, b, e2)
        q = integrate(lambda w: sg.sg_eval(w, a, e1) * sg.sg_eval(w, b, e2), ax, 1 / np.sqrt(max(k, 1e-3)), 300, 300)
        worst = max(worst, rel(sg.sg_product_integral(a, e1, b, e2), q))
    rows.append(("SG × SG exact product integral (Eq. 1)", f"{worst:.1e} rel"))
    for lo, hi, zs in ((0.01, 0.5, (1, 0.3, 0, -0.3)), (2.0, 2.0, (1, 0.3, 0, -0.3)), (10.0, 10.0, (1, 0.3, 0, -0.3))):
        w = 0.0
        for h in sorted({lo, hi}):
            for z in zs:
                xi = tilt(z)
                q = integrate(lambda om: sg.sg_eval(om, xi, h) * np.maximum(om[:, 2], 0) / np.pi, N, None, 400, 600, (np.pi / 2,))
                w = max(w, rel(sg.sg_clamped_cosine_integral(np.float64(z), np.float64(h)), q))
        rows.append((f"SG × clamped cosine 2024, η ∈ [{lo}, {hi}], z ≥ −0.3", f"{w:.1e} rel"))
    w = 0.0
    for h in (0.1, 1.0, 10.0, 100.0, 3000.0):
        for z in (1.0, 0.5, 0.0, -0.5):
            xi = tilt(z)
            q = integrate(lambda om: sg.sg_eval(om, xi, h) * (om[:, 2] > 0), N, None, 400, 600, (np.pi / 2,))
            w = max(w, abs(sg.vmf_hemispherical_integral(np.float64(z), np.float64(h)) - q / sg.sg_integral(h)))
    rows.append(("vMF hemispherical fraction (2022 sigmoid), η ∈ [0.1, 3000]", f"{w:.1e} abs"))
    x, y = onb_duff(N)
    w = 0.0
    for lam, mu, eta, ang in ((100, 100, 100, 0.0), (200, 40, 300, 0.05), (50, 500, 80, 0.1), (1e4, 100, 1e3, 0.02)):
        xi = normalize(N + ang * (0.6 * x + 0.8 * y))
        q = integrate(lambda om: asg.asg_eval(om, x, y, N, lam, mu) * sg.sg_eval(om, xi, eta), N,
                      1 / np.sqrt(min(lam, mu, eta)), 400, 400)
        w = max(w, rel(asg.asg_sg_product_integral(x, y, N, lam, mu, xi, eta), q))
    rows.append(("ASG × SG (Eq. 2), bandwidths ≥ 40", f"{w:.1e} rel"))
    w32 = w64 = 0.0
    for h in (1e-6, 0.5, 2.29, 8, 16, 100, 1e3, 1e4, 1e6):
        lo, hi = 0.0, 1.0
        for _ in range(200):
            m = 0.5 * (lo + hi)
            lo, hi = (m, hi) if m * (3 - m * m) / ((1 - m) * (1 + m)) < h else (lo, m)
        w64 = max(w64, rel(1 - sg.banerjee_mean_length(np.float64(h)), 1 - lo))
        w32 = max(w32, abs((1 - np.float64(sg.banerjee_mean_length(np.float32(h)))) - (1 - lo)) / max(1 - lo, 1.2e-7))
    rows.append(("Banerjee inverse, 1 − r, float64", f"{w64:.1e} rel"))
    rows.append(("Banerjee inverse, 1 − r, float32 (≥ 1 ulp of 1)", f"{w32:.1e} rel"))
    print("| closed form | worst error vs quadrature |\n|---|---|")
    for a, b in rows:
        print(f"| {a} | {b} |")


if __name__ == "__main__":
    main()
