"""Analytic test scenes without Blender: rectangles ray-cast into an RSM and a camera G-buffer.

Used by the core tests, the bench and the closing-note measurements, so that VSGL generation and
shading can be checked against the brute-force VPL sum on known geometry (e.g. a spot-lit
coloured diffuse wall beside a glossy floor).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .brdf import ggx_alpha
from .lights import local_light_texel_flux
from .numerics import normalize
from .shading import GBuffer
from .vsgl import RSM


@dataclass
class Quad:
    """A rectangle ``corner + s·edge_u + t·edge_v`` (s, t ∈ [0, 1]) with a one-sided material."""
    corner: tuple
    edge_u: tuple
    edge_v: tuple
    albedo: tuple = (0.8, 0.8, 0.8)
    specular: tuple = (0.0, 0.0, 0.0)
    roughness: float = 0.5

    @property
    def normal(self):
        n = np.cross(self.edge_u, self.edge_v)
        return n / np.linalg.norm(n)


def _look_frame(forward, up_hint=(0.0, 0.0, 1.0)):
    f = normalize(np.asarray(forward, float))
    up = np.asarray(up_hint, float)
    if abs(np.dot(f, up)) > 0.99:
        up = np.array([0.0, 1.0, 0.0])
    r = normalize(np.cross(f, up))
    u = np.cross(r, f)
    return r, u, f


def pinhole_rays(forward, fov, width, height):
    """Unit ray directions (H·W, 3), row-major from the top row, of a pinhole with vertical fov."""
    r, u, f = _look_frame(forward)
    th = np.tan(0.5 * fov)
    aspect = width / height
    xs = ((np.arange(width) + 0.5) / width * 2.0 - 1.0) * th * aspect
    ys = (1.0 - (np.arange(height) + 0.5) / height * 2.0) * th
    d = f + xs[None, :, None] * r + ys[:, None, None] * u
    return normalize(d.reshape(-1, 3))


def ray_cast(origin, rays, quads):
    """Nearest hit per ray: (hit mask, position, normal, quad index)."""
    o = np.asarray(origin, float)
    best_t = np.full(rays.shape[0], np.inf)
    idx = np.full(rays.shape[0], -1)
    for i, q in enumerate(quads):
        n = q.normal
        denom = rays @ n
        with np.errstate(divide="ignore", invalid="ignore"):
            t = ((np.asarray(q.corner) - o) @ n) / denom
        p = o + t[:, None] * rays
        rel = p - np.asarray(q.corner)
        eu, ev = np.asarray(q.edge_u, float), np.asarray(q.edge_v, float)
        s = rel @ eu / (eu @ eu)
        tt = rel @ ev / (ev @ ev)
        hit = (denom < 0) & (t > 1e-9) & (s >= 0) & (s <= 1) & (tt >= 0) & (tt <= 1) & (t < best_t)
        best_t = np.where(hit, t, best_t)
        idx = np.where(hit, i, idx)
    ok = idx >= 0
    pos = o + np.where(ok, best_t, 0.0)[:, None] * rays
    nrm = np.array([q.normal for q in quads])[np.maximum(idx, 0)]
    return ok, pos, nrm, idx


def quad_triangles(quads):
    """The quads as a triangle soup (2·Q, 3, 3) for :class:`raycast.Occluders` (both faces
    occlude, whatever side the quad's material faces)."""
    tris = []
    for q in quads:
        c, u, v = (np.asarray(a, float) for a in (q.corner, q.edge_u, q.edge_v))
        tris += [(c, c + u, c + u + v), (c, c + u + v, c + v)]
    return np.asarray(tris, float).reshape(-1, 3, 3)


def _materials(quads, idx, ok):
    alb = np.array([q.albedo for q in quads], float)[np.maximum(idx, 0)] * ok[:, None]
    spe = np.array([q.specular for q in quads], float)[np.maximum(idx, 0)] * ok[:, None]
    rough = np.array([q.roughness for q in quads], float)[np.maximum(idx, 0)]
    return alb, spe, ggx_alpha(rough)


def spot_rsm(quads, light_position, light_axis, fov, resolution, intensity_rgb, spot=None,
             ndf="ggx"):
    """Ray-cast an N×N RSM of a spot light with a square frustum of full angle ``fov``."""
    rays = pinhole_rays(light_axis, fov, resolution, resolution)
    ok, pos, nrm, idx = ray_cast(light_position, rays, quads)
    alb, spe, alpha = _materials(quads, idx, ok)
    flux, to_light = local_light_texel_flux(pos, light_position, normalize(np.asarray(light_axis, float)),
                                            fov, resolution, intensity_rgb, spot)
    flux = flux * ok[:, None]
    return RSM(pos, nrm, alb, spe, alpha, flux, to_light, (resolution, resolution), ok, ndf)


def camera_gbuffer(quads, camera_position, forward, fov, width, height):
    """Ray-cast the camera G-buffer (one sample at each pixel centre)."""
    rays = pinhole_rays(forward, fov, width, height)
    ok, pos, nrm, idx = ray_cast(camera_position, rays, quads)
    alb, spe, alpha = _materials(quads, idx, ok)
    return GBuffer(pos, nrm, -rays, alb, spe, alpha, ok)


def wall_and_floor(offset=(0.0, 0.0, 0.0), scale=1.0, floor_roughness=0.15):
    """A spot-lit coloured diffuse wall beside a glossy floor, plus the light and camera.

    Returns ``(quads, light, camera)`` with ``light = (position, axis, fov, intensity_rgb)`` and
    ``camera = (position, forward, fov)``; ``offset``/``scale`` move the whole configuration.
    """
    o = np.asarray(offset, float)
    s = float(scale)
    quads = [
        Quad(o + s * np.array([-2.0, -2.0, 0.0]), (4.0 * s, 0, 0), (0, 4.0 * s, 0),
             albedo=(0.3, 0.3, 0.3), specular=(0.9, 0.9, 0.9), roughness=floor_roughness),
        Quad(o + s * np.array([2.0, -2.0, 0.0]), (0, 0, 3.0 * s), (0, 4.0 * s, 0),
             albedo=(0.8, 0.15, 0.1), specular=(0.04, 0.04, 0.04), roughness=0.6),
    ]
    light = (o + s * np.array([-1.0, 0.0, 2.5]), normalize(np.array([1.0, 0.0, -0.45])),
             np.radians(70.0), np.array([40.0, 40.0, 40.0]) * s * s)
    camera = (o + s * np.array([-3.5, -1.2, 1.4]), normalize(np.array([1.0, 0.4, -0.35])),
              np.radians(55.0))
    return quads, light, camera
