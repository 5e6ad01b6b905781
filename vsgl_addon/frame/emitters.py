"""Area emitters as VSGL light sources: area lights and emissive surfaces, cut into pieces.

An area emitter radiates ``L·g(θ)`` W/(m²·sr) from one side of its area A (Cycles' area light,
viewport-and-lights.md §3.1); far away it is a point of intensity ``I(θ) = L·A·cos θ·g(θ)``, and
its RSM is a hemicube at its centre (projection.emitter_faces, core.lights.area_texel_flux).
Close to a large emitter that point is wrong: each texel's flux is integrated over the emitter's
rectangle instead (core.lights.near_field_flux, exact at any distance for a Lambertian emitter).
A narrow spread has no such form, so such an emitter is cut into k×k stratified pieces of area
A/k², each its own hemicube at N/k texels a side (as many texels in all), its faces sharing the
light's VSGL count with the others' by image area (views.light_faces); k follows from where its far-field RSM lands its flux
(core.lights.near_field_splits).

A point or spot light whose centre sits within 1.5 r behind geometry (core.lights.cut_distance;
inside a fixture: the spots 1 cm inside washitsu's bars, the point in its paper lantern) is cut
into six lights along its axes (:func:`cut_light`), offset continuously from 0 as the geometry comes near, each with its own
views and a sixth of its power and VSGL count — Cycles lights the room from the part of its sphere
outside; seen from its centre alone the fixture hides it all.

Emissive surfaces (any material whose tree emits, scene/nodes/closures.py) are grouped into
patches: the emitting triangles of one object whose face normals share a dominant axis (±X, ±Y,
±Z). A patch radiates as a flat emitter of its vector area ``m = Σ Aᵢ nᵢ`` (exact in every
direction all its triangles face). Its radiance, area and pieces are measured by rasterizing the
patch alone orthographically along m with the emission target (textured emission included): each
texel is a piece of the patch's projected area. Cycles' mesh emission is two-sided, so an open
patch emits from its back too (measured from behind: a Backfacing-masked emission is one-sided);
a closed mesh's inner side lights only its own inside and is left out. Patches below :data:`WEAK_EMITTER` of the sources' total power are skipped, and at most
:data:`MAX_PATCHES` (the strongest) are kept, with a message.
"""
from __future__ import annotations

import dataclasses

import numpy as np

from ..core import lights as core_lights
from ..core.numerics import normalize
from ..reuse import Reuse, value_key
from ..scene.export import bounding_points
from .drawlist import raster_face, subset_geometry
from .lights import LUMINANCE, face_flux, far_field_piece, kind_of
from .projection import look_at, orthographic, translate
from .views import light_faces


#: an emissive patch carrying less than this share of all the sources' power is skipped
WEAK_EMITTER = 0.01
#: emissive patches kept at most (the strongest); patches measured at most (the largest)
MAX_PATCHES = 16
MAX_MEASURED = 64
#: texels a side of the near-field probe and of a patch's emission measurement
PROBE_RESOLUTION = 32
MEASURE_RESOLUTION = 64


