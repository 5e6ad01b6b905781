"""Incident flux per RSM texel (VPL) for the light types the engine rasterizes an RSM for.

The RSM stores no flux; it is reconstructed analytically per texel (vsgl-math.md §2.2):
a perspective RSM face of full angle φ (square aspect) and N×N texels sees, through a texel at
direction cosine c to its axis, the solid angle ``Δω = (2 tan(φ/2)/N)²·c³`` (image plane → solid
angle Jacobian). The texel's incident flux is ``Φ_in = I(ω)·Δω`` — the surface normal and the
distance do not enter.

Blender's units (blender-5.md §7): point and spot lights of power P have radiant intensity
``I = P/(4π)`` W/sr times colour (the spot is *not* renormalised by its cone); a sun of strength S
gives irradiance S W/m². The spot's cone and blend are applied as EEVEE applies them:
``smoothstep((cos θ − cos(size/2)) / ((1 − cos(size/2))·blend))``.
"""
from __future__ import annotations

import numpy as np

from .numerics import asf, dot, normalize


def spot_cone_falloff(cos_to_axis, spot_size, spot_blend):
    """Blender's spot mask for the cosine to the spot axis (EEVEE ``light_spot_attenuation``)."""
    c = asf(cos_to_axis)
    cos_half = np.cos(0.5 * spot_size)
    width = max((1.0 - cos_half) * spot_blend, 1e-8)
    x = np.clip((c - cos_half) / width, 0.0, 1.0)
    return x * x * (3.0 - 2.0 * x)


def perspective_texel_solid_angle(positions, light_position, face_axis, fov, resolution, window=1.0):
    """``Δω = (2 tan(φ/2)·w/N)²·c³`` per texel, c = cosine between the texel's ray and the face axis.

    ``window`` (w ≤ 1) is the side of a square sub-window of the face's image plane, as a fraction
    of the full side, that the RSM was fitted to (off-centre is fine: the formula is the image-plane
    area of a texel at unit distance along the axis times the c³ Jacobian).
    Returns ``(solid_angle, cos_to_axis)``; texels behind the light get 0.
    """
    p = asf(positions)
    ray = normalize(p - np.asarray(light_position, dtype=np.float64))
    c = dot(ray, np.asarray(face_axis, dtype=np.float64))
    plane = 2.0 * np.tan(0.5 * fov) * window / resolution
    return np.where(c > 0, plane * plane * c ** 3, 0.0), c


def local_light_texel_flux(positions, light_position, face_axis, fov, resolution, intensity_rgb,
                           spot=None, window=1.0):
    """Incident flux (RGB) of the texels of one perspective RSM face of a point or spot light.

    ``intensity_rgb`` is in W/sr; ``spot = (spot_size, spot_blend)`` applies the cone mask;
    ``window`` as in :func:`perspective_texel_solid_angle`.
    Also returns the unit direction from each texel towards the light.
    """
    omega, c = perspective_texel_solid_angle(positions, light_position, face_axis, fov, resolution, window)
    if spot is not None:
        omega = omega * spot_cone_falloff(c, *spot)
    flux = omega[..., None] * np.asarray(intensity_rgb, dtype=np.float64)
    to_light = normalize(np.asarray(light_position, dtype=np.float64) - asf(positions))
    return flux, to_light


def sun_texel_flux(n_texels, texel_size, irradiance_rgb, sun_direction):
    """Orthographic RSM of a sun: every texel intercepts ``E·texel_size²`` of the beam.

    ``sun_direction`` points from the sun into the scene; ``to_light`` is its opposite.
    """
    flux = np.broadcast_to(np.asarray(irradiance_rgb, dtype=np.float64) * texel_size ** 2,
                           (n_texels, 3)).copy()
    d = normalize(np.asarray(sun_direction, dtype=np.float64))
    to_light = np.broadcast_to(-d, (n_texels, 3)).copy()
    return flux, to_light


def square_frustum_solid_angle(fov):
    """Solid angle of a square pyramid of full angle φ: ``4 asin(sin²(φ/2))`` (hard case 20)."""
    return 4.0 * np.arcsin(np.sin(0.5 * fov) ** 2)
