"""Triangle meshes on the GPU: a scene's :class:`volkit.surface.Mesh` surfaces packed into one float texture.

``surfaces.glsl`` intersects the triangles of a mesh per ray (Moller-Trumbore,
the CPU's :meth:`volkit._surfaces.Mesh.intersect`, which tests them all) after a
test against the mesh's bounding box, in blocks of :data:`BLOCK` consecutive
triangles each with its own box: a block the ray misses, or enters beyond the
nearest hit so far, is skipped (exact: the boxes are conservative). Each
triangle is one row of the ``u_mesh`` texture, six RGBA float32 texels:
``v0``, ``e1 = v1 - v0``, ``e2 = v2 - v0``, the unit normal (computed in float64
as on the CPU) and, on a block's first row, the block's box ``lo, hi`` widened
by :data:`volkit._surfaces.SURFACE_EPS`. Meant for the small meshes of the
lessons (marching cubes emits its triangles in scan order, so a block is
compact); :data:`MAX_TRIANGLES` caps the scene's triangles (a refusal names
the cap and the ways out).
"""

from __future__ import annotations

import numpy as np

from .._errors import VolkitError
from .._surfaces import SURFACE_EPS, Mesh

__all__ = ["MAX_TRIANGLES", "BLOCK", "pack_triangles", "loop_iterations"]

#: The most triangles a GPU render intersects (all meshes of the scene together): each ray, and each shadow ray
#: of a surface point, tests them all, and llvmpipe stops a pixel's loops after 65535 iterations in all.
MAX_TRIANGLES = 4096
BLOCK = 32  # triangles per block (MESH_BLOCK in surfaces.glsl)


def loop_iterations(surfaces) -> int:
    """Loop iterations of one ``surfaces_first_hit`` call at worst: one per surface, block and mesh triangle.

    Parameters
    ----------
    surfaces : sequence of Plane, Sphere, Mesh

    Returns
    -------
    int
    """
    return len(surfaces) + sum(len(s.faces) + -(-len(s.faces) // BLOCK) for s in surfaces if isinstance(s, Mesh))


def pack_triangles(surfaces):
    """The texture rows of the scene's mesh triangles and where each mesh's rows lie.

    Parameters
    ----------
    surfaces : sequence of Plane, Sphere, Mesh

    Returns
    -------
    rows : (F, 6, 4) float32
        Per triangle ``v0, e1, e2, unit normal`` and, on the first row of each block of :data:`BLOCK`, the
        block's box ``lo, hi`` (w = 0); ``F >= 1`` (one zero row when there is no mesh, so the sampler
        always has a texture).
    spans : list of (first, count, lower, upper)
        Per surface: its first row and triangle count (0, 0 for a plane or sphere) and its bounding box widened by
        :data:`volkit._surfaces.SURFACE_EPS` (zeros for a plane or sphere).

    Raises
    ------
    VolkitError
        More than :data:`MAX_TRIANGLES` triangles.
    """
    total = sum(len(s.faces) for s in surfaces if isinstance(s, Mesh))
    if total > MAX_TRIANGLES:
        raise VolkitError(f"the GPU intersects meshes triangle by triangle, at most {MAX_TRIANGLES} triangles in a "
                          f"scene; this one has {total}: decimate the mesh (e.g. isosurface_mesh(..., step_size=2) or "
                          "trimesh's simplify_quadric_decimation) or use backend='cpu'")
    parts, spans, first = [], [], 0
    for s in surfaces:
        if not isinstance(s, Mesh):
            spans.append((0, 0, (0.0,) * 3, (0.0,) * 3))
            continue
        v0, v1, v2 = (s.vertices[s.faces[:, k]] for k in range(3))
        e1, e2 = v1 - v0, v2 - v0
        fn = np.cross(e1, e2)
        fn = fn / np.maximum(np.linalg.norm(fn, axis=1, keepdims=True), 1e-300)  # as Mesh.intersect
        box = np.zeros((len(fn), 2, 3))
        corners = np.stack([v0, v1, v2], axis=1)  # (F, 3 vertices, xyz)
        for b in range(0, len(fn), BLOCK):  # each block's box on its first row
            box[b] = corners[b:b + BLOCK].min(axis=(0, 1)) - SURFACE_EPS, corners[b:b + BLOCK].max(axis=(0, 1)) + SURFACE_EPS
        rows = np.concatenate([np.stack([v0, e1, e2, fn], axis=1), box], axis=1)
        parts.append(np.concatenate([rows, np.zeros(rows.shape[:2] + (1,))], axis=2))
        lo, hi = s.vertices.min(axis=0) - SURFACE_EPS, s.vertices.max(axis=0) + SURFACE_EPS
        spans.append((first, len(rows), tuple(float(c) for c in lo), tuple(float(c) for c in hi)))
        first += len(rows)
    rows = np.concatenate(parts) if parts else np.zeros((1, 6, 4))
    return np.ascontiguousarray(rows, dtype=np.float32), spans