def prepare(snapshot, raster, geometry, origin, fit=True, pieces_per_side=None):
    """The snapshot with its area lights cut into pieces and its emissive patches added as area
    emitters; ``(snapshot, messages)``. ``raster`` is gpu.raster.rasterize, ``geometry`` the
    frame's (drawlist.geometry); ``pieces_per_side`` overrides the near-field rule."""
    messages = []
    # measurements are kept between the frames of a scene cache while the scene (by content,
    # reuse.scene_stamp) and the light are unchanged: a camera-only animation measures once
    measured = Reuse(None if snapshot.cache is None else snapshot.cache.emitters, geometry["stamp"])
    patches, unmeasured = measured.get("patches") or measured.put("patches", emissive_patches(snapshot, raster,
                                                                                               geometry, origin))
    if unmeasured:
        messages.append(f"VSGL measured the {MAX_MEASURED} largest emissive patches only; {unmeasured} smaller "
                        "ones cast no indirect light")
    lights = [light for light in snapshot.lights if not light.get("world")]
    world = [light for light in snapshot.lights if light.get("world")]
    world_power = sum(source_power(light, snapshot) for light in world)
    total = sum(source_power(light, snapshot) for light in lights) + world_power + sum(p["power"] for p in patches)
    if patches:
        strong = sorted((p for p in patches if p["power"] >= WEAK_EMITTER * total),
                        key=lambda p: -p["power"])
        kept = strong[:MAX_PATCHES]
        dropped = [p for p in patches if not any(p is q for q in kept)]
        if dropped:
            share = sum(p["power"] for p in dropped) / max(total, 1e-30)
            messages.append(f"VSGL skipped {len(dropped)} weak emissive patch(es) "
                            f"({100 * share:.2g} % of the emitted power; a patch below "
                            f"{100 * WEAK_EMITTER:g} % of it, or beyond the {MAX_PATCHES} strongest, "
                            "casts no indirect light)")
        lights += kept
    if world and world_power <= WEAK_EMITTER * total:
        messages.append(f"VSGL skipped the world's bounce ({100 * world_power / max(total, 1e-30):.2g} % "
                        f"of all the sources' power, below {100 * WEAK_EMITTER:g} %)")
    elif world:
        lights += world
    out = []
    for light in lights:
        if light["type"] in ("POINT", "SPOT") and light.get("radius", 0.0) > 0.0:
            key = value_key("nearest geometry", light["position"], light["radius"])
            reach = core_lights.CUT_REACH * light["radius"]
            nearest = measured.get(key)
            if nearest is None:
                nearest = measured.put(key, nearest_geometry(snapshot, light["position"], reach))
            out += cut_light(light, core_lights.cut_spread(nearest, light["radius"]))
            continue
        if light["type"] == "AREA":
            light = dict(light)
            key = value_key("pieces per side", light, fit)
            k = pieces_per_side or measured.get(key) or measured.put(key, near_field_k(light, snapshot, raster,
                                                                                       geometry, origin, fit))
            light["pieces"] = kind_of(light).pieces(light, k)
        out.append(light)
    measured.commit()
    return dataclasses.replace(snapshot, lights=out), messages


def nearest_geometry(snapshot, centre, reach):
    """How near the scene's geometry comes to hiding a light at ``centre`` (the least
    core.lights.cut_distance over its triangles), or ``inf`` beyond ``reach``: only instances whose
    world box comes within reach, and of those only the triangles whose own box does, are measured."""
    centre = np.asarray(centre, np.float64)
    best = np.inf
    for i, inst in enumerate(snapshot.instances):
        box = bounding_points(snapshot.meshes[inst.mesh], inst.matrix)
        if np.linalg.norm(np.maximum(np.maximum(box.min(0) - centre, centre - box.max(0)), 0.0)) > reach:
            continue
        tri = snapshot.instance_triangles(i)
        gap = np.maximum(np.maximum(tri.min(1) - centre, centre - tri.max(1)), 0.0)
        near = np.einsum("ij,ij->i", gap, gap) <= reach * reach
        if near.any():
            best = min(best, float(core_lights.cut_distance(centre, tri[near]).min()))
    return best if best <= reach else np.inf


def cut_light(light, spread):
    """A point or spot light as the lights it is cut into (core.lights.cut_offsets along its local
    axes: right, up, its axis), each of 1/n of its intensity and of its VSGL count, or the light
    itself where nothing is near (``spread`` 0: it costs nothing extra). Cycles lights a room from
    the part of a light's sphere outside a fixture its centre sits in; the pieces, each seen from
    its own position, let the part outside light it."""
    if spread <= 0.0:
        return [light]
    axis = np.asarray(light["axis"], np.float64)
    up = np.asarray(light["up"], np.float64)
    offsets, radius = core_lights.cut_offsets(light["radius"], spread, [np.cross(up, axis), up, axis])
    n = len(offsets)
    return [dict(light, name=f"{light.get('name', 'light')} (piece {i + 1}/{n})",
                 position=np.asarray(light["position"], np.float64) + o, radius=radius,
                 intensity=np.asarray(light["intensity"], np.float64) / n,
                 budget_share=light.get("budget_share", 1.0) / n) for i, o in enumerate(offsets)]


