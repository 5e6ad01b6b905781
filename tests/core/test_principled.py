"""Principled BSDF (principled.py) and its GGX tables (principled_tables.py) against independent
float64 quadrature and the values published in principled.md §2.3.

The references never reuse the code under test: lobe integrals are taken over the outgoing
direction ω_l with the F = 1 GGX BRDF of :mod:`brdf` (height-correlated Smith) on
:func:`reference.sphere_quadrature` (Gauss–Legendre × trapezoid about the mirror direction), not
with the visible-normal midpoint rule that built the tables.
"""
import numpy as np
import pytest

from vsgl_addon.core import brdf, principled, principled_tables, reference
from vsgl_addon.core.principled import Principled

N = np.array([0.0, 0.0, 1.0])
E_SIZE = principled_tables.E_SIZE          # 32 nodes over (r, μ): x = i/31


def view(mu):
    return np.array([np.sqrt(max(1.0 - mu * mu, 0.0)), 0.0, mu])


def lobe_quadrature(mu, alphas, n_theta=48, n_phi=96):
    """Directions ω_l and weights resolving GGX lobes of widths ``alphas`` about the mirror of
    v = (√(1−μ²), 0, μ): polar cuts at α, 3α (and 12·min α from ``sphere_quadrature``)."""
    a_min = min(alphas)
    v = view(mu)
    mirror = np.array([-v[0], 0.0, mu])
    splits = tuple(s for a in alphas for s in (a, 3.0 * a, 12.0 * a))
    return reference.sphere_quadrature(mirror, width=a_min, n_theta=n_theta, n_phi=n_phi, splits=splits)


def ggx_lobe(r, mu, n_theta=48, n_phi=96):
    """``(w·f·cos (M,), h·v (M,), ω_l (M,3))`` of the F = 1 single-scatter GGX lobe at (r, μ)."""
    a = r * r
    v = view(mu)
    om, w = lobe_quadrature(mu, [a], n_theta, n_phi)
    fcos = brdf.specular_brdf(N, v, om, a, "ggx") * np.maximum(om[:, 2], 0.0) * w
    h = om + v
    h /= np.linalg.norm(h, axis=-1, keepdims=True)
    return fcos, np.clip(h @ v, 0.0, 1.0), om, w, h


def smith_lambda(mu, alpha):
    """GGX Smith Λ(μ) = (√(1 + α² tan²θ) − 1)/2 (written here, not imported)."""
    return 0.5 * (np.sqrt(1.0 + alpha * alpha * (1.0 - mu * mu) / (mu * mu)) - 1.0)


def fresnel_exact(c, eta):
    """Unpolarised dielectric Fresnel from Snell's law and the s/p amplitudes (η > 1, no TIR)."""
    c = np.asarray(c, float)
    ct = np.sqrt(1.0 - (1.0 - c * c) / (eta * eta))
    rs = (c - eta * ct) / (c + eta * ct)
    rp = (eta * c - ct) / (eta * c + ct)
    return 0.5 * (rs * rs + rp * rp)


def mat(n=1, base=0.8, metallic=0.0, roughness=0.5, ior=1.5, tint=1.0, coat_weight=0.0,
        coat_roughness=0.03, coat_ior=1.5, coat_tint=1.0):
    return Principled(np.broadcast_to(np.asarray(base, float), (n, 3)), metallic, roughness, ior, tint,
                      coat_weight, coat_roughness, coat_ior, coat_tint)


# --- 1. shipped tables ---------------------------------------------------------------------------
NODES = [(i, j) for i in (8, 16, 31) for j in (6, 16, 31)]          # r ≈ 0.26, 0.52, 1; μ ≈ 0.19, 0.52, 1
POINTS = [(r, mu) for r in (0.25, 0.5, 1.0) for mu in (0.2, 0.5, 1.0)]


