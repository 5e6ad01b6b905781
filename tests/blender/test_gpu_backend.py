"""GLSL backend (gpu module, llvmpipe in CI) against the core's float64 numpy path.

Stated tolerances (float32 GLSL vs float64 numpy), per quantity:

* shading, every receiver model except asg-asg (planar: its boxes on the synthetic scene's
  diffuse wall, seen by the glossy floor): relative L2 of the indirect pass ≤ 2e-5 and
  max |error| ≤ 1e-4 · max |reference|; asg-asg (3×3 eigen-decomposition in float32): 5e-4 / 2e-3;
* generation (importance cells equal too: ties are decided at 5 significant digits): μ within 1e-6 of the RSM extent, power and J relative 1e-5 (J 2e-3:
  η = B(r) amplifies the float32 rounding of the mean length r by 1/(1 − r)), axis 1e-5,
  η relative 2e-3; the covariance within 1e-6 of the extent², the direction of the rows
  (VSGLSet.grid) within 1e-4 where it is defined;
* zero NaN/Inf anywhere, including the hard cases.
"""
import numpy as np
import pytest

bpy = pytest.importorskip("bpy")

from test_engine import read_exr, render_exr, rgb  # noqa: E402

MODELS = ("pg2015", "sg", "asg-asg", "sg2024", "planar")
TOL = {"pg2015": (2e-5, 1e-4), "sg": (2e-5, 1e-4), "sg2024": (2e-5, 1e-4), "asg-asg": (5e-4, 2e-3),
       "planar": (2e-5, 1e-4)}


@pytest.fixture(scope="module")
def vsgl_pkg(vsgl_module):
    import importlib
    return importlib.import_module("bl_ext.user_default.vsgl.vsgl_addon")


def in_gpu(pkg, fn):
    from bl_ext.user_default.vsgl.vsgl_addon.gpu.context import call_with_gpu_context
    return call_with_gpu_context(fn)


def scene_inputs(core, offset=(0.0, 0.0, 0.0), rsm_res=32, w=40, h=24):
    quads, light, cam = core.synthetic.wall_and_floor(offset=offset)
    rsm = core.synthetic.spot_rsm(quads, light[0], light[1], light[2], rsm_res, light[3])
    gb = core.synthetic.camera_gbuffer(quads, cam[0], cam[1], cam[2], w, h)
    return rsm, gb


def rel_errors(a, b):
    a, b = np.asarray(a, np.float64), np.asarray(b, np.float64)
    l2 = np.linalg.norm(a - b) / max(np.linalg.norm(b), 1e-30)
    mx = np.abs(a - b).max() / max(np.abs(b).max(), 1e-30)
    return l2, mx


def core_of(pkg):
    import importlib
    names = ("synthetic", "vsgl", "shading", "reference", "metrics")
    mods = {n: importlib.import_module(f"{pkg.__name__}.core.{n}") for n in names}
    return type("Core", (), mods)


def test_shading_parity_every_model(vsgl_pkg):
    core = core_of(vsgl_pkg)
    from bl_ext.user_default.vsgl.vsgl_addon.gpu import shade as gshade
    rsm, gb = scene_inputs(core)
    sets = {"importance": core.vsgl.generate(rsm, "importance", count=32),
            "texels": core.vsgl.generate(rsm, "texels")}
    out = in_gpu(vsgl_pkg, lambda: {(c, m): gshade.shade(gb, vs, m) for c, vs in sets.items()
                                    for m in MODELS})
    for (c, m), g in out.items():
        ref = core.shading.shade(gb, sets[c], m, dtype=np.float64)
        assert np.isfinite(g.total).all()
        l2, mx = rel_errors(g.total, ref.total)
        tol_l2, tol_max = TOL[m]
        assert l2 <= tol_l2 and mx <= tol_max, (c, m, l2, mx)
        assert np.abs(ref.total).max() > 0  # the comparison is not vacuous


