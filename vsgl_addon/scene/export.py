"""Evaluated depsgraph → :class:`SceneSnapshot` of plain numpy arrays.

With scene/cache.py the only modules that read ``bpy`` data for a frame. Meshes are taken after
modifiers (``depsgraph.object_instances``), triangulated with ``loop_triangles`` and kept in
object space, once per mesh however many objects instance it (scene/cache.py); normals come
through ``vertex_normals`` or ``corner_normals`` exactly as Blender shades them.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .cache import SceneCache
from .materials import material_warnings
from .objects import OBJECT_TEXELS
from .lights import export_lights
from .world import export_world


@dataclass
class SceneSnapshot:
    #: the frame's meshes (key → scene/cache.MeshData, object space) and the objects drawing them
    #: (scene/cache.Instance, in object-table order): instances stay instances
    meshes: dict
    instances: list
    #: the frame's compiled materials (scene/nodes CompiledMaterial), row 0 = faces without one
    materials: list
    lights: list
    camera: dict | None
    width: int
    height: int
    warnings: list = field(default_factory=list)
    #: image key → (h, w, 4) float32 scene-linear associated-alpha pixels, rows bottom-to-top
    images: dict = field(default_factory=dict)
    #: the scene cache it was read through (its light views are reused between frames), or None
    cache: object = None
    #: image key → a hash of its pixels (the light views' reuse, reuse.py)
    image_digests: dict = field(default_factory=dict)
    #: the world's radiance map (scene/world.export_world; read-only, shared with the scene cache) where the
    #: VSGL direct path lights with it, else None, and the key naming it by content
    world: np.ndarray | None = None
    world_key: tuple | None = None
    _memo: dict = field(default_factory=dict, init=False, repr=False, compare=False)

    @property
    def n_triangles(self):
        return sum(self.meshes[i.mesh].n_triangles for i in self.instances)

    @property
    def objects(self):
        """The object table (instances, OBJECT_TEXELS, 4) float32 (scene/objects.object_row)."""
        if not self.instances:
            return np.zeros((0, OBJECT_TEXELS, 4), np.float32)
        return np.stack([i.row for i in self.instances])

    @property
    def object_names(self):
        return [i.name for i in self.instances]

    @property
    def ray_class(self):
        """Per-instance ray visibility bits (scene/objects.RAY_BITS), or None (all visible)."""
        rc = np.array([i.ray_class for i in self.instances], np.uint8)
        return rc if np.any(rc) else None

    def bounds(self):
        """(lo, hi) world bounds: exact over the vertices of meshes of at most
        :data:`EXACT_BOUNDS_VERTICES`, the transformed object-space box of larger ones (a fixed
        rule: a 10 M-triangle mesh is not transformed for its bounds)."""
        if "bounds" not in self._memo:
            pts = [bounding_points(self.meshes[i.mesh], i.matrix) for i in self.instances]
            if not pts:
                self._memo["bounds"] = (np.zeros(3), np.zeros(3))
            else:
                self._memo["bounds"] = (np.min([p.min(0) for p in pts], 0), np.max([p.max(0) for p in pts], 0))
        return self._memo["bounds"]

    def instance_triangles(self, i, tris=None):
        """World positions (T, 3, 3) float64 of instance ``i``'s triangles (or those ``tris``)."""
        inst = self.instances[i]
        mesh = self.meshes[inst.mesh]
        t = mesh.tris if tris is None else mesh.tris[tris]
        return transform(mesh.co[t].astype(np.float64), inst.matrix)

    def triangles(self):
        """Every triangle in world space (T, 3, 3) float64, instances expanded — for the oracles
        and small scenes only (a frame itself never expands instances)."""
        if "triangles" not in self._memo:
            parts = [self.instance_triangles(i) for i in range(len(self.instances))]
            self._memo["triangles"] = np.concatenate(parts) if parts else np.zeros((0, 3, 3))
        return self._memo["triangles"]

    @property
    def positions(self):
        """Per-corner world positions (T·3, 3) float64 (:meth:`triangles`)."""
        return self.triangles().reshape(-1, 3)

    def window_proxy(self):
        """Per-corner world positions (T·3, 3) of triangles that hold every triangle of the
        scene, for fitting the RSM windows (frame/views.fit_window): a mesh of at most
        :data:`WINDOW_EXACT_TRIANGLES` as it is, a larger one as its object-space box (12
        triangles) — all boxes when the exact ones would exceed :data:`WINDOW_BUDGET`."""
        if "window" not in self._memo:
            small = sum(self.meshes[i.mesh].n_triangles for i in self.instances
                        if self.meshes[i.mesh].n_triangles <= WINDOW_EXACT_TRIANGLES)
            parts = [np.zeros((0, 3, 3))]
            for i, inst in enumerate(self.instances):
                mesh = self.meshes[inst.mesh]
                if mesh.n_triangles <= WINDOW_EXACT_TRIANGLES and small <= WINDOW_BUDGET:
                    parts.append(self.instance_triangles(i))
                else:
                    parts.append(transform(box_corners(mesh.lo, mesh.hi)[BOX_TRIANGLES], inst.matrix))
            self._memo["window"] = np.concatenate(parts).reshape(-1, 3)
        return self._memo["window"]


#: meshes of at most this many vertices bound the scene exactly; larger ones by their box
EXACT_BOUNDS_VERTICES = 4096
#: meshes of at most this many triangles fit the RSM windows exactly (SceneSnapshot.window_proxy),
#: while the exact triangles of all such instances stay within the budget; others by their box
WINDOW_EXACT_TRIANGLES = 512
WINDOW_BUDGET = 65536
#: the 12 triangles of a box over :func:`box_corners`' order (corner index = 4x + 2y + z)
BOX_TRIANGLES = np.array([[0, 1, 3], [0, 3, 2], [4, 6, 7], [4, 7, 5], [0, 4, 5], [0, 5, 1],
                          [2, 3, 7], [2, 7, 6], [0, 2, 6], [0, 6, 4], [1, 5, 7], [1, 7, 3]])