def source_power(light, snapshot):
    """A light's emitted power (luminance, W) for the weak-emitter rule (its kind's ``power``)."""
    return kind_of(light).power(light, snapshot)


def probe(light, snapshot, raster, geometry, origin, fit=True):
    """(distances, flux weights) of the texels an emitter's far-field RSM at its centre lights,
    rasterized at :data:`PROBE_RESOLUTION` (the near-field rules' evidence)."""
    dist, weight = [np.zeros(0)], [np.zeros(0)]
    for face in light_faces(dict(light, pieces=[far_field_piece(light)]), snapshot, origin, PROBE_RESOLUTION, fit):
        img = raster_face(raster, geometry, face)
        pos = img["position"][:, :3].astype(np.float64)
        dist.append(np.linalg.norm(pos - face["eye"], axis=1))
        weight.append(face_flux(face, pos)[0] @ LUMINANCE * img["covered"])
    return np.concatenate(dist), np.concatenate(weight)


def near_field_k(light, snapshot, raster, geometry, origin, fit=True):
    """Pieces per side of one emitter (core.lights.near_field_splits): 1 for a Lambertian
    emitter, else from where its far-field RSM lands its flux (:func:`probe`)."""
    size = float(max(light["size"]))
    if size <= 0.0 or not snapshot.instances or core_lights.spread_normalization(light.get("spread", np.pi)) is None:
        return 1
    return core_lights.near_field_splits(size, light.get("spread", np.pi),
                                         *probe(light, snapshot, raster, geometry, origin, fit))


# ---- emissive patches ------------------------------------------------------------------------

def _closed(tri):
    """Whether triangles (T, 3, 3) form a closed surface: every edge (vertex positions rounded to
    1e-6 of the extent) shared by exactly two of them."""
    if len(tri) < 4:
        return False
    scale = max(float(np.ptp(tri.reshape(-1, 3), axis=0).max()), 1e-12) * 1e-6
    _, vid = np.unique(np.round(tri.reshape(-1, 3) / scale).astype(np.int64), axis=0, return_inverse=True)
    vid = vid.reshape(-1, 3)
    edges = np.sort(np.concatenate([vid[:, [0, 1]], vid[:, [1, 2]], vid[:, [2, 0]]]), axis=1)
    _, counts = np.unique(edges, axis=0, return_counts=True)
    return bool(np.all(counts == 2))


def closed_mesh(mesh):
    """:func:`_closed` of a mesh in its own space, once per mesh (a transform keeps it closed)."""
    return mesh.derive("closed", lambda: _closed(mesh.co[mesh.tris].astype(np.float64)))


def patch_groups(snapshot):
    """(instance, dominant-axis bin, its mesh's triangle indices, area) of the emitting
    triangles, grouped."""
    emits = np.array([bool(getattr(m, "emits", False)) for m in snapshot.materials])
    if not emits.any():
        return []
    groups = []
    for o, inst in enumerate(snapshot.instances):
        mesh = snapshot.meshes[inst.mesh]
        ranges = [(a, b) for slot, a, b in mesh.slots if emits[inst.material_row(slot)]]
        if not ranges:
            continue
        tris = np.concatenate([np.arange(a, b) for a, b in ranges])
        tri = snapshot.instance_triangles(o, tris)
        n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
        big = np.abs(n).argmax(1)
        sign = np.take_along_axis(n, big[:, None], 1)[:, 0] < 0
        axis_bin = big * 2 + sign
        area = 0.5 * np.linalg.norm(n, axis=1)
        for b in np.unique(axis_bin):
            sel = axis_bin == b
            groups.append((o, int(b), tris[sel], float(area[sel].sum())))
    return groups