def test_principled_shading_parity(vsgl_pkg):
    """The Principled receiver terms — per-VSGL Fresnel of the base lobe and the coat lobe — in
    GLSL against float64 numpy, for every model, with real per-pixel factors from the core."""
    import importlib
    core = core_of(vsgl_pkg)
    principled = importlib.import_module(f"{vsgl_pkg.__name__}.core.principled")
    from bl_ext.user_default.vsgl.vsgl_addon.gpu import shade as gshade
    rsm, gb = scene_inputs(core)
    n = len(gb)
    rng = np.random.default_rng(5)
    p = principled.Principled(rng.uniform(0, 1, (n, 3)), rng.choice([0.0, 0.5, 1.0], n), rng.uniform(0.1, 1, n),
                              rng.choice([1.0, 1.3, 1.5, 2.5], n), rng.uniform(0.5, 1, (n, 3)),
                              rng.choice([0.0, 1.0], n), 0.1, 1.5, rng.uniform(0.5, 1, (n, 3)))
    mu = np.clip(np.sum(core.shading.normalize(gb.normal) * core.shading.normalize(gb.view), -1), 0, 1)
    albedo, spec, coat = principled.receiver_weights(p, mu)
    gb = core.shading.GBuffer(gb.position, gb.normal, gb.view, albedo, spec, p.roughness ** 2, gb.valid,
                              coat, np.full(n, 0.01), None, principled.receiver_fresnel(p, mu))
    assert np.abs(gb.fresnel[:, 1]).max() > 0.5 and gb.coat.max() > 0   # both terms are exercised
    vs = core.vsgl.generate(rsm, "importance", count=32)
    out = in_gpu(vsgl_pkg, lambda: {m: gshade.shade(gb, vs, m) for m in MODELS})
    for m, g in out.items():
        ref = core.shading.shade(gb, vs, m, dtype=np.float64)
        l2, mx = rel_errors(g.total, ref.total)
        assert l2 <= TOL[m][0] and mx <= TOL[m][1], (m, l2, mx)
        # the per-VSGL Fresnel changes the result (the test is not vacuous)
        plain = core.shading.shade(core.shading.GBuffer(gb.position, gb.normal, gb.view, albedo, spec,
                                                        gb.alpha, gb.valid, coat, gb.coat_alpha), vs, m,
                                   dtype=np.float64)
        assert rel_errors(plain.glossy, ref.glossy)[0] > 10 * TOL[m][0]


def test_rough_shortcut_parity(vsgl_pkg):
    core = core_of(vsgl_pkg)
    from bl_ext.user_default.vsgl.vsgl_addon.gpu import shade as gshade
    rsm, gb = scene_inputs(core)
    alpha = np.array(gb.alpha)
    alpha[::2] = 0.7                                       # half the receivers take the shortcut
    gb.alpha = alpha
    vs = core.vsgl.generate(rsm, "importance", count=32)
    for m in MODELS:
        g = in_gpu(vsgl_pkg, lambda: gshade.shade(gb, vs, m, rough_cutoff=0.64))
        ref = core.shading.shade(gb, vs, m, dtype=np.float64, rough_cutoff=0.64)
        l2, mx = rel_errors(g.total, ref.total)
        assert l2 <= TOL[m][0] and mx <= TOL[m][1], (m, l2, mx)


def test_shading_far_from_origin(vsgl_pkg):
    """Hard case: the whole scene 1e4 units away — the image equals the canonical one."""
    core = core_of(vsgl_pkg)
    from bl_ext.user_default.vsgl.vsgl_addon.gpu import shade as gshade
    rsm0, gb0 = scene_inputs(core)
    rsm1, gb1 = scene_inputs(core, offset=(1e4, -1e4, 1e4))
    vs0 = core.vsgl.generate(rsm0, "importance", count=32)
    vs1 = core.vsgl.generate(rsm1, "importance", count=32)
    g = in_gpu(vsgl_pkg, lambda: gshade.shade(gb1, vs1, "sg2024"))
    ref = core.shading.shade(gb0, vs0, "sg2024", dtype=np.float64)
    l2, _ = rel_errors(g.total, ref.total)
    assert l2 < 1e-3, l2