def test_lobe_quadrature_is_converged():
    # the harness: a coarse and a fine rule agree, and the visible-normal density integrates to 1
    for r, mu in ((0.25, 0.2), (1.0, 1.0)):
        coarse = ggx_lobe(r, mu)[0].sum()
        fine = ggx_lobe(r, mu, 192, 384)[0].sum()
        assert abs(coarse - fine) < 2e-4
    # E(r = 1, μ = 1) of height-correlated GGX has the closed form 1 − ln 2
    assert ggx_lobe(1.0, 1.0)[0].sum() == pytest.approx(1.0 - np.log(2.0), abs=2e-4)
    a = 0.25 ** 2
    om, w = lobe_quadrature(0.5, [a])
    h = om + view(0.5)
    h /= np.linalg.norm(h, axis=-1, keepdims=True)
    g1 = 1.0 / (1.0 + smith_lambda(0.5, a))
    assert np.sum(g1 * brdf.ndf(h[:, 2], a) / (4.0 * 0.5) * w) == pytest.approx(1.0, abs=2e-3)


def test_table_E_s5_t6_at_nodes_match_quadrature():
    t = principled_tables.tables()
    assert t["E"].shape == t["s5"].shape == t["t6"].shape == (E_SIZE, E_SIZE)
    for i, j in NODES:
        r, mu = i / (E_SIZE - 1), j / (E_SIZE - 1)
        fcos, hv, *_ = ggx_lobe(r, mu)
        e = fcos.sum()
        assert t["E"][i, j] == pytest.approx(e, abs=2e-3), (r, mu)
        assert t["s5"][i, j] == pytest.approx(np.sum(fcos * (1 - hv) ** 5) / e, abs=3e-3), (r, mu)
        assert t["t6"][i, j] == pytest.approx(np.sum(fcos * hv * (1 - hv) ** 6) / e, abs=3e-3), (r, mu)
    assert t["E"][E_SIZE - 1, E_SIZE - 1] == pytest.approx(1.0 - np.log(2.0), abs=1e-4)   # closed form


def test_table_lookup_between_nodes_matches_quadrature():
    t = principled_tables.tables()
    for r, mu in POINTS:
        fcos, hv, *_ = ggx_lobe(r, mu)
        e = fcos.sum()
        e_tab, _ = principled.ggx_albedo(np.array([r]), np.array([mu]))
        assert e_tab[0] == pytest.approx(e, abs=2e-3), (r, mu)
        assert principled_tables.lookup(t["s5"], r, mu) == pytest.approx(np.sum(fcos * (1 - hv) ** 5) / e, abs=3e-3)
        assert principled_tables.lookup(t["t6"], r, mu) == pytest.approx(np.sum(fcos * hv * (1 - hv) ** 6) / e,
                                                                         abs=3e-3)


def test_table_s_lobe_and_s_for_ior_1_5_match_quadrature():
    # z = √((η−1)/(η+1)) = 0.447 lies between the z nodes (k/15): trilinear interpolation
    t = principled_tables.tables()
    eta = 1.5
    z = np.sqrt((eta - 1) / (eta + 1))
    f0 = ((eta - 1) / (eta + 1)) ** 2
    for r, mu in POINTS:
        fcos, hv, om, w, h = ggx_lobe(r, mu)
        sat = np.clip((fresnel_exact(hv, eta) - f0) / (1 - f0), 0.0, 1.0)
        s_lobe = np.sum(fcos * sat) / fcos.sum()
        assert principled_tables.lookup(t["s_lobe"], z, mu, r) == pytest.approx(s_lobe, abs=1e-2), (r, mu)
        # s (Cycles' ggx_gen_schlick_ior_s): the mean over visible normals, reflections below the
        # horizon counting 0: D_v(h) dh = G1(μ) D(h)/(4μ) dω_l
        a = r * r
        g1 = 1.0 / (1.0 + smith_lambda(mu, a))
        s = np.sum(np.where(om[:, 2] > 0, g1 * brdf.ndf(h[:, 2], a) / (4 * mu) * sat * w, 0.0))
        assert principled_tables.lookup(t["s"], z, mu, r) == pytest.approx(s, abs=1e-2), (r, mu)