def transform(points, matrix):
    """Points (..., 3) through a 4×4 affine matrix (float64)."""
    m = np.asarray(matrix, np.float64)
    return points @ m[:3, :3].T + m[:3, 3]


def box_corners(lo, hi):
    return np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])], np.float64)


def bounding_points(mesh, matrix):
    """World points whose bounds hold an instance: its vertices, or its box's corners (large meshes)."""
    if len(mesh.co) <= EXACT_BOUNDS_VERTICES:       # every cached vertex is a triangle's (read_mesh)
        return transform(mesh.derive("vertices64", lambda: mesh.co.astype(np.float64)), matrix)
    return transform(box_corners(mesh.lo, mesh.hi), matrix)


def export_scene(depsgraph, width, height, region=None, world_samples=0, cache=None,
                 world=False) -> SceneSnapshot:
    """Read geometry, materials, VSGL-casting lights and the camera of an evaluated depsgraph;
    with ``world_samples`` the world too, as that many suns (scene/world.py), and with ``world``
    its radiance map (the VSGL direct path's ambient light and background).

    ``cache`` (scene/cache.SceneCache) keeps meshes, materials and images between the frames
    that share it (an F12 job's): only what ``depsgraph.updates`` reports is read again. None: a
    private cache, everything read. ``width × height`` is the full frame (resolution percentage
    applied). ``region`` is ``(x, y, w, h)``, the render border in pixels of that frame (bottom-left
    origin), or None: the snapshot is then ``w × h`` and its projection covers only those pixels
    (:func:`camera_view`).
    """
    private = cache is None
    cache = SceneCache() if private else cache
    scene = depsgraph.scene_eval
    meshes, instances, compiled, uniq = cache.sync(depsgraph)
    warnings = material_warnings(uniq, compiled)
    images, digests = {}, {}
    for c in compiled:
        for ref in c.needs.images:
            if ref.key not in images:
                images[ref.key], digests[ref.key] = cache.image(ref)
    lights, light_warnings = export_lights(depsgraph)
    suns, world_warnings, radiance, world_key = export_world(scene, world_samples, cache, world)
    lights += suns
    warnings += light_warnings + world_warnings
    camera, camera_warning = camera_view(depsgraph, scene.camera, width, height, region)
    if camera_warning:
        warnings.append(camera_warning)
    if region is not None:
        width, height = region[2], region[3]
    return SceneSnapshot(meshes, instances, compiled, lights, camera, width, height, warnings, images,
                         None if private else cache, digests, radiance, world_key)


PANORAMIC_MESSAGE = ("Panoramic cameras cannot be rasterized: VSGL passes are black "
                     "(use a perspective or orthographic camera)")


def panoramic(cam_obj):
    """Whether the render camera is panoramic (no projection matrix a rasterizer can use)."""
    return cam_obj is not None and cam_obj.type == "CAMERA" and cam_obj.data.type == "PANO"


def camera_view(depsgraph, cam_obj, width, height, region=None):
    """``(camera dict or None, warning or None)`` of the render camera for a ``width × height``
    frame, cropped to ``region`` = ``(x, y, w, h)`` pixels when a render border is set.

    ``calc_matrix_camera`` applies sensor fit, lens/ortho scale, shift and pixel aspect for the
    full frame. A border must show the full frame's pixels, not a squeezed whole view, so the
    clip-space x/y are remapped to the border's NDC window: its pixel centres then sit exactly
    where the full frame's do, and only the border is rasterized and shaded.
    A panoramic camera has no projection matrix a rasterizer can use (calc_matrix_camera returns
    a plain perspective one): no camera, so the frame stays black instead of wrong.
    The camera is placed by :func:`camera_matrix` (its object's scale dropped).
    """
    if cam_obj is None:
        return None, None
    if panoramic(cam_obj):
        return None, PANORAMIC_MESSAGE
    render = depsgraph.scene_eval.render
    proj = np.array(cam_obj.calc_matrix_camera(depsgraph, x=width, y=height,
                                               scale_x=render.pixel_aspect_x,
                                               scale_y=render.pixel_aspect_y), dtype=np.float64)
    if region is not None:
        x, y, w, h = region
        crop = np.eye(4)     # ndc' = ndc·W/w + (W − 2x − w)/w maps pixels [x, x+w) onto [−1, 1]
        crop[0, 0], crop[0, 3] = width / w, (width - 2.0 * x - w) / w
        crop[1, 1], crop[1, 3] = height / h, (height - 2.0 * y - h) / h
        proj = crop @ proj
    world = camera_matrix(cam_obj.matrix_world)
    ortho = cam_obj.type == "CAMERA" and cam_obj.data.type == "ORTHO"
    return {"projection": proj, "world": world, "position": world[:3, 3].copy(),
            "ortho": ortho, "forward": -world[:3, 2]}, None


def camera_matrix(matrix_world):
    """A camera object's world matrix without its scale, each axis column normalized, as Cycles
    places the camera (blender/camera.cpp: ``transform_clear_scale``) and Blender's own views
    (``BKE_camera_multiview_model_matrix``: ``normalize_m4``): a scaled camera sees what the
    unscaled one does, its forward vector stays unit length and its clip distances in metres.
    A zero-length axis (scale 0) is left as it is rather than made NaN."""
    m = np.array(matrix_world, dtype=np.float64)
    length = np.linalg.norm(m[:3, :3], axis=0)
    m[:3, :3] /= np.where(length > 0, length, 1.0)
    return m
