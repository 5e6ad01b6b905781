"""Projection matrices and the view frusta of area emitters (OpenGL conventions: view −Z, clip w)."""
from __future__ import annotations

import numpy as np

from ..core.numerics import normalize


def translate(origin):
    t = np.eye(4)
    t[:3, 3] = origin
    return t


def look_at(eye, axis, up):
    """World → view matrix of a camera at ``eye`` looking along ``axis`` (OpenGL: view −Z)."""
    f = normalize(np.asarray(axis, float))
    up = np.asarray(up, float)
    if abs(float(np.dot(f, up))) > 0.999:
        up = np.array([0.0, 1.0, 0.0]) if abs(f[1]) < 0.9 else np.array([1.0, 0.0, 0.0])
    s = normalize(np.cross(f, up))
    u = np.cross(s, f)
    m = np.eye(4)
    m[0, :3], m[1, :3], m[2, :3] = s, u, -f
    m[:3, 3] = -m[:3, :3] @ np.asarray(eye, float)
    return m


def perspective(fov, near, far):
    """OpenGL perspective projection, square aspect, full angle ``fov``."""
    f = 1.0 / np.tan(0.5 * fov)
    p = np.zeros((4, 4))
    p[0, 0] = p[1, 1] = f
    p[2, 2] = (far + near) / (near - far)
    p[2, 3] = 2.0 * far * near / (near - far)
    p[3, 2] = -1.0
    return p


def orthographic(half, near, far):
    p = np.eye(4)
    p[0, 0] = p[1, 1] = 1.0 / half
    p[2, 2] = -2.0 / (far - near)
    p[2, 3] = -(far + near) / (far - near)
    return p


def emitter_frame(light):
    """(right, up): the unit X and Y axes of an area emitter's plane, up = normal × right."""
    right = np.asarray(light["right"], float)
    return right, np.cross(np.asarray(light["axis"], float), right)


def emitter_faces(light, eye, corners):
    """The faces of one area-emitter piece at ``eye``: what it lights is the hemisphere along its
    normal (one-sided, −Z of a Blender area light), or the cone of a narrower spread.

    Spread ≤ 90°: one face of full angle = the spread. Otherwise a hemicube: the 90° face along the
    normal and the four side faces, each looking sideways with the normal as its image's up, so
    that only its upper half (NDC y ≥ 0, ``front_half``) is in front of the emitter — the side
    faces' windows are fitted to that half (views.fit_window). Every direction of the
    hemisphere falls in exactly one face."""
    axis = np.asarray(light["axis"], float)
    right, up = emitter_frame(light)
    far = max(float(np.max(np.linalg.norm(corners - eye, axis=1))) * 1.01, 1e-6)
    near = far * 1e-4
    face = {"ortho": False, "radius": None, "near": near, "eye": eye}
    spread = float(light.get("spread", np.pi))
    if spread <= 0.5 * np.pi:
        fov = max(spread, np.radians(1.0))
        return [dict(face, view_proj=perspective(fov, near, far) @ look_at(eye, axis, up), fov=fov, axis=axis)]
    out = [dict(face, view_proj=perspective(0.5 * np.pi, near, far) @ look_at(eye, axis, up), fov=0.5 * np.pi,
                axis=axis)]
    for side in (right, -right, up, -up):
        out.append(dict(face, view_proj=perspective(0.5 * np.pi, near, far) @ look_at(eye, side, axis),
                        fov=0.5 * np.pi, axis=side, front_half=True))
    return out
