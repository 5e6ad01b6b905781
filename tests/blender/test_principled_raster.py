"""The raster's GLSL Principled factors (shaders/principled.glsl) against the float64 core
(core/principled.py) on the same raw inputs, read back from a real frame: camera receivers at
their view cosine and RSM texels at their light cosine, with a coated, tinted material in view."""
import importlib

import bpy
import numpy as np
from test_operators import exported


def principled():
    return importlib.import_module("bl_ext.user_default.vsgl.vsgl_addon.core.principled")


def coated(scene):
    """The demo's floor gets a tinted coat, the box a low IOR level: every layer is exercised."""
    for m in bpy.data.materials:
        b = m.node_tree.nodes["Principled BSDF"]
        if "Floor" in m.name:
            b.inputs["Coat Weight"].default_value = 0.7
            b.inputs["Coat Roughness"].default_value = 0.1
            b.inputs["Coat Tint"].default_value = (0.9, 0.6, 0.4, 1.0)
            b.inputs["Specular Tint"].default_value = (1.0, 0.8, 0.8, 1.0)
        else:
            b.inputs["Specular IOR Level"].default_value = 0.3
    return scene


def test_receiver_factors_match_the_core(demo_scene, tmp_path):
    p = principled()
    _, g, _ = exported(coated(demo_scene), tmp_path)
    v = g.valid
    mu = np.clip(np.sum(g.normal * g.view, -1), 0.0, 1.0)[v]
    albedo, spec, coat = p.receiver_weights(g.material.take(np.flatnonzero(v)), mu)
    assert coat.max() > 0.05 and spec.max() > 0.02          # the coat and the base lobe are in view
    # float32 raster (its own view cosine from the interpolated normal) vs float64 core
    np.testing.assert_allclose(g.albedo[v], albedo, atol=2e-3)
    np.testing.assert_allclose(g.specular[v], spec, atol=2e-3)
    np.testing.assert_allclose(g.coat[v], coat, atol=2e-3)
    rc = g.material.coat_roughness[v]
    np.testing.assert_allclose(g.coat_alpha[v], np.maximum(rc * rc, 2.0 ** -31), rtol=1e-4)
    # the base lobe's Fresnel coefficients and IOR (position.w) for the per-VSGL Fresnel
    fres = p.receiver_fresnel(g.material.take(np.flatnonzero(v)), mu)
    assert np.abs(fres[:, 1]).max() > 0.5                   # a real dielectric term is in view
    np.testing.assert_allclose(g.fresnel[v], fres, atol=5e-3, rtol=5e-3)


def test_texel_factors_match_the_core(demo_scene, tmp_path):
    p = principled()
    _, _, rsms = exported(coated(demo_scene), tmp_path)
    for r in rsms:
        v = r.valid
        if not v.any():
            continue
        mu = np.clip(np.sum(r.normal * r.to_light, -1), 0.0, 1.0)[v]
        albedo, spec, alpha = p.texel_weights(r.material.take(np.flatnonzero(v)), mu)
        np.testing.assert_allclose(r.albedo[v], albedo * r.components[0], atol=2e-3)
        np.testing.assert_allclose(r.specular[v], spec * r.components[1], atol=3e-3)
        np.testing.assert_allclose(r.alpha[v], alpha, rtol=1e-3, atol=1e-7)
