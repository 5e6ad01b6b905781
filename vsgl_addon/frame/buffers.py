"""Raster images as the stages' inputs: core arrays read back (:class:`vsgl.RSM`,
:class:`shading.GBuffer`: the NumPy backend's) or the textures under the names the GLSL kernels
bind (the GLSL backend's)."""
from __future__ import annotations

import numpy as np

from ..core import principled, shading, vsgl
from ..core.numerics import normalize
from .lights import face_flux


def material_inputs(img):
    """The raw Principled inputs of a raster read with ``material=True`` (else None)."""
    if "m0" not in img:
        return None
    return principled.Principled.unpacked(np.concatenate([img[f"m{i}"] for i in range(4)], 1))


def rsm_from_image(face, img):
    """Core :class:`vsgl.RSM` arrays of one rasterized face (the numpy backend's input)."""
    n = face["resolution"]
    ok = img["covered"]
    pos = img["position"][:, :3].astype(np.float64)
    nor = normalize(img["normal"][:, :3].astype(np.float64))
    flux, to_light = face_flux(face, pos, nor)
    return vsgl.RSM(pos, nor, img["albedo"][:, :3],
                    img["spec"][:, :3], img["spec"][:, 3], flux * ok[:, None], to_light, (n, n), ok,
                    material=material_inputs(img), components=face["light"].get("components", (1.0, 1.0)),
                    receivers=face.get("receivers", (1.0, 1.0)))


def gbuffer_from_image(snapshot, origin, img):
    """Core :class:`shading.GBuffer` of the camera raster; the view is recomputed in float64."""
    cam = snapshot.camera
    ok = img["covered"]
    pos = img["position"][:, :3].astype(np.float64)
    if cam["ortho"]:
        view = np.broadcast_to(-cam["forward"], pos.shape)
    else:
        view = normalize(cam["position"] - origin - pos)
    nrm = normalize(img["normal"][:, :3].astype(np.float64))
    spec = img["spec"]
    fresnel = np.concatenate([img["fresnel"], np.maximum(img["position"][:, 3:4], 1.0)], 1)
    return shading.GBuffer(pos, nrm, view, img["albedo"][:, :3], spec[:, :3], spec[:, 3], ok,
                           coat=img["albedo"][:, 3], coat_alpha=img["normal"][:, 3], material=material_inputs(img),
                           fresnel=fresnel)


def kernel_inputs(tex):
    """Raster targets under the names the GLSL kernels bind."""
    return {"pos": tex["position"], "nor": tex["normal"], "albedo": tex["albedo"], "spec": tex["spec"],
            "fres": tex["fresnel"]}