def test_table_E_avg_is_the_cosine_weighted_mean_of_E():
    t = principled_tables.tables()
    x, wg = np.polynomial.legendre.leggauss(24)
    mus = 0.5 * (x + 1)
    for i in (8, 16, 31):
        r = i / (E_SIZE - 1)
        e_avg = sum(wt * m * ggx_lobe(r, m, 32, 64)[0].sum() for m, wt in zip(mus, wg))   # 2∫E μ dμ
        assert t["E_avg"][i] == pytest.approx(e_avg, abs=2e-3), r
    # principled.md §2.3: Eavg(0.25) = 0.987 from Cycles' v5 tables
    assert principled_tables.lookup(t["E_avg"], 0.25) == pytest.approx(0.987, abs=1e-3)


# --- 2. principled.md §2.3: the grey dielectric's GlossCol and diffuse weight --------------------
ANGLES = np.array([0.0, 45.0, 55.0, 60.0, 65.0, 70.0, 75.0, 80.0])
GLOSSCOL = np.array([0.040, 0.051, 0.070, 0.089, 0.118, 0.160, 0.224, 0.312])
DIFFUSE_WEIGHT = np.array([0.960, 0.949, 0.930, 0.911, 0.883, 0.840, 0.776, 0.688])


def grey_dielectric(n, **kw):
    return mat(n, base=0.8, roughness=0.25, ior=principled.adjusted_ior(1.5, 0.5), tint=1.0, metallic=0.0, **kw)


def test_grey_dielectric_layer_albedo_and_diffuse_weight_match_cycles_table():
    mu = np.cos(np.radians(ANGLES))
    lay = principled._layers(grey_dielectric(len(mu)), mu)
    np.testing.assert_allclose(lay["dielectric_albedo"], np.repeat(GLOSSCOL[:, None], 3, 1), atol=2e-3)
    np.testing.assert_allclose(lay["diffuse"], np.repeat(DIFFUSE_WEIGHT[:, None], 3, 1), atol=2e-3)
    assert np.all(lay["metal_albedo"] == 0) and np.all(lay["coat_albedo"] == 0)
    # and what a camera receiver gets: the diffuse albedo base·(1 − GlossCol)
    alb, spec, coat = principled.receiver_weights(grey_dielectric(len(mu)), mu)
    np.testing.assert_allclose(alb, 0.8 * np.repeat(DIFFUSE_WEIGHT[:, None], 3, 1), atol=2e-3)
    assert np.all(coat == 0)


def test_diffuse_weight_uses_the_largest_channel_of_the_specular_albedo():
    # closure_layering_weight: 1 − max_channel(A). With tint (1, 0.5, 0.2) the red channel is the
    # untinted layer, so every channel's diffuse weight is still 1 − GlossCol of §2.3
    mu = np.cos(np.radians(ANGLES))
    p = mat(len(mu), base=0.8, roughness=0.25, ior=1.5, tint=(1.0, 0.5, 0.2))
    lay = principled._layers(p, mu)
    np.testing.assert_allclose(lay["diffuse"], np.repeat(DIFFUSE_WEIGHT[:, None], 3, 1), atol=2e-3)
    np.testing.assert_allclose(lay["dielectric_albedo"][:, 0], GLOSSCOL, atol=2e-3)
    # the tinted channels: F0·tint at normal view (E ≈ 1 at r = 0.25), and below the red at every angle
    assert lay["dielectric_albedo"][0, 2] == pytest.approx(0.2 * 0.04, abs=1e-3)
    assert np.all(lay["dielectric_albedo"][:, 2] < lay["dielectric_albedo"][:, 1])
    assert np.all(lay["dielectric_albedo"][:, 1] < lay["dielectric_albedo"][:, 0])


