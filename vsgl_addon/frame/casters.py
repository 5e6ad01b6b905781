"""What occludes the indirect light: the scene's triangles as the visibility maps' casters (per-mesh
proxies within a triangle budget, never expanding instances), as the ray-cast oracle's occluders,
and whether anything can occlude at all (core/visibility.py)."""
from __future__ import annotations

import numpy as np

from ..core import visibility as cvis
from ..core.numerics import normalize
from ..scene.objects import normal_matrices


def occluders(snapshot, origin, engine="auto"):
    """The snapshot's triangles about ``origin`` as :class:`core.raycast.Occluders`."""
    from ..core.raycast import Occluders
    return Occluders(np.asarray(snapshot.positions, np.float64).reshape(-1, 3, 3) - origin, engine)


def casters(snapshot, origin, cell):
    """What the visibility maps draw, per corner and frame-local (``pos``, ``nor`` float32): every
    triangle with its shading normals up to :data:`core.visibility.PROXY_TRIANGLES`; above, each
    instance's mesh as :func:`core.visibility.mesh_proxy` with a cell ``cell`` in world units,
    coarsened by steps of √2 until the whole proxy holds at most PROXY_TRIANGLES triangles (every
    map draws the casters six times: 32 maps of a million-triangle proxy took 4 s on llvmpipe).
    The proxy is made in object space, once per mesh and cell: the object cell is cell / the
    instance's largest axis scale, rounded down to a power of 2^¼ (a fixed rule, so instances of
    one mesh at like scales share one proxy)."""
    if snapshot.n_triangles <= cvis.PROXY_TRIANGLES:
        tri, nor = [np.zeros((0, 3, 3))], [np.zeros((0, 3, 3))]
        for i, inst in enumerate(snapshot.instances):
            mesh = snapshot.meshes[inst.mesh]
            tri.append(snapshot.instance_triangles(i) - origin)
            nor.append(normalize(mesh.nor[mesh.tris].astype(np.float64) @ normal_matrices(inst.matrix[:3, :3]).T))
        return {"pos": np.concatenate(tri).reshape(-1, 3).astype(np.float32),
                "nor": np.concatenate(nor).reshape(-1, 3).astype(np.float32)}
    levels = [int(np.floor(4.0 * np.log2(max(cell / max(_scale(i.matrix), 1e-30), 1e-30))))
              for i in snapshot.instances]
    # the first step from the meshes' areas: a surface of area A crosses ≈ 1.5·A/c² cells of side c
    # (a cube's mean projected area is 1.5 c², Cauchy) and keeps ≈ 2 triangles per cell, never more
    # than it has (measured on the pebble: 1.4–1.5 × 2A/c²); then coarser by √2 until it fits
    areas = [_area(snapshot.meshes[i.mesh]) for i in snapshot.instances]
    sizes = [snapshot.meshes[i.mesh].n_triangles for i in snapshot.instances]
    step = 0
    while step < 64 and sum(min(3.0 * a / 2.0 ** ((q + 2 * step) / 2.0), t)
                            for a, q, t in zip(areas, levels, sizes)) > cvis.PROXY_TRIANGLES:
        step += 1
    while True:
        proxies = [_proxy(snapshot.meshes[i.mesh], q + 2 * step) for i, q in zip(snapshot.instances, levels)]
        total = sum(len(p[1]) for p in proxies)
        if total <= cvis.PROXY_TRIANGLES or step >= 64:
            break
        step += max(1, int(np.ceil(np.log2(total / cvis.PROXY_TRIANGLES))))
    tri = [np.zeros((0, 3, 3))]
    for inst, (verts, faces) in zip(snapshot.instances, proxies):
        tri.append(verts[faces] @ inst.matrix[:3, :3].T + (inst.matrix[:3, 3] - origin))
    tri = np.concatenate(tri)
    nrm = normalize(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]))
    return {"pos": tri.reshape(-1, 3).astype(np.float32), "nor": np.repeat(nrm, 3, 0).astype(np.float32)}


def _scale(matrix):
    return float(np.max(np.linalg.norm(np.asarray(matrix)[:3, :3], axis=0)))


def _area(mesh):
    return mesh.derive("area", lambda: cvis.mesh_area(mesh.co, mesh.tris))


def _proxy(mesh, q):
    """A mesh's caster proxy at the object cell 2^(q/4), made once per mesh and level."""
    return mesh.derive(("proxy", q), lambda: cvis.mesh_proxy(mesh.co, mesh.tris, 2.0 ** (q / 4.0)))


def occlusion_possible(snapshot):
    """core.visibility.occlusion_possible of the scene's triangles (True beyond the triangles it
    tests, without expanding the instances)."""
    if snapshot.n_triangles > cvis.OCCLUSION_TEST_TRIANGLES:
        return True
    return cvis.occlusion_possible(snapshot.triangles())
