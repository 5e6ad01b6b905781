"""Point and spot lights with a radius (Cycles' sphere, and with soft falloff its facing disk):
the closed forms of core/lights against float64 quadrature over the cone, the sphere and the disk."""
import numpy as np
import pytest

from vsgl_addon.core.lights import (cap_irradiance, local_light_irradiance, local_light_texel_flux,
                                    perspective_texel_solid_angle)


def frame(axis):
    a = np.asarray(axis, float) / np.linalg.norm(axis)
    t = np.cross(a, [1.0, 0, 0] if abs(a[0]) < 0.9 else [0, 1.0, 0])
    t /= np.linalg.norm(t)
    return t, np.cross(a, t), a


def cone_quadrature(cos_theta, sigma, n=500):
    """∫ max(n·ω, 0) dω over the cone of half angle σ about +Z, n at θ from it; / (π sin²σ)."""
    u = 1.0 - (np.arange(n) + 0.5) / n * (1.0 - np.cos(sigma))     # cos of the angle from the axis
    phi = (np.arange(2 * n) + 0.5) / (2 * n) * 2.0 * np.pi
    uu, pp = np.meshgrid(u, phi, indexing="ij")
    s = np.sqrt(1.0 - uu * uu)
    w = np.stack([s * np.cos(pp), s * np.sin(pp), uu], -1)
    nrm = np.array([np.sqrt(1.0 - cos_theta ** 2), 0.0, cos_theta])
    d_omega = (1.0 - np.cos(sigma)) / n * (2.0 * np.pi / (2 * n))
    return np.maximum(w @ nrm, 0.0).sum() * d_omega / (np.pi * np.sin(sigma) ** 2)


@pytest.mark.parametrize("sigma", [0.05, 0.4, 1.0, 1.5])
def test_cap_irradiance_matches_the_cone_quadrature(sigma):
    for theta in np.linspace(0.0, np.pi, 13):
        c = np.cos(theta)
        got = float(cap_irradiance(c, np.sin(sigma) ** 2))
        ref = cone_quadrature(c, sigma)
        assert abs(got - ref) < 2e-3 * max(ref, 0.05), (sigma, theta, got, ref)
    assert np.allclose(cap_irradiance([0.3, -0.2], 0.0), [0.3, 0.0])    # σ → 0: the point light


def sphere_quadrature(x, n, r, n_grid=700):
    """E/I at x (normal n) from a Lambertian sphere of radius r at the origin, radiance I/(πr²):
    ∫ L cos θ_s max(cos θ_x, 0)/t² dA over the sphere's points x sees (the sphere convex)."""
    inside = np.linalg.norm(x) < r
    lo = -1.0 if inside else r / np.linalg.norm(x)       # outside: the cap x sees, about the axis to x
    e1, e2, a = frame(x)
    ct = 1.0 - (np.arange(n_grid) + 0.5) / n_grid * (1.0 - lo)
    phi = (np.arange(2 * n_grid) + 0.5) / (2 * n_grid) * 2.0 * np.pi
    cc, pp = np.meshgrid(ct, phi, indexing="ij")
    st = np.sqrt(1.0 - cc * cc)
    nrm_s = ((st * np.cos(pp))[..., None] * e1 + (st * np.sin(pp))[..., None] * e2
             + cc[..., None] * a).reshape(-1, 3)
    y = r * nrm_s
    dA = 2.0 * np.pi * (1.0 - lo) * r * r / nrm_s.shape[0]
    v = y - x
    t2 = np.einsum("ij,ij->i", v, v)
    t = np.sqrt(t2)
    cos_s = -np.einsum("ij,ij->i", nrm_s, v) / t
    cos_s = np.abs(cos_s) if inside else np.maximum(cos_s, 0.0)       # from inside: the inner side
    cos_x = np.maximum(v @ n / t, 0.0)
    return float((cos_s * cos_x / t2).sum() * dA / (np.pi * r * r))


def disk_quadrature(x, n, r, n_grid=800):
    """E/I at x (normal n) from a Lambertian disk of radius r at the origin facing x, radiance
    I/(πr²) (Cycles' soft-falloff point light)."""
    e1, e2, a = frame(x)
    rho = np.sqrt((np.arange(n_grid) + 0.5) / n_grid) * r           # equal-area rings
    phi = (np.arange(n_grid) + 0.5) / n_grid * 2.0 * np.pi
    rr, pp = np.meshgrid(rho, phi, indexing="ij")
    y = (rr * np.cos(pp))[..., None] * e1 + (rr * np.sin(pp))[..., None] * e2
    y = y.reshape(-1, 3)
    dA = np.pi * r * r / y.shape[0]
    v = y - x
    t2 = np.einsum("ij,ij->i", v, v)
    t = np.sqrt(t2)
    cos_s = np.maximum(-(v @ a) / t, 0.0)
    cos_x = np.maximum(v @ n / t, 0.0)
    return float((cos_s * cos_x / t2).sum() * dA / (np.pi * r * r))


CASES = [  # (distance, angle of the normal from the direction to the light's centre)
    (3.0, 0.0), (1.0, 0.5), (0.6, 1.3), (0.6, np.pi / 2), (0.55, 1.9), (0.3, 1.0), (0.2, 2.2)]


@pytest.mark.parametrize("soft", [False, True])
def test_local_light_irradiance_matches_sphere_and_disk_quadrature(soft):
    """Cycles' sphere (soft falloff off) and facing disk (on), r = 0.5 m, from 0.2 to 3 m — inside
    the sphere, across its horizon and far away."""
    r = 0.5
    for d, theta in CASES:
        x = np.array([0.0, 0.0, d])
        n = np.array([np.sin(theta), 0.0, -np.cos(theta)])      # θ from the direction to the centre
        falloff, cap = local_light_irradiance(d * d, np.cos(theta), r, soft)
        got = float(falloff * cap)
        ref = disk_quadrature(x, n, r) if soft else sphere_quadrature(x, n, r)
        assert abs(got - ref) < 3e-3 * max(ref, 0.05 / d ** 2), (soft, d, theta, got, ref)