def test_diffuse_weight_is_one_minus_cycles_albedo_estimate_at_rough_grazing_views():
    # Cycles' GlossCol (principled.md §2.1) = [E + F_ms(1 − E)]·(F0 + (1 − F0)·s), s the mean of the
    # Fresnel mix factor over visible normals with reflections below the horizon counting 0; E and s
    # by quadrature here, E_avg and F_ss from their definitions (2∫E μ dμ, 2∫F_d c dc).
    eta = 1.5
    f0 = ((eta - 1) / (eta + 1)) ** 2
    xg, wg = np.polynomial.legendre.leggauss(64)
    cg = 0.5 * (xg + 1)
    fss = np.sum(wg * cg * fresnel_exact(cg, eta))   # Cycles' fit differs by 2.5 %: < 1e-4 here
    x, w = np.polynomial.legendre.leggauss(16)
    mus = 0.5 * (x + 1)
    for r in (0.5, 0.75):
        a = r * r
        e_avg = sum(wt * m * ggx_lobe(r, m, 32, 64)[0].sum() for m, wt in zip(mus, w))
        for mu in (0.1, 0.2, 0.4):
            fcos, hv, om, wq, h = ggx_lobe(r, mu, 96, 192)
            e = fcos.sum()
            sat = np.clip((fresnel_exact(hv, eta) - f0) / (1 - f0), 0.0, 1.0)
            g1 = 1.0 / (1.0 + smith_lambda(mu, a))
            s_vis = np.sum(np.where(om[:, 2] > 0, g1 * brdf.ndf(h[:, 2], a) / (4 * mu) * sat * wq, 0.0))
            fms = fss * e_avg / (1 - fss * (1 - e_avg))
            glosscol = (e + fms * (1 - e)) * (f0 + (1 - f0) * s_vis)
            lay = principled._layers(mat(base=0.8, roughness=r, ior=eta), np.array([mu]))
            assert lay["diffuse"][0, 0] == pytest.approx(1.0 - glosscol, abs=4e-3), (r, mu)


# --- 3. energy: ∫ brdf glossy · cos against the layer albedo -------------------------------------
ENERGY_CASES = [
    dict(metallic=0.0, roughness=0.2),
    dict(metallic=0.0, roughness=0.6),
    dict(metallic=1.0, roughness=0.2, base=(0.9, 0.6, 0.3)),
    dict(metallic=1.0, roughness=0.6, base=(0.9, 0.6, 0.3), tint=(1.0, 0.8, 0.5)),
    dict(metallic=0.0, roughness=0.6, coat_weight=1.0, coat_roughness=0.1),
    dict(metallic=1.0, roughness=0.2, base=(0.9, 0.6, 0.3), coat_weight=1.0, coat_roughness=0.3),
    dict(metallic=0.5, roughness=0.4, tint=(1.0, 0.7, 0.7), coat_weight=0.5, coat_roughness=0.2,
         coat_tint=(0.9, 0.7, 0.5)),
    dict(metallic=0.0, roughness=0.3, ior=principled.adjusted_ior(1.5, 1.0)),
]


def glossy_energy(p, mu, n_theta=48, n_phi=96):
    alphas = [p.roughness[0] ** 2] + ([p.coat_roughness[0] ** 2] if p.coat_weight[0] > 0 else [])
    om, w = lobe_quadrature(mu, alphas, n_theta, n_phi)
    fd, fg = principled.brdf(p, N[None, None], view(mu)[None, None], om[None])
    cos = np.maximum(om[:, 2], 0.0)
    return np.sum(fg[0] * (cos * w)[:, None], 0), np.sum(fd[0] * (cos * w)[:, None], 0)


@pytest.mark.parametrize("case", ENERGY_CASES, ids=lambda c: ",".join(f"{k}={v}" for k, v in c.items()))
def test_brdf_glossy_energy_equals_layer_albedo(case):
    p = mat(**case)
    for mu in (1.0, 0.7, 0.4, 0.2):
        glossy, diffuse = glossy_energy(p, mu)
        lay = principled._layers(p, np.array([mu]))
        albedo = (lay["dielectric_albedo"] + lay["metal_albedo"] + lay["coat_albedo"][:, None])[0]
        np.testing.assert_allclose(glossy, albedo, rtol=1.5e-2, err_msg=f"mu={mu}")
        # the Lambert part integrates to its weight (quadrature and 1/π normalisation)
        np.testing.assert_allclose(diffuse, (lay["diffuse"] * p.base)[0], rtol=2e-3, err_msg=f"mu={mu}")


