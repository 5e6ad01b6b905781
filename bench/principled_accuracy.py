"""Error of the Principled split against float64 quadrature of the exact BSDF.

VSGL shades the F = 1 single-scatter GGX lobe against each SG light and multiplies by per-pixel
factors (core/principled.receiver_weights: lobe-averaged Fresnel F̄ from the tables, energy
compensation k, layer weights). This measures that split alone, with both integrals taken by
quadrature (no SG approximation in either):

    exact  = ∫ L(ω) f_glossy(v, ω) cos dω          (principled.brdf: per-microfacet Fresnel)
    split  = specular(μ) ∫ L(ω) f_ss(v, ω) cos dω + coat(μ) ∫ L(ω) f_ss,c(v, ω) cos dω

for lights L = an SG of sharpness κ along the mirror direction, 30° off it, and a uniform sky,
over roughness, view angle, metallic and IOR. Also the diffuse weight under the uniform sky
(exact by construction) and the texel's glossy albedo against the quadrature of its BSDF.

    python bench/principled_accuracy.py [--out docs/principled_accuracy.md]
"""
import argparse
import itertools
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from vsgl_addon.core import principled  # noqa: E402
from vsgl_addon.core.brdf import specular_brdf  # noqa: E402
from vsgl_addon.core.lobes import reflection_asg  # noqa: E402
from vsgl_addon.core.reference import sphere_quadrature  # noqa: E402

N = np.array([0.0, 0.0, 1.0])


def material(metallic, roughness, ior, coat=0.0):
    return principled.Principled(np.array([[0.9, 0.6, 0.3]]), metallic, roughness, ior, 1.0, coat, 0.1, 1.5, 1.0)


def f_ss(v, om, alpha):
    return specular_brdf(N, v, om, alpha)


def split_error(p, view_deg, light, kappa=None, n=160):
    """(exact, split, per-VSGL) glossy radiance (RGB) at one receiver for one light. The per-VSGL
    form takes the Fresnel ratio (principled.fresnel_ratio) at the half vector of v and the
    direction where the lobe meets the light (the SG light: the axis of the reflection ASG's and
    the light's product, as the shading kernel takes it; the sky: every direction, the limit of
    many small VSGLs)."""
    mu = np.cos(np.radians(view_deg))
    v = np.array([np.sqrt(1 - mu * mu), 0.0, mu])
    mirror = np.array([-v[0], 0.0, v[2]])
    if light == "sky":           # nodes about the mirror direction resolve sharp lobes
        axis, width = mirror, max(p.roughness[0] ** 2, 0.005)
        radiance = lambda om: (om[:, 2] > 0).astype(float)          # noqa: E731
    else:
        off = np.radians(0.0 if light == "mirror" else 30.0)
        t = np.arctan2(mirror[0], mirror[2]) + off
        axis = np.array([np.sin(t), 0.0, np.cos(t)])
        width = 1.0 / np.sqrt(kappa)
        radiance = lambda om: np.exp(kappa * (om @ axis - 1.0))       # noqa: E731
    om, w = sphere_quadrature(axis, width, n, n)
    cos = np.maximum(om[:, 2], 0.0)
    li = radiance(om) * cos * w
    _, fg = principled.brdf(p, N[None, None], v[None, None], om[None])
    exact = (fg[0] * li[:, None]).sum(0)
    _, spec, coat = principled.receiver_weights(p, np.array([mu]))
    fres = principled.receiver_fresnel(p, np.array([mu]))[0]
    fb = f_ss(v, om, max(p.roughness[0] ** 2, 1e-10)) * li
    lobe_c = (f_ss(v, om, max(p.coat_roughness[0] ** 2, 1e-10)) * li).sum()
    h = principled.normalize(v + om, fallback=(0.0, 0.0, 1.0))
    ratio = principled.fresnel_ratio(fres, h @ v)
    if light == "sky":
        per_vsgl = (fb * ratio).sum()
    else:   # the shading kernel's direction: the reflection ASG's and the light's product axis
        (_, _, az), (lx, ly) = reflection_asg(N[None], v[None], np.array([max(p.roughness[0] ** 2, 1e-10)]))
        eta_r = 2.0 * np.sqrt(lx * ly)
        w_dom = principled.normalize(eta_r[:, None] * az + kappa * axis[None])[0]
        r = principled.fresnel_ratio(fres, principled.normalize(v + w_dom) @ v)
        t = kappa / (kappa + eta_r[0])
        per_vsgl = fb.sum() * (1.0 + t * (r - 1.0))
    return exact, spec[0] * fb.sum() + coat[0] * lobe_c, spec[0] * per_vsgl + coat[0] * lobe_c


def sweep():
    rows = []
    for metallic, rough, ior, coat in itertools.product((0.0, 1.0), (0.05, 0.2, 0.5, 1.0), (1.3, 1.5, 2.0),
                                                        (0.0, 1.0)):
        if metallic == 1.0 and ior != 1.5:
            continue
        p = material(metallic, rough, ior, coat)
        for view in (0.0, 45.0, 70.0, 85.0):
            for light, kappa in (("sky", None), ("mirror", 100.0), ("mirror", 10.0), ("off30", 10.0)):
                ex, sp, pv = split_error(p, view, light, kappa)
                den = np.maximum(np.abs(ex), 1e-12)
                rows.append(dict(metallic=metallic, roughness=rough, ior=ior, coat=coat, view=view,
                                 light=light if kappa is None else f"{light} κ={kappa:g}",
                                 rel=float(np.max(np.abs(sp - ex) / den)),
                                 rel_vsgl=float(np.max(np.abs(pv - ex) / den)), exact=float(ex.mean())))
    return rows


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=None)
    args = ap.parse_args()
    rows = sweep()
    lines = ["| light | views | Fresnel | worst rel. error | median | 95th pct | worst case |",
             "|---|---|---|---|---|---|---|"]
    for light, grazing, key in itertools.product(sorted({r["light"] for r in rows}), (False, True),
                                                 ("rel", "rel_vsgl")):
        sel = [r for r in rows if r["light"] == light and (r["view"] >= 80.0) == grazing]
        rel = np.array([r[key] for r in sel])
        worst = sel[int(np.argmax(rel))]
        lines.append(f"| {light} | {'85°' if grazing else '0–70°'} | {'lobe average' if key == 'rel' else 'per VSGL'} | "
                     f"{rel.max():.3f} | {np.median(rel):.4f} | {np.percentile(rel, 95):.3f} | "
                     f"m{worst['metallic']:g} r{worst['roughness']:g} ior {worst['ior']:g} coat {worst['coat']:g}"
                     f" view {worst['view']:g}° |")
    text = "\n".join(lines)
    print(text)
    if args.out:
        with open(args.out, "w", encoding="utf-8") as fh:
            fh.write("<!-- python bench/principled_accuracy.py --out docs/principled_accuracy.md -->\n" + text + "\n")


if __name__ == "__main__":
    main()