def hard_gbuffer(core, vs, rng):
    """Receivers at VSGL means, grazing and back-facing views, roughness 2^-31 … 1, black albedo."""
    n = 512
    pos = np.concatenate([vs.origin + vs.mean[rng.integers(0, len(vs), n // 2)],
                          vs.origin + rng.normal(size=(n // 2, 3))])
    nrm = rng.normal(size=(n, 3))
    view = rng.normal(size=(n, 3))
    view[: n // 4] = nrm[: n // 4] * 1e-7 + np.cross(nrm[: n // 4], [0.0, 0.0, 1.0])  # grazing
    alpha = rng.choice([2.0 ** -31, 1e-4, 0.0225, 0.5, 1.0], n)
    albedo = rng.uniform(size=(n, 3))
    albedo[:32] = 0.0
    return core.shading.GBuffer(pos, nrm, view, albedo, np.full((n, 3), 0.9), alpha)


def test_hard_cases_finite_and_in_parity(vsgl_pkg):
    core = core_of(vsgl_pkg)
    from bl_ext.user_default.vsgl.vsgl_addon.gpu import shade as gshade
    rng = np.random.default_rng(7)
    rsm, _ = scene_inputs(core)
    vs = core.vsgl.generate(rsm, "tiles", level=2)
    gb = hard_gbuffer(core, vs, rng)
    out = in_gpu(vsgl_pkg, lambda: {m: gshade.shade(gb, vs, m) for m in MODELS})
    for m, g in out.items():
        assert np.isfinite(g.diffuse).all() and np.isfinite(g.glossy).all(), m
        ref = core.shading.shade(gb, vs, m, dtype=np.float64)
        f32 = core.shading.shade(gb, vs, m, dtype=np.float32)
        # near-mirror receivers at n·v = 1e-7 are ill-conditioned in any float32 code (n·v itself
        # is rounded by ~50 %): the GLSL pass must be as close to float64 as numpy's float32 is
        l2, _ = rel_errors(g.total, ref.total)
        l2_np32, _ = rel_errors(f32.total, ref.total)
        assert l2 <= 2.0 * l2_np32 + 10 * TOL[m][0], (m, l2, l2_np32)


@pytest.mark.parametrize("clustering,kw", [("two", {}), ("tiles", {"level": 2}), ("texels", {}),
                                           ("importance", {"count": 48})])
def test_generation_parity(vsgl_pkg, clustering, kw):
    core = core_of(vsgl_pkg)
    from bl_ext.user_default.vsgl.vsgl_addon.gpu import generate as ggen
    rsm, _ = scene_inputs(core, offset=(1e4, 0.0, -1e4))  # far from the origin (H8)
    ref = core.vsgl.generate(rsm, clustering, **kw)
    g = in_gpu(vsgl_pkg, lambda: ggen.generate(rsm, clustering, **kw))
    assert len(g) == len(ref) > 0
    extent = np.ptp(rsm.position[rsm.valid], axis=0).max()
    assert np.abs((g.origin + g.mean) - (ref.origin + ref.mean)).max() <= 1e-6 * extent
    assert np.abs(g.variance - ref.variance).max() <= 1e-6 * extent ** 2
    assert rel_errors(g.power, ref.power)[1] <= 1e-5
    assert np.abs(g.axis - ref.axis).max() <= 1e-5
    assert np.abs(g.sharpness / ref.sharpness - 1).max() <= 2e-3
    assert rel_errors(g.intensity, ref.intensity)[1] <= 2e-3
    assert (g.component == ref.component).all()
    assert g.variance_floor == pytest.approx(ref.variance_floor)
    assert np.abs(g.covariance - ref.covariance).max() <= 1e-6 * extent ** 2
    assert (g.texels == ref.texels).all()
    scale = np.linalg.norm(ref.grid, axis=-1)
    defined = scale > 1e-3 * np.sqrt(ref.variance)
    if clustering != "texels":
        assert defined.any()
    cos = np.einsum("ij,ij->i", g.grid[defined], ref.grid[defined]) \
        / (np.linalg.norm(g.grid[defined], axis=-1) * scale[defined])
    assert np.all(cos >= 1.0 - 1e-4)


def test_zero_power_rsm_gives_no_vsgls(vsgl_pkg):
    core = core_of(vsgl_pkg)
    from bl_ext.user_default.vsgl.vsgl_addon.gpu import generate as ggen
    rsm, _ = scene_inputs(core)
    rsm.albedo[:] = 0.0
    rsm.specular[:] = 0.0
    for clustering in ("two", "importance"):
        g = in_gpu(vsgl_pkg, lambda: ggen.generate(rsm, clustering, count=16))
        assert len(g) == 0


def test_cancel_between_bands(vsgl_pkg):
    core = core_of(vsgl_pkg)
    from bl_ext.user_default.vsgl.vsgl_addon.gpu import shade as gshade
    rsm, gb = scene_inputs(core)
    vs = core.vsgl.generate(rsm, "two")
    with pytest.raises(core.shading.Cancelled):
        in_gpu(vsgl_pkg, lambda: gshade.shade(gb, vs, "sg2024", should_stop=lambda: True))


def test_rendered_scene_glsl_equals_numpy(demo_scene, tmp_path):
    """The engine end to end: same raster, same clusters, GLSL vs NumPy indirect pass."""
    demo_scene.vsgl.direct_source = "NONE"
    demo_scene.vsgl.clustering = "tiles"
    demo_scene.vsgl.level = 3
    out = {}
    for backend in ("GLSL", "NUMPY"):
        demo_scene.vsgl.backend = backend
        render_exr(demo_scene, tmp_path / f"{backend}.exr")
        out[backend] = read_exr(tmp_path / f"{backend}.exr")
    for layer in ("VSGL Indirect", "VSGL Diffuse", "VSGL Glossy"):
        a, b = rgb(out["GLSL"], f"ViewLayer.{layer}"), rgb(out["NUMPY"], f"ViewLayer.{layer}")
        assert np.isfinite(a).all()
        assert np.abs(b).max() > 0
        l2, mx = rel_errors(a, b)
        assert l2 <= 1e-4 and mx <= 1e-3, (layer, l2, mx)


def test_float64_runs_on_numpy_with_a_message(demo_scene, tmp_path, capfd):
    demo_scene.vsgl.direct_source = "NONE"
    demo_scene.vsgl.backend = "AUTO"
    demo_scene.vsgl.precision = "float64"
    render_exr(demo_scene, tmp_path / "f64.exr")
    captured = capfd.readouterr()
    assert "Float64 precision runs on the NumPy backend" in captured.out + captured.err
    assert "VSGL timings (numpy)" in captured.out + captured.err


def test_tables_wider_than_a_texture(vsgl_pkg):
    """More clusters and VSGLs than a texture side holds (16 384): texel clusters of a 128² RSM
    (about 2 × 14 000 texels of each component) — the tables wrap (textures.pack_table)."""
    core = core_of(vsgl_pkg)
    from bl_ext.user_default.vsgl.vsgl_addon.gpu import generate as ggen
    from bl_ext.user_default.vsgl.vsgl_addon.gpu import shade as gshade
    rsm, gb = scene_inputs(core, rsm_res=128, w=10, h=6)
    ref = core.vsgl.generate(rsm, "texels")
    assert len(ref) > 16384
    g, img = in_gpu(vsgl_pkg, lambda: (lambda vs: (vs, gshade.shade(gb, vs, "pg2015")))(
        ggen.generate(rsm, "texels")))
    assert len(g) == len(ref)
    assert rel_errors(g.power, ref.power)[1] <= 1e-5
    want = core.shading.shade(gb, ref, "pg2015", dtype=np.float64).total
    assert rel_errors(img.total, want)[0] <= 1e-4


def gpu_gbuffer_textures(gb, origin, w):
    from bl_ext.user_default.vsgl.vsgl_addon.gpu.shade import gbuffer_textures
    return gbuffer_textures(gb, origin, w)


def test_tile_stats_parity(vsgl_pkg):
    core = core_of(vsgl_pkg)
    from bl_ext.user_default.vsgl.vsgl_addon.core import culling
    from bl_ext.user_default.vsgl.vsgl_addon.gpu import cull as gcull
    from bl_ext.user_default.vsgl.vsgl_addon.gpu import textures
    w, h = 72, 40
    rsm, gb = scene_inputs(core, w=w, h=h)
    vs = core.vsgl.generate(rsm, "importance", count=16)
    ids, (tx, ty) = culling.tile_ids(w, h)
    want = culling.tile_stats(gb, vs.origin, ids, tx * ty)
    rows = in_gpu(vsgl_pkg, lambda: textures.unpack_table(
        gcull.tile_stats(gpu_gbuffer_textures(gb, vs.origin, w), w, h)[0], tx * ty, gcull.STATS_ROWS))
    got = {"centre": rows[0, :, :3], "radius": rows[0, :, 3], "axis": rows[1, :, :3], "half": rows[1, :, 3],
           "z_axis": rows[2, :, :3], "z_half": rows[2, :, 3], "nv_min": rows[3, :, 0],
           "alpha_min": rows[3, :, 1], "alpha_max": rows[3, :, 2], "count": rows[3, :, 3],
           "rho_d": rows[4, :, 0], "rho_s": rows[4, :, 1]}
    assert (want["count"] > 0).sum() >= 6
    for key, value in got.items():
        tol = 2e-3 if key in ("half", "z_half") else 1e-5   # float32 acos near 1: ANGLE_SLACK covers it
        assert np.allclose(value, want[key], rtol=tol, atol=tol), key


@pytest.mark.parametrize("model", MODELS)
def test_gpu_culling_matches_numpy_and_keeps_its_bound(vsgl_pkg, model):
    """Same L_ref (1e-4), the same keep bits but for ≤ 0.5 % of pairs (float32 bounds near a
    bucket edge), and the culled GLSL image within the GPU's own per-tile bound of the full one."""
    core = core_of(vsgl_pkg)
    from bl_ext.user_default.vsgl.vsgl_addon.core import culling
    from bl_ext.user_default.vsgl.vsgl_addon.gpu import cull as gcull
    from bl_ext.user_default.vsgl.vsgl_addon.gpu import shade as gshade
    from bl_ext.user_default.vsgl.vsgl_addon.gpu import textures
    w, h = 96, 64
    rsm, gb = scene_inputs(core, w=w, h=h)
    vs = core.vsgl.generate(rsm, "importance", count=48)
    floors = (core.shading.variance_floor(vs, np.float64), core.shading.variance_floor(vs))
    want = culling.cull(gb, w, h, vs, floors[0], model, 0.1, core.shading.shade)

    def job():
        gtex = gpu_gbuffer_textures(gb, vs.origin, w)
        table = gshade.vsgl_table(vs)
        mask, tc = gcull.cull_textures(gtex, w, h, table, len(vs), floors, model, 0.1)
        full = gshade.shade_textures(gtex, w, h, table, len(vs), floors[1], model)
        cut = gshade.shade_textures(gtex, w, h, table, len(vs), floors[1], model, cull=mask)
        dl = lambda t: textures.download(t[0])[:, :3] + textures.download(t[1])[:, :3]
        return tc, dl(full), dl(cut)
    tc, full, cut = in_gpu(vsgl_pkg, job)
    assert tc.reference == pytest.approx(want.reference, rel=1e-4)
    assert (tc.keep != want.keep).mean() <= 0.005
    assert 0.2 < tc.kept_fraction                             # never everything
    if model in ("pg2015", "sg"):   # glossy bounds that know the reflection direction well
        assert tc.kept_fraction < 0.9
    err = np.abs(cut - full).max(-1)
    assert np.all(err <= tc.error_bound[want.tile_of_pixel()] * 1.001 + 1e-6 * np.abs(full).max())
    assert tc.error_bound.max() <= 0.1 * tc.reference * 1.001


def test_culled_shading_parity(vsgl_pkg):
    """The GLSL kernel walking a mask equals numpy shading with the same mask (stated TOL)."""
    core = core_of(vsgl_pkg)
    from bl_ext.user_default.vsgl.vsgl_addon.core import culling
    from bl_ext.user_default.vsgl.vsgl_addon.gpu import shade as gshade
    w, h = 96, 64
    rsm, gb = scene_inputs(core, w=w, h=h)
    vs = core.vsgl.generate(rsm, "importance", count=80)     # two mask texels per tile
    tc = culling.cull(gb, w, h, vs, core.shading.variance_floor(vs, np.float64), "pg2015", 0.2,
                      core.shading.shade)
    assert tc.kept_fraction < 0.9
    for model in MODELS:                                      # any mask: here pg2015's
        g = in_gpu(vsgl_pkg, lambda: gshade.shade(gb, vs, model, width=w, cull=tc))
        ref = core.shading.shade(gb, vs, model, dtype=np.float64, cull=tc)
        l2, mx = rel_errors(g.total, ref.total)
        assert l2 <= TOL[model][0] and mx <= TOL[model][1], (model, l2, mx)


def test_gpu_culling_with_more_vsgls_than_a_table_row(vsgl_pkg):
    """More VSGLs than one table row holds (4096; texel clusters of a 64² RSM): the cull kernel
    and the mask walk of the shading kernel read wrapped tables; the keep bits still match
    numpy's and the culled image keeps its bound."""
    core = core_of(vsgl_pkg)
    from bl_ext.user_default.vsgl.vsgl_addon.core import culling
    from bl_ext.user_default.vsgl.vsgl_addon.gpu import cull as gcull
    from bl_ext.user_default.vsgl.vsgl_addon.gpu import shade as gshade
    from bl_ext.user_default.vsgl.vsgl_addon.gpu import textures
    w, h = 40, 24
    rsm, gb = scene_inputs(core, rsm_res=64, w=w, h=h)
    vs = core.vsgl.generate(rsm, "texels")
    assert len(vs) > 4096
    floors = (core.shading.variance_floor(vs, np.float64), core.shading.variance_floor(vs))
    want = culling.cull(gb, w, h, vs, floors[0], "pg2015", 0.05, core.shading.shade)

    def job():
        gtex = gpu_gbuffer_textures(gb, vs.origin, w)
        table = gshade.vsgl_table(vs)
        assert table[2] > 1
        mask, tc = gcull.cull_textures(gtex, w, h, table, len(vs), floors, "pg2015", 0.05)
        dl = lambda t: textures.download(t[0])[:, :3] + textures.download(t[1])[:, :3]
        full = dl(gshade.shade_textures(gtex, w, h, table, len(vs), floors[1], "pg2015"))
        return tc, full, dl(gshade.shade_textures(gtex, w, h, table, len(vs), floors[1], "pg2015", cull=mask))
    tc, full, cut = in_gpu(vsgl_pkg, job)
    assert (tc.keep != want.keep).mean() <= 0.005
    assert tc.kept_fraction < 0.95 and tc.error_bound.max() <= 0.05 * tc.reference * 1.001
    err = np.abs(cut - full).max(-1)
    assert 0 < err.max() and np.all(err <= tc.error_bound[want.tile_of_pixel()] * 1.001 + 1e-6 * np.abs(full).max())


def test_generation_parity_with_clusters_cut_along_their_normal(vsgl_pkg):
    """A court and its roof 15 m above it in one sun RSM, 1e4 from the origin: the importance
    clusters over the court's edge are cut along their normal (core/vsgl.importance_partition), so
    clusters share rectangles and the GLSL reduction counts the texels of its label only — the
    same VSGLs as numpy's, none centred between the layers."""
    core = core_of(vsgl_pkg)
    from bl_ext.user_default.vsgl.vsgl_addon.gpu import generate as ggen
    h = w = 32
    y, x = (v.astype(float) for v in np.divmod(np.arange(h * w), w))
    inside = (np.abs(x - 15.5) < 7) & (np.abs(y - 15.5) < 7)
    pos = np.stack([0.5 * x + 1e4, 0.5 * y, np.where(inside, -7.0, 8.0) - 1e4], -1)
    up = np.broadcast_to([0.0, 0.0, 1.0], pos.shape)
    flux = np.ones((h * w, 3)) * (1.0 + 0.5 * np.sin(x))[:, None]
    rsm = core.vsgl.RSM(pos, up, np.full((h * w, 3), 0.5), np.zeros((h * w, 3)), 0.5, flux, up, (h, w))
    ref = core.vsgl.generate(rsm, "importance", count=24)
    g = in_gpu(vsgl_pkg, lambda: ggen.generate(rsm, "importance", count=24))
    assert len(g) == len(ref) == 24
    z = ref.origin[2] + ref.mean[:, 2] + 1e4
    assert np.all(np.isclose(z, -7.0, atol=1e-6) | np.isclose(z, 8.0, atol=1e-6)), z
    assert np.abs((g.origin + g.mean) - (ref.origin + ref.mean)).max() <= 1e-6 * 1e4
    assert rel_errors(g.power, ref.power)[1] <= 1e-5
    assert (g.texels == ref.texels).all()
    assert np.abs(g.covariance - ref.covariance).max() <= 1e-5 * 16 ** 2