@pytest.mark.parametrize("roughness", [0.1, 0.3, 0.6, 1.0])
def test_white_furnace_metal_reflects_everything(roughness):
    # F = 1 everywhere (F0 = F82 = 1): only energy compensation can restore the 1 − E loss
    p = mat(base=1.0, metallic=1.0, tint=1.0, roughness=roughness)
    for mu in (1.0, 0.5, 0.2):
        glossy, _ = glossy_energy(p, mu)
        np.testing.assert_allclose(glossy, 1.0, atol=2e-2, err_msg=f"mu={mu}")
    if roughness == 1.0:              # the single-scatter lobe alone loses most of it here
        assert ggx_lobe(1.0, 1.0)[0].sum() < 0.5


def test_metal_albedo_is_the_kulla_conty_compensated_lobe_albedo():
    # principled.md §1.6 with every integral taken here: A = [E + F_ms(1 − E)]·F̄, F̄ = ∫ f_ss cos F82 / E,
    # F_ms = F_ss E_avg/(1 − F_ss(1 − E_avg)), F_ss = 2∫F82(c) c dc, E_avg = 2∫E μ dμ
    base, tint = np.array([0.9, 0.6, 0.3]), np.array([1.0, 0.8, 0.5])
    b = (base + (1 - base) * (6 / 7) ** 5) * 7 / (6 / 7) ** 6 * (1 - tint)

    def f82(c):
        c = np.asarray(c)[..., None]
        return np.clip(base + (1 - base) * (1 - c) ** 5 - b * c * (1 - c) ** 6, 0.0, 1.0)
    xg, wg = np.polynomial.legendre.leggauss(64)
    cg = 0.5 * (xg + 1)
    fss = np.sum((wg * cg)[:, None] * f82(cg), 0)
    x, w = np.polynomial.legendre.leggauss(16)
    mus = 0.5 * (x + 1)
    for r in (0.6, 1.0):
        e_avg = sum(wt * m * ggx_lobe(r, m, 32, 64)[0].sum() for m, wt in zip(mus, w))
        fms = fss * e_avg / (1 - fss * (1 - e_avg))
        for mu in (1.0, 0.5, 0.2):
            fcos, hv, *_ = ggx_lobe(r, mu)
            e = fcos.sum()
            ref = (e + fms * (1 - e)) * np.sum(fcos[:, None] * f82(hv), 0) / e
            lay = principled._layers(mat(base=base, metallic=1.0, roughness=r, tint=tint), np.array([mu]))
            np.testing.assert_allclose(lay["metal_albedo"][0], ref, atol=3e-3, err_msg=f"r={r} mu={mu}")


def test_brdf_is_the_ggx_lobe_times_per_microfacet_fresnel():
    # pointwise against the independent F = 1 GGX of brdf.py: glossy / (f_ss · F(h·v)) is one
    # constant over ω_l (the layer weight × energy compensation), for each layer on its own
    mu = 0.6
    v = view(mu)
    om, _ = lobe_quadrature(mu, [0.3 ** 2], 8, 16)
    om = om[om[:, 2] > 0.05]
    h = om + v
    h /= np.linalg.norm(h, axis=-1, keepdims=True)
    hv = h @ v
    cases = [  # (material, α of the lobe, F(h·v))
        (mat(base=1.0, metallic=1.0, tint=1.0, roughness=0.3), 0.09, np.ones_like(hv)),
        (mat(base=0.0, metallic=0.0, roughness=0.3, ior=1.5), 0.09, fresnel_exact(hv, 1.5)),
        (mat(base=0.0, metallic=0.0, roughness=0.3, ior=1.0, coat_weight=1.0, coat_roughness=0.3, coat_ior=1.8),
         0.09, fresnel_exact(hv, 1.8)),
    ]
    for p, a, fres in cases:
        _, fg = principled.brdf(p, N[None, None], v[None, None], om[None])
        ratio = fg[0, :, 0] / (brdf.specular_brdf(N, v, om, a, "ggx") * fres)
        np.testing.assert_allclose(ratio, ratio[0], rtol=1e-9)
    # white furnace metal: the constant is 1/E (F_ss = 1 ⇒ F_ms = 1, k = 1/E)
    p = cases[0][0]
    _, fg = principled.brdf(p, N[None, None], v[None, None], om[None])
    k = fg[0, 0, 0] / brdf.specular_brdf(N, v, om[:1], 0.09, "ggx")[0]
    assert k == pytest.approx(1.0 / ggx_lobe(0.3, mu)[0].sum(), rel=2e-3)