def emissive_patches(snapshot, raster, geometry, origin):
    """Every emissive patch as an area-emitter light dict (type AREA, shape PATCH) with its
    measured power — a two-sided patch gives two (front and back) — and how many patches were
    left unmeasured (beyond the :data:`MAX_MEASURED` largest)."""
    groups = patch_groups(snapshot)
    if not groups:
        return [], 0
    closed = {o: closed_mesh(snapshot.meshes[snapshot.instances[o].mesh]) for o in {g[0] for g in groups}}
    out = []
    # the largest first, at most MAX_MEASURED
    for gi in np.argsort([g[3] for g in groups])[::-1][:MAX_MEASURED]:
        o, b, tris, _ = groups[gi]
        name = snapshot.instances[o].name
        for side in (1.0,) if closed[o] else (1.0, -1.0):
            patch = measure_patch(snapshot, raster, geometry, origin, o, tris, side)
            if patch is not None:
                patch["name"] = f"{name} (emission {'XYZ'[b // 2]}{'-+'[1 - b % 2]}{' back' if side < 0 else ''})"
                out.append(patch)
    return out, max(len(groups) - MAX_MEASURED, 0)


def measure_patch(snapshot, raster, geometry, origin, instance, tris, side=1.0):
    """Rasterize the triangles ``tris`` of one instance alone, orthographically along their vector area (``side``
    −1: from behind, the back's own emission), with the emission target: the patch's plane frame,
    its texels (plane coordinates, L × texel area), its eye just in front of its highest texel, or
    None if it emits nothing."""
    tri = snapshot.instance_triangles(instance, tris)
    m = 0.5 * side * np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]).sum(0)
    if not np.linalg.norm(m) > 0:
        return None
    axis = m / np.linalg.norm(m)
    right = normalize(np.cross(axis, [0.0, 0.0, 1.0] if abs(axis[2]) < 0.9 else [1.0, 0.0, 0.0]))
    up = np.cross(axis, right)
    pts = tri.reshape(-1, 3)
    centre = 0.5 * (pts.min(0) + pts.max(0))
    rel = pts - centre
    half = max(float(np.max(np.abs(np.stack([rel @ right, rel @ up], 1)))), 1e-6) * 1.001
    depth = max(float(np.max(np.abs(rel @ axis))), 1e-6)
    eye = centre + axis * (depth + half)
    view_proj = orthographic(half, 1e-3 * half, 2.0 * (depth + half) + half) @ look_at(eye, -axis, up)
    img = raster(subset_geometry(geometry, snapshot, instance, tris), view_proj @ translate(origin),
                 MEASURE_RESOLUTION, MEASURE_RESOLUTION, eye - origin, -axis, True, read=True, material=True)
    ok = img["covered"]
    if not ok.any():
        return None
    texel_area = (2.0 * half / MEASURE_RESOLUTION) ** 2
    emitted = img["emission"][ok, :3].astype(np.float64) * texel_area
    if not np.any(emitted > 0):
        return None
    p = img["position"][ok, :3].astype(np.float64) + origin
    rel = p - centre
    uv = np.stack([rel @ right, rel @ up], 1)
    lift = float(np.max(rel @ axis)) + 1e-4 * half
    la = emitted.sum(0)
    n_ok = int(ok.sum())
    area = n_ok * texel_area
    c_uv = uv.mean(0)
    size = np.ptp(uv, axis=0)
    return {"type": "AREA", "shape": "PATCH", "position": centre + c_uv[0] * right + c_uv[1] * up + lift * axis,
            "axis": axis, "up": up, "right": right, "size": (float(size[0]), float(size[1])), "area": area,
            "radiance": la / area, "spread": np.pi, "components": (1.0, 1.0), "plane_origin": centre,
            "texels": (uv, emitted, lift, texel_area), "power": float(LUMINANCE @ la) * np.pi}