def test_radius_zero_is_the_point_light():
    d2, c = np.array([0.04, 1.0, 9.0]), np.array([1.0, 0.3, -0.1])
    for soft in (False, True):
        falloff, cap = local_light_irradiance(d2, c, 0.0, soft)
        assert np.allclose(falloff * cap, np.maximum(c, 0.0) / d2, rtol=1e-12)
        small = np.prod(local_light_irradiance(d2, c, 1e-5, soft), axis=0)
        assert np.allclose(small, np.maximum(c, 0.0) / d2, rtol=1e-6, atol=1e-9)


def floor_face(height, res):
    """The texels of a 90° RSM face looking straight down from (0, 0, height) at the plane z = 0:
    their points, normals (+Z) and the face's parameters."""
    t = ((np.arange(res) + 0.5) / res * 2.0 - 1.0) * height
    xx, yy = np.meshgrid(t, t, indexing="ij")
    pos = np.stack([xx.ravel(), yy.ravel(), np.zeros(res * res)], -1)
    return pos, np.tile([0.0, 0.0, 1.0], (res * res, 1)), np.array([0.0, 0.0, height])


@pytest.mark.parametrize("soft", [False, True])
@pytest.mark.parametrize("height", [0.3, 0.7, 2.0])
def test_texel_flux_sums_to_the_floors_irradiance(soft, height):
    """The RSM face's texel fluxes of a light of radius 0.5 m over a floor add up to ∫E dA over
    the floor the face sees (E from the sphere / disk quadrature-tested closed form, integrated
    on a fine grid of the floor) — the texel area Δω·d²/cos θ and the horizon together; the sphere
    at 0.3 m cuts the floor."""
    r, res = 0.5, 96
    pos, nor, eye = floor_face(height, res)
    flux, _ = local_light_texel_flux(pos, eye, (0, 0, -1), np.pi / 2, res, np.ones(3), normals=nor,
                                     radius=r, soft=soft)
    fine = 1200
    fpos, _, _ = floor_face(height, fine)
    v = eye - fpos
    d2 = np.einsum("ij,ij->i", v, v)
    e = np.prod(local_light_irradiance(d2, v[:, 2] / np.sqrt(d2), r, soft), axis=0)
    ref = e.sum() * (2.0 * height / fine) ** 2
    assert abs(flux[:, 0].sum() / ref - 1.0) < 0.01, (flux[:, 0].sum(), ref)


def test_texel_flux_at_radius_zero_is_today():
    pos, nor, eye = floor_face(1.0, 16)
    omega, _ = perspective_texel_solid_angle(pos, eye, (0, 0, -1), np.pi / 2, 16)
    for kw in ({}, {"normals": nor, "radius": 0.0}, {"normals": nor, "radius": 0.0, "soft": True}):
        flux, _ = local_light_texel_flux(pos, eye, (0, 0, -1), np.pi / 2, 16, np.ones(3), **kw)
        assert np.array_equal(flux[:, 0], omega)
    near, _ = local_light_texel_flux(pos, eye, (0, 0, -1), np.pi / 2, 16, np.ones(3), normals=nor, radius=1e-6)
    assert np.allclose(near[:, 0], omega, rtol=1e-9)


def test_spot_cap_mask_matches_a_fine_quadrature():
    """A spot's cone mask averaged over its light's cap (core.lights.spot_cap_mask: 32 arcs about
    the axis, exact early-outs) against a 400 × 800 midpoint rule over the cap of
    ∫ m(−ω) max(n·ω, 0) dω / ∫ max(n·ω, 0) dω, for caps inside, outside and across the cone's edge
    (a 17° cap straddling the 2.6° blend)."""
    from vsgl_addon.core.lights import cone_mask, spot_cap_mask, spot_cone
    cos_half, width = spot_cone(np.radians(75.0), 0.15)
    axis = np.array([0.0, 0.0, -1.0])
    n = 400
    for beta in np.radians([0.0, 20.0, 33.0, 37.5, 42.0, 60.0]):
        for sigma in (0.0, 0.05, 0.3):
            l = -np.array([np.sin(beta), 0.0, -np.cos(beta)])      # receiver → light, the light above
            nrm = normalize_(np.array([0.3, 0.1, -1.0]) * -1)
            got = float(spot_cap_mask(l[None], nrm[None], np.sin(sigma) ** 2, axis, cos_half, width)[0])
            if sigma == 0.0:
                ref = float(cone_mask(np.dot(-l, axis), cos_half, width))
            else:
                e1, e2, a = frame(l)
                u = 1.0 - (np.arange(n) + 0.5) / n * (1.0 - np.cos(sigma))
                phi = (np.arange(2 * n) + 0.5) / (2 * n) * 2.0 * np.pi
                uu, pp = np.meshgrid(u, phi, indexing="ij")
                s = np.sqrt(1.0 - uu * uu)
                w = (s * np.cos(pp))[..., None] * e1 + (s * np.sin(pp))[..., None] * e2 + uu[..., None] * a
                wt = np.maximum(w @ nrm, 0.0)
                ref = float((cone_mask(-(w @ axis), cos_half, width) * wt).sum() / wt.sum())
            assert abs(got - ref) < 0.005, (np.degrees(beta), sigma, got, ref)


def normalize_(v):
    return v / np.linalg.norm(v)