# --- 4. Fresnel forms --------------------------------------------------------------------------------
def test_fresnel_dielectric_normal_incidence_and_snell():
    c = np.linspace(0.01, 1.0, 50)
    for eta in (1.01, 1.33, 1.5, 2.0, 3.0):
        f0 = ((eta - 1) / (eta + 1)) ** 2
        assert principled.fresnel_dielectric(1.0, eta) == pytest.approx(f0, rel=1e-12)
        assert principled.f0_of_ior(eta) == pytest.approx(f0, rel=1e-12)
        np.testing.assert_allclose(principled.fresnel_dielectric(c, eta), fresnel_exact(c, eta), rtol=1e-10)
        assert principled.fresnel_dielectric(0.0, eta) == pytest.approx(1.0)


def test_fresnel_f82_forms():
    c = np.linspace(0.0, 1.0, 41)
    f0 = np.array([0.04, 0.5, 0.9])
    schlick = f0 + (1 - f0) * (1 - c[:, None]) ** 5
    np.testing.assert_allclose(principled.fresnel_f82(c, f0, np.ones(3)), schlick, rtol=1e-12)
    # the defining property: F(1/7) = tint · F_schlick(1/7)
    for tint in ([0.2, 0.5, 0.8], [1.0, 0.0, 0.3]):
        tint = np.array(tint)
        s7 = f0 + (1 - f0) * (6 / 7) ** 5
        np.testing.assert_allclose(principled.fresnel_f82(np.array(1 / 7), f0, tint), tint * s7, rtol=1e-10,
                                   atol=1e-14)
        # Fss is the exact hemispherical average 2∫F c dc (where the clamp does not engage)
        x, w = np.polynomial.legendre.leggauss(32)
        cc = 0.5 * (x + 1)
        raw = f0 + (1 - f0) * (1 - cc[:, None]) ** 5 \
            - s7 * 7 / (6 / 7) ** 6 * (1 - tint) * cc[:, None] * (1 - cc[:, None]) ** 6
        if raw.min() >= 0:
            np.testing.assert_allclose(principled.fss_f82(f0, tint), np.sum(w[:, None] * cc[:, None] * raw, 0),
                                       rtol=1e-10)
    assert principled.fresnel_f82(np.array(1.0), f0, np.array([0.3, 0.3, 0.3])) == pytest.approx(f0)


def test_fss_dielectric_fit_is_near_the_hemispherical_average():
    # Cycles' fit (η−1)/(4.08567 + 1.00071 η) of 2∫F_d(c) c dc: within 3 % for 1.5 ≤ η ≤ 3
    x, w = np.polynomial.legendre.leggauss(64)
    c = 0.5 * (x + 1)
    for eta in (1.5, 1.8, 2.2, 3.0):
        assert principled.fss_dielectric(eta) == pytest.approx(np.sum(w * c * fresnel_exact(c, eta)), rel=3e-2)
    for eta in (1.05, 1.2, 1.33, 1.45):
        assert principled.fss_dielectric(eta) == pytest.approx(np.sum(w * c * fresnel_exact(c, eta)), abs=7e-3)


def test_adjusted_ior():
    for ior in (1.1, 1.45, 1.5, 2.4):
        assert principled.adjusted_ior(ior, 0.5) == ior
        assert principled.adjusted_ior(ior, 0.0) == 1.0
    f = principled.f0_of_ior
    assert f(principled.adjusted_ior(1.5, 1.0)) == pytest.approx(2 * f(1.5), rel=1e-12)
    assert f(principled.adjusted_ior(1.5, 0.25)) == pytest.approx(0.5 * f(1.5), rel=1e-12)
    # F0 clamps at 0.99
    assert f(principled.adjusted_ior(3.0, 1000.0)) == pytest.approx(0.99, rel=1e-9)


