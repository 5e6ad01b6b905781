"""Direct light at camera receivers: point, spot, sun and area lights, shadowed by the RSM depths,
plus the world as ambient light and background — the VSGL direct path (viewport and F12 option).

Lights are cut into **samples** (:class:`Samples`), each a point-like or directional emitter:

* point / spot (kind 0): radiant intensity ``I`` (W/sr, core.lights units), the spot's cone mask
  :func:`core.lights.spot_cone_falloff` (averaged over the light's cap,
  :func:`core.lights.spot_cap_mask`), and Cycles' shape (radius r: a sphere, or with soft falloff
  a disk facing the receiver); irradiance on a receiver at distance d whose normal makes θ with
  the direction to the centre: ``E = I·mask·falloff·cap`` (:func:`core.lights.local_light_irradiance`:
  ``I·mask·cos θ/d²`` for r = 0; the light partly below the horizon still lights it);
* sun (kind 1): irradiance ``E`` (W/m²) along ``axis``;
* area element (kind 2): a patch of area dA of an area light or emissive surface with radiance L,
  ``E = L·dA·cos θ_e·g(θ_e)/d²`` (θ_e from its normal, g Cycles' spread profile,
  core.lights.spread_profile); d² is floored at dA so a receiver touching the emitter stays finite.

A receiver of the camera G-buffer answers with the same Principled factors as the indirect term
(gpu/raster.py, core/principled.receiver_weights), at the light's own direction l — the indirect
term's rough shortcut (gpu/shaders/shade.glsl ``lobe_weight``) taken exactly::

    L_d = ρ_d/π · E_n
    L_g = [s·f_ggx(n, v, l; α)·R(h·v) + c·f_ggx(n, v, l; α_c)] · E_n

with E_n the irradiance on the receiver — ``(n·l)⁺·E`` for the sun and the area elements, the
cap's for a point or spot light (the BRDF taken at its centre's direction).

ρ_d the diffuse factor, s the base lobe's factor and R its Fresnel relative to the lobe average
(core/principled.fresnel_ratio), c the coat's factor, f_ggx the F = 1 GGX BRDF (core/brdf).

Shadows (:func:`shadow`) look the receiver up in the depth of the light's RSM faces (each face's
distance to its eye, or depth along a sun's axis), 3×3 percentage-closer filtered, after a normal
offset of 1.5 texels and with a depth bias of 1.5 texels (texel sizes at the receiver's distance).

The world (:func:`world_sh`, :func:`ambient`) lights receivers unshadowed, as EEVEE's world
light without ray tracing: diffuse ``ρ_d·E_sh(n)/π`` with E_sh the order-2 spherical-harmonic
irradiance (Ramamoorthi & Hanrahan 2001, Eq. 8–13), glossy ``(s·E_ss(α, μ) + c·E_ss(α_c, μ))·L_r``
with E_ss the GGX directional albedo (core/principled.ggx_albedo) and L_r the world in the
reflected direction, blended towards ``E_sh(r)/π`` as the lobe widens (:func:`reflected_world`).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import lights as core_lights
from .brdf import specular_brdf
from .numerics import dot, normalize
from .principled import fresnel_ratio, ggx_albedo

POINT, SUN, ELEMENT = 0, 1, 2
#: normal offset and depth bias of the shadow lookup, in texels at the receiver
SHADOW_OFFSET = 1.5
SHADOW_BIAS = 1.5
#: a shadow texel that saw nothing (no geometry along its ray)
EMPTY = 1e30


@dataclass
class Samples:
    """The lights' point samples, frame-local (module docstring): ``kind`` (n,), ``position``
    (n, 3), ``axis`` (n, 3: spot axis, sun direction into the scene, emitter normal), ``power``
    (n, 3: I, E or L·dA), ``cone`` (n, 2: a spot's (cos(size/2), (1 − cos(size/2))·blend), an
    element's spread (tan(s/2), k) or (0, 0) for none), ``area`` (n,) dA of an element,
    ``components`` (n, 2: diffuse, glossy factors), ``faces`` (n, 2: first, count of its shadow
    faces; count 0: unshadowed), ``shape`` (n, 2: a point or spot light's radius and soft-falloff
    flag)."""
    kind: np.ndarray
    position: np.ndarray
    axis: np.ndarray
    power: np.ndarray
    cone: np.ndarray
    area: np.ndarray
    components: np.ndarray
    faces: np.ndarray
    shape: np.ndarray

    def __len__(self):
        return int(self.kind.shape[0])

    @staticmethod
    def of(rows):
        """Samples from a list of dicts with the field names (missing fields: zeros)."""
        n = len(rows)

        def col(name, width, dtype=np.float64):
            out = np.zeros((n, width) if width else (n,), dtype)
            for i, r in enumerate(rows):
                if name in r:
                    out[i] = r[name]
            return out
        return Samples(col("kind", 0, np.int32), col("position", 3), col("axis", 3), col("power", 3),
                       col("cone", 2), col("area", 0), col("components", 2), col("faces", 2, np.int32),
                       col("shape", 2))


@dataclass
class ShadowFaces:
    """The shadow maps: per face ``view_proj`` (n, 4, 4, frame-local), ``eye`` (n, 3), ``ortho``
    (n,) bool, ``axis`` (n, 3: a sun's direction), ``texel`` (n,: texel side at unit distance, or
    in world units for ortho), ``front_half`` (n,) bool (an area emitter's side face: only NDC
    y ≥ 0 is in front of it), and ``depth`` — a list of (N, N) float32 arrays (rows bottom-up;
    the GLSL path holds the same tiles as textures, gpu/direct.py)."""
    view_proj: np.ndarray
    eye: np.ndarray
    ortho: np.ndarray
    axis: np.ndarray
    texel: np.ndarray
    front_half: np.ndarray
    depth: list

    def __len__(self):
        return int(self.view_proj.shape[0])


def irradiance(s: Samples, i, x, n):
    """(unit direction to the light (m, 3), irradiance E_n (m, 3) on the receivers) of sample ``i``
    at points ``x`` with normals ``n``."""
    kind = int(s.kind[i])
    if kind == SUN:
        l = np.broadcast_to(-normalize(s.axis[i]), x.shape)
        return l, s.power[i] * np.maximum(dot(n, l), 0.0)[:, None]
    d = s.position[i] - x
    r2 = np.einsum("ij,ij->i", d, d)
    l = d / np.sqrt(np.maximum(r2, 1e-300))[:, None]
    if kind == POINT:
        radius, soft = float(s.shape[i, 0]), bool(s.shape[i, 1] > 0.5)
        fall = np.ones_like(r2)
        if s.cone[i, 1] > 0.0:    # the cone mask over the light's cap (core.lights.spot_shape_mask)
            fall = core_lights.spot_shape_mask(l, n, r2, radius, soft, normalize(s.axis[i]), *s.cone[i])
        falloff, cap = core_lights.local_light_irradiance(np.maximum(r2, 1e-12), dot(n, l), radius, soft)
        return l, s.power[i] * (fall * falloff * cap)[:, None]
    cos_e = dot(-l, normalize(s.axis[i]))
    spread = np.pi if s.cone[i, 1] <= 0.0 else 2.0 * np.arctan(s.cone[i, 0])
    g = core_lights.spread_profile(cos_e, spread)
    e = np.maximum(cos_e, 0.0) * g * np.maximum(dot(n, l), 0.0) / np.maximum(r2, max(float(s.area[i]), 1e-12))
    return l, s.power[i] * e[:, None]


def response(g, l, e):
    """(diffuse, glossy) radiance (m, 3) of G-buffer receivers ``g`` (core.shading.GBuffer,
    frame-local) lit by irradiance ``e`` (on the receiver) from direction ``l`` (module docstring)."""
    n, v = g.normal, g.view
    front = (dot(n, v) > 0.0).astype(np.float64)
    diffuse = g.albedo * (front / np.pi)[:, None] * e
    h = normalize(v + l, fallback=(0.0, 0.0, 1.0))
    base = specular_brdf(n, v, l, g.alpha)
    if g.fresnel is not None:
        base = base * fresnel_ratio(g.fresnel, np.clip(dot(h, v), 0.0, 1.0))
    glossy = g.specular * base[:, None]
    if g.coat is not None:
        glossy = glossy + (g.coat * specular_brdf(n, v, l, g.coat_alpha))[:, None]
    return diffuse, glossy * e


def texel_size(faces: ShadowFaces, f, x):
    """World size of one shadow texel of face ``f`` at points ``x``."""
    if faces.ortho[f]:
        return np.full(x.shape[0], faces.texel[f])
    return faces.texel[f] * np.linalg.norm(x - faces.eye[f], axis=1)


def shadow(faces: ShadowFaces, first, count, x, n):
    """Fraction of the light that reaches points ``x`` (normals ``n``) through faces
    ``first … first+count−1`` of one light sample (1 where none holds the point)."""
    lit = np.ones(x.shape[0])
    todo = np.ones(x.shape[0], bool)
    for f in range(first, first + count):
        off = x + n * (SHADOW_OFFSET * texel_size(faces, f, x))[:, None]
        clip = off @ faces.view_proj[f, :3, :3].T + faces.view_proj[f, :3, 3]
        w = off @ faces.view_proj[f, 3, :3] + faces.view_proj[f, 3, 3]
        ndc = clip[:, :2] / np.where(w > 1e-30, w, 1.0)[:, None]
        inside = todo & (w > 1e-30) & np.all(np.abs(ndc) <= 1.0, axis=1)
        if faces.front_half[f]:
            inside &= ndc[:, 1] >= 0.0
        if not inside.any():
            continue
        depth = faces.depth[f]
        res = depth.shape[0]
        if faces.ortho[f]:
            z = off[inside] @ faces.axis[f]
        else:
            z = np.linalg.norm(off[inside] - faces.eye[f], axis=1)
        bias = SHADOW_BIAS * texel_size(faces, f, off[inside])
        t = (ndc[inside] * 0.5 + 0.5) * res
        cx, cy = np.floor(t[:, 0]).astype(int), np.floor(t[:, 1]).astype(int)
        acc = np.zeros(z.shape[0])
        for dy in (-1, 0, 1):
            for dx in (-1, 0, 1):
                stored = depth[np.clip(cy + dy, 0, res - 1), np.clip(cx + dx, 0, res - 1)]
                acc += z <= stored + bias
        lit[inside] = acc / 9.0
        todo &= ~inside
    return lit


def direct(g, s: Samples, faces: ShadowFaces | None = None):
    """(diffuse, glossy) direct radiance (m, 3) float64 of receivers ``g`` from every sample,
    shadowed through ``faces`` (None: unshadowed — the closed form the GLSL twin is tested
    against)."""
    m = len(g)
    diffuse, glossy = np.zeros((m, 3)), np.zeros((m, 3))
    ok = np.asarray(g.valid, bool)
    if not ok.any() or len(s) == 0:
        return diffuse, glossy
    sub = g.take(np.flatnonzero(ok))
    for i in range(len(s)):
        l, e = irradiance(s, i, sub.position, sub.normal)
        if faces is not None and s.faces[i, 1] > 0:
            e = e * shadow(faces, int(s.faces[i, 0]), int(s.faces[i, 1]), sub.position, sub.normal)[:, None]
        d, gl = response(sub, l, e)
        diffuse[ok] += d * s.components[i, 0]
        glossy[ok] += gl * s.components[i, 1]
    return diffuse, glossy


# ---- the world -------------------------------------------------------------------------------

def sh_basis(d):
    """The 9 real spherical harmonics Y_lm, l ≤ 2, at unit directions ``d`` (…, 3) → (…, 9)."""
    x, y, z = d[..., 0], d[..., 1], d[..., 2]
    return np.stack([np.full_like(x, 0.282095), 0.488603 * y, 0.488603 * z, 0.488603 * x,
                     1.092548 * x * y, 1.092548 * y * z, 0.315392 * (3.0 * z * z - 1.0),
                     1.092548 * x * z, 0.546274 * (x * x - y * y)], -1)


#: the clamped cosine's SH band factors Â_l = π, 2π/3, π/4 (Ramamoorthi & Hanrahan 2001, Eq. 8)
COSINE_BANDS = np.array([np.pi] + [2.0 * np.pi / 3.0] * 3 + [np.pi / 4.0] * 5)


def world_sh(radiance, directions, omega):
    """(9, 3) SH coefficients of the irradiance ``E(n) = Σ Â_l L_lm Y_lm(n)`` of an
    equirectangular radiance map (scene/world.directions gives ``directions`` and ``omega``):
    ``L_lm = Σ L(ω) Y_lm(ω) dω`` over its pixels, then the cosine bands."""
    y = sh_basis(directions.reshape(-1, 3))
    lm = (y * omega.reshape(-1, 1)).T @ radiance.reshape(-1, 3)
    return lm * COSINE_BANDS[:, None]


def sh_irradiance(coeff, n):
    """E(n) (m, 3) from :func:`world_sh` coefficients, floored at 0 (ringing)."""
    return np.maximum(sh_basis(n) @ coeff, 0.0)


def equirect_lookup(radiance, d):
    """Nearest pixel of an equirectangular map (rows from −Z up, scene/world.directions) in
    directions ``d`` (m, 3): u = ½ − atan2(y, x)/2π, v = ½ + asin(z)/π."""
    h, w = radiance.shape[:2]
    u = 0.5 - np.arctan2(d[:, 1], d[:, 0]) / (2.0 * np.pi)
    v = 0.5 + np.arcsin(np.clip(d[:, 2], -1.0, 1.0)) / np.pi
    i = np.clip((u * w).astype(int), 0, w - 1)
    j = np.clip((v * h).astype(int), 0, h - 1)
    return radiance[j, i]


def reflected_world(radiance, coeff, r, alpha):
    """The world seen along the reflected direction ``r`` by a lobe of GGX α: the map itself
    for a mirror, its irradiance/π for a wide lobe, blended by t = min(1, 2√α) (the lobe's
    angular width ≈ α rad spans the map's SH detail from α ≈ 0.25 on)."""
    t = np.minimum(1.0, 2.0 * np.sqrt(np.asarray(alpha)))[:, None]
    return (1.0 - t) * equirect_lookup(radiance, r) + t * sh_irradiance(coeff, r) / np.pi


def ambient(g, radiance, coeff):
    """(diffuse, glossy) world light (m, 3) at receivers ``g`` (module docstring), 0 where not valid."""
    m = len(g)
    diffuse, glossy = np.zeros((m, 3)), np.zeros((m, 3))
    ok = np.asarray(g.valid, bool)
    if radiance is None or not ok.any():
        return diffuse, glossy
    sub = g.take(np.flatnonzero(ok))
    n, v = sub.normal, sub.view
    mu = np.clip(dot(n, v), 0.0, 1.0)
    diffuse[ok] = sub.albedo * sh_irradiance(coeff, n) / np.pi
    r = normalize(2.0 * mu[:, None] * n - v)
    e_b = ggx_albedo(np.sqrt(sub.alpha), mu)[0]
    gl = sub.specular * e_b[:, None] * reflected_world(radiance, coeff, r, sub.alpha)
    if sub.coat is not None:
        e_c = ggx_albedo(np.sqrt(sub.coat_alpha), mu)[0]
        gl = gl + (sub.coat * e_c)[:, None] * reflected_world(radiance, coeff, r, sub.coat_alpha)
    glossy[ok] = gl * (mu > 0.0)[:, None]
    return diffuse, glossy


def view_directions(inv_view_proj, eye, forward, ortho, width, height):
    """Unit view-ray directions (w·h, 3) of the pixel centres (rows bottom-up) of a camera whose
    frame-local view-projection has inverse ``inv_view_proj`` (the background's lookup)."""
    if ortho:
        return np.broadcast_to(normalize(np.asarray(forward, float)), (width * height, 3)).copy()
    x = (np.arange(width) + 0.5) / width * 2.0 - 1.0
    y = (np.arange(height) + 0.5) / height * 2.0 - 1.0
    ndc = np.stack([np.tile(x, height), np.repeat(y, width), np.ones(width * height), np.ones(width * height)], -1)
    far = ndc @ np.asarray(inv_view_proj, float).T
    return normalize(far[:, :3] / far[:, 3:4] - np.asarray(eye, float))