# --- 5. receiver and texel weights -----------------------------------------------------------------
def random_materials(rng, n):
    def pick(ends, lo, hi):
        return np.where(rng.random(n) < 0.3, rng.choice(ends, n), rng.uniform(lo, hi, n))
    p = Principled(rng.random((n, 3)), pick([0.0, 1.0], 0, 1), pick([0.0, 1.0], 0, 1), pick([1.0, 3.0], 1, 3),
                   rng.random((n, 3)), pick([0.0, 1.0], 0, 1), pick([0.0, 1.0], 0, 1), pick([1.0, 3.0], 1, 3),
                   rng.random((n, 3)))
    return p, pick([0.0, 1.0], 0, 1)


def test_black_material_without_specular_gives_zero():
    mu = np.array([0.0, 0.3, 1.0])
    p = mat(3, base=0.0, metallic=0.0, roughness=0.4, ior=principled.adjusted_ior(1.5, 0.0), coat_weight=0.0)
    assert np.all(p.ior == 1.0)
    for out in principled.receiver_weights(p, mu) + principled.texel_weights(p, mu)[:2]:
        assert np.all(out == 0.0)
    # a control: level 0.5 brings the specular back
    q = mat(3, base=0.0, metallic=0.0, roughness=0.4, ior=principled.adjusted_ior(1.5, 0.5))
    assert np.all(principled.receiver_weights(q, mu)[1] > 0.03)


def test_weights_are_finite_and_bounded_for_random_inputs():
    p, mu = random_materials(np.random.default_rng(7), 2000)
    alb, spec, coat = principled.receiver_weights(p, mu)
    t_alb, t_spec, alpha = principled.texel_weights(p, mu)
    for x in (alb, spec, coat, t_alb, t_spec, alpha):
        assert np.all(np.isfinite(x)) and np.all(x >= 0.0)
    # albedos are at most 1; the receiver's lobe factors k·F̄ may exceed 1 (k ≈ 1/E up to 1/0.31 at
    # r = 1) but at most by 1/E, because they multiply ∫ f_ss cos ≤ E
    for x in (alb, t_alb, t_spec, alpha):
        assert x.max() <= 1.0 + 1e-9
    assert spec.max() > 1.5           # k really is applied (white-ish metals at r ≈ 1)
    e_b, _ = principled.ggx_albedo(p.roughness, mu)
    e_c, _ = principled.ggx_albedo(p.coat_roughness, mu)
    assert np.all(spec * e_b[:, None] <= 1.0 + 1e-9)
    assert np.all(coat * e_c <= 1.0 + 1e-9)


def test_texel_diffuse_albedo_is_the_cosine_weighted_mean():
    p, mu = random_materials(np.random.default_rng(11), 400)
    x, w = np.polynomial.legendre.leggauss(64)
    mus = 0.5 * (x + 1)
    ref = np.zeros((len(p), 3))
    for m, wt in zip(mus, w):                        # 2∫ w_d(μ) μ dμ = Σ w_i μ_i w_d(μ_i) on [−1, 1] weights
        ref += wt * m * principled._layers(p, np.full(len(p), m))["diffuse"]
    np.testing.assert_allclose(principled.texel_weights(p, mu)[0], ref * p.base, atol=1e-3)
    # the view-independent part: a metal-free, specular-free texel reflects exactly its base colour
    q = mat(4, base=(0.2, 0.5, 0.9), ior=1.0)
    np.testing.assert_allclose(principled.texel_weights(q, np.linspace(0, 1, 4))[0], q.base, rtol=1e-12)


# --- 6. coat -----------------------------------------------------------------------------------------
def test_coat_attenuates_layers_below_by_its_albedo():
    # a coat of roughness 0.25 and IOR 1.5 is the §2.3 dielectric: below = 1 − w_c·GlossCol
    mu = np.cos(np.radians(ANGLES))
    plain = principled._layers(grey_dielectric(len(mu)), mu)
    for wc in (1.0, 0.5):
        lay = principled._layers(grey_dielectric(len(mu), coat_weight=wc, coat_roughness=0.25, coat_ior=1.5), mu)
        np.testing.assert_allclose(lay["below"], np.repeat(1 - wc * GLOSSCOL[:, None], 3, 1), atol=2e-3)
        np.testing.assert_allclose(lay["coat_albedo"], wc * GLOSSCOL, atol=3e-3)
        for key in ("dielectric_albedo", "diffuse"):
            np.testing.assert_allclose(lay[key], lay["below"] * plain[key], rtol=1e-12)


def test_coat_of_ior_1_reflects_nothing():
    # F_d(c, 1) = 0 for c > 0: the exact brdf's coat lobe is 0, so its weight and albedo must be too
    mu = np.array([0.0, 0.02, 0.05, 0.3])
    p = mat(4, base=1.0, roughness=0.5, ior=1.0, coat_weight=1.0, coat_roughness=0.0, coat_ior=1.0)
    lay = principled._layers(p, mu)
    total = lay["dielectric_albedo"] + lay["metal_albedo"] + lay["coat_albedo"][:, None] + lay["diffuse"] * p.base
    assert np.all(total <= 1.0 + 1e-9)
    assert np.all(lay["coat_albedo"] == 0.0) and np.all(principled.receiver_weights(p, mu)[2] == 0.0)


def test_coat_tint_multiplies_layers_below_by_tint_power():
    tint = np.array([0.8, 0.5, 0.2])
    eta = 1.5
    for mu, wc in ((1.0, 1.0), (0.5, 1.0), (0.5, 0.4)):
        white = principled._layers(mat(base=0.7, metallic=0.3, coat_weight=wc, coat_ior=eta, coat_roughness=0.2),
                                   np.array([mu]))
        tinted = principled._layers(mat(base=0.7, metallic=0.3, coat_weight=wc, coat_ior=eta, coat_roughness=0.2,
                                        coat_tint=tint), np.array([mu]))
        cos_t = np.sqrt(1 - (1 - mu * mu) / eta ** 2)
        factor = 1 + wc * (tint ** (1 / cos_t) - 1)
        if mu == 1.0 and wc == 1.0:
            np.testing.assert_allclose(factor, tint)
        for key in ("below", "metal", "dielectric", "diffuse", "metal_albedo", "dielectric_albedo"):
            np.testing.assert_allclose(tinted[key], white[key] * factor, rtol=1e-12, err_msg=key)
        # the coat lobe itself is not tinted
        assert tinted["coat"] == pytest.approx(white["coat"][0], rel=1e-12)


def test_layer_table_matches_the_per_pair_layers():
    # the brute force interpolates each texel's layer factors on MU_NODES view cosines
    # (principled.LayerTable); against evaluating them per pair it must stay below 1e-3 of the
    # largest value (measured 4.7e-4, at grazing views where E and s bend fastest)
    rng = np.random.default_rng(3)
    n, k = 6, 400
    p = principled.Principled(rng.uniform(0, 1, (n, 3)), rng.choice([0.0, 0.5, 1.0], n), rng.uniform(0, 1, n),
                              rng.choice([1.0, 1.3, 1.5, 2.5], n), rng.uniform(0.5, 1, (n, 3)),
                              rng.choice([0.0, 1.0], n), rng.uniform(0, 1, n), 1.5, rng.uniform(0.5, 1, (n, 3)))
    nrm = np.tile([0.0, 0.0, 1.0], (n, 1, 1))
    v = rng.normal(size=(n, k, 3))
    v[..., 2] = np.abs(v[..., 2])
    v /= np.linalg.norm(v, axis=-1, keepdims=True)
    light = np.tile(np.array([0.3, -0.2, 1.0]) / np.linalg.norm([0.3, -0.2, 1.0]), (n, 1, 1))
    exact = principled.brdf(p, nrm, v, light)
    tab = principled.brdf(p, nrm, v, light, table=(principled.LayerTable(p), np.arange(n)))
    for e, t in zip(exact, tab):
        assert np.abs(t - e).max() <= 1e-3 * np.abs(e).max()
        assert np.abs(e).max() > 0
