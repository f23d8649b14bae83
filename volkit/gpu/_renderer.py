"""The moderngl renderer: textures, programs and framebuffers cached between renders."""

from __future__ import annotations

import re
import time
import weakref
from collections import OrderedDict

import numpy as np

import volkit.clip as _clip
import volkit.light as _light
import volkit.post as _post
import volkit.reconstruct as _reconstruct
import volkit.registry as registry
from .._camera import check_image_size
from .._oblique import require_axis_aligned
from .._errors import VolkitError, check_positive, check_seed, check_threshold
from .._render import resolve_shading, _thickest, check_rgb_extinction, is_homogeneous, resolve_march, resolve_step
from .._scene import Image, Scene
from .._surfaces import Mesh, Plane
from .._transfer import TransferFunction, rgb_extinction_error
from .._volume import Volume
from .._transfer2d import GRADIENT_TEXELS as _GRADIENT_TEXELS, VALUE_TEXELS as _VALUE_TEXELS
from ..classify import check_transfer, classified_volume, emission_bound, weighted_volume
from ..labels import indicator_volume
from ..march import intersect_box
from ..preintegrate import albedo_table, preintegration_table
from ._context import GPUError, get_context
from ._marchers import LOOP_LIMIT, classify_row, marcher_spec, param
from ._meshes import loop_iterations, pack_triangles
from ._shaders import MARCH_RULES, SLOT_CHOICES, assemble, glsl, slot_source, user_snippets

__all__ = ["Renderer", "VOLUME_FORMATS", "quantize", "default_renderer", "release"]

#: Texture formats for the scalar volume: name -> (moderngl dtype, bits of a normalised integer or None).
VOLUME_FORMATS = {"float32": ("f4", None), "uint16": ("nu2", 16), "uint8": ("nu1", 8)}

TABLE_SIZE = 256  # transfer-function texels (transfer.table(256))
BRICK = 8  # cells per brick edge of the empty-space occupancy grid
SKIP_MIN_EMPTY = 0.2  # skip_empty=None skips when at least this fraction of the bricks is empty
_SKIP_SLOTS = ("reconstruct", "transfer", "classify", "composite")  # a custom one turns skipping off


def brick_ranges(data: np.ndarray, brick: int = BRICK):
    """Per-brick minimum and maximum of ``data`` over every voxel a filter can reach from inside the brick.

    Brick ``b`` covers cells ``b * brick .. (b + 1) * brick`` on each axis; trilinear
    interpolation anywhere within one voxel of it (the apron absorbs float32 rounding
    at brick faces) reads voxels ``b * brick - 1 .. (b + 1) * brick + 2``, nearest a
    subset of those. Returns two arrays of shape ``ceil((shape - 1) / brick)``.
    """
    mn = mx = np.asarray(data, dtype=np.float64)
    for axis in range(3):
        n = data.shape[axis]
        nb = max(-(-(n - 1) // brick), 1)
        lo_parts, hi_parts = [], []
        for b in range(nb):
            sl = [slice(None)] * mn.ndim
            sl[axis] = slice(max(b * brick - 1, 0), min((b + 1) * brick + 3, n))
            lo_parts.append(mn[tuple(sl)].min(axis=axis, keepdims=True))
            hi_parts.append(mx[tuple(sl)].max(axis=axis, keepdims=True))
        mn, mx = np.concatenate(lo_parts, axis=axis), np.concatenate(hi_parts, axis=axis)
    return mn, mx


def _value_scale(volume: Volume):
    lo, hi = volume.range
    return lo, (hi - lo) if hi > lo else 1.0


def quantize(volume: Volume, volume_format: str = "uint16") -> Volume:
    """The volume the GPU sees when it stores ``volume`` as a normalised ``uint8``/``uint16`` texture.

    Value scale (documented in :mod:`volkit.gpu`): texel ``q`` in
    ``0 .. 2**bits - 1`` is ``round((value - lo) / (hi - lo) * (2**bits - 1))``
    with ``(lo, hi)`` the volume's range; the shader reads ``q / (2**bits - 1)``
    and maps it back with ``value = lo + (hi - lo) * texel``. Render the
    returned volume on the CPU to compare with the GPU sample for sample.
    """
    q, (lo, scale) = _quantized(volume, volume_format)
    if q is None:
        return volume
    bits = VOLUME_FORMATS[volume_format][1]
    return volume.with_data(lo + scale * (q.astype(np.float64) / (2**bits - 1)), name=f"{volume.name}[{volume_format}]")


def _quantized(volume: Volume, volume_format: str):
    if volume_format not in VOLUME_FORMATS:
        raise VolkitError(f"unknown volume_format {volume_format!r}; choose one of {sorted(VOLUME_FORMATS)}")
    if volume.channels != 1:
        raise VolkitError(f"the GPU renderer needs a scalar volume, got {volume.channels} channels")
    bits = VOLUME_FORMATS[volume_format][1]
    if bits is None:
        return None, (0.0, 1.0)
    lo, scale = _value_scale(volume)
    top = 2**bits - 1
    q = np.clip(np.floor((volume.data - lo) / scale * top + 0.5), 0, top).astype(np.uint16 if bits == 16 else np.uint8)
    return q, (lo, scale)


#: The template's textures by sampler uniform, each built (and cached) only for a program that reads it:
#: ``(renderer, scene, volume_format) -> texture``. A stage that reads a new texture adds one entry.
SAMPLERS = {
    "u_transfer": lambda r, scene, fmt: r.table_texture(_one_d(scene.transfer)),
    "u_volume": lambda r, scene, fmt: r.volume_texture(scene.volume, fmt)[0],
    "u_volume_quad": lambda r, scene, fmt: r.quad_texture(scene.volume, fmt),
    "u_classified": lambda r, scene, fmt: r.classified_texture(scene.volume, r.tabulated(scene.transfer), fmt),
    "u_labels": lambda r, scene, fmt: r.labels_texture(scene.volume),
    "u_gradient": lambda r, scene, fmt: r.gradient_texture(scene.volume, fmt),
    "u_transfer2d": lambda r, scene, fmt: r.table2d_texture(scene.transfer),
    "u_extinction": lambda r, scene, fmt: r.extinction_texture(scene.transfer),
}


#: What the 1D table slot holds under a 2D transfer function: classify_post2d.glsl never calls transfer(), so a
#: compiler that keeps u_transfer active (the GLSL spec allows it) binds this empty table, not a 2D function's.
_NO_1D_TABLE = TransferFunction.from_points([0.0, 1.0], [0.0, 0.0], [[0.0, 0.0, 0.0]] * 2, name="unused (2D transfer)")


def _one_d(transfer):
    return _NO_1D_TABLE if getattr(transfer, "gradient_range", None) is not None else transfer


class _Cache:
    """A small LRU of GPU objects keyed by Python objects that may die (held by weak reference)."""

    def __init__(self, size):
        self.size, self.items = size, OrderedDict()

    def get(self, key, owners=()):
        hit = self.items.get(key)
        if hit is None:
            return None
        refs, obj = hit
        if any(r() is None or r() is not o for r, o in zip(refs, owners)):
            self.drop(key)
            return None
        self.items.move_to_end(key)
        return obj

    def put(self, key, obj, owners=()):
        self.drop(key)
        self.items[key] = (tuple(weakref.ref(o) for o in owners), obj)
        while len(self.items) > self.size:
            self.drop(next(iter(self.items)))
        return obj

    def drop(self, key):
        hit = self.items.pop(key, None)
        if hit is not None:
            _release(hit[1])

    def clear(self):
        for key in list(self.items):
            self.drop(key)


def _release(obj):
    for o in obj if isinstance(obj, tuple) else (obj,):
        if hasattr(o, "release"):
            try:
                o.release()
            except Exception:  # pragma: no cover - already gone with its context
                pass


def _stage_name(value, slot):
    if callable(value):
        raise VolkitError(
            f"{slot}={getattr(value, '__name__', value)!r}: the GPU backend runs GLSL, not Python functions. "
            f"Pass a name ({', '.join(sorted(SLOT_CHOICES.get(slot, MARCH_RULES)))}) or replace the shader's "
            f"{slot!r} slot with your own GLSL: volkit.gpu.render(..., slots={{{slot!r}: source}}) (see volkit.gpu)"
        )
    return value


class Renderer:
    """The GPU twin of :func:`volkit.render`, holding its GL objects between renders.

    A re-render with another step, threshold, seed, camera or image of a size
    seen before only sets uniforms and draws; another filter or
    classification reuses a compiled program after its first use; textures
    are uploaded once per volume (and transfer function).
    """

    def __init__(self, ctx=None):
        self.ctx = ctx or get_context()
        self.version = 400 if self.ctx.version_code >= 400 else 330
        self.programs = _Cache(24)
        self.volumes = _Cache(4)
        self.classified = _Cache(3)
        self.tables = _Cache(8)
        self.targets = _Cache(4)
        self._tabulated = _Cache(8)
        self.occupancy = _Cache(6)
        self._ranges = _Cache(3)
        self.step_grids = _Cache(4)
        self.vao_cache = {}

    # ---- GL objects --------------------------------------------------------------------------------------------
    def program(self, snippets: dict, march="front_to_back", defines=()):
        """The compiled ray-marching program and its vertex array for these slot sources, marcher and defines.

        Parameters
        ----------
        snippets : dict
            Slot -> GLSL source (:meth:`snippets`).
        march : str or GPUMarcher
            The dispatch table's row (or its name).
        defines : tuple of str

        Returns
        -------
        (program, vertex array)
        """
        key = (march, tuple(sorted(snippets.items())), tuple(defines))
        prog = self.programs.get(key)
        if prog is not None:
            return prog
        frag, origins = assemble(snippets, march, self.version, defines)
        if self.version < 400 and "VOLKIT_SNAP_NEAREST" in frag:
            frag = frag.replace("#define VOLKIT_SNAP_NEAREST 1", "")  # no doubles before GLSL 4.00
        vert = f"#version {self.version} core\n" + glsl("fullscreen_vert.glsl")
        try:
            prog = self.ctx.program(vertex_shader=vert, fragment_shader=frag)
        except Exception as exc:
            raise GPUError("the ray-marching shader does not compile:\n" + _explain(str(exc), origins)) from None
        vao = self.ctx.vertex_array(prog, [])
        return self.programs.put(key, (prog, vao))

    def shader_program(self, vertex: str, fragment: str):
        """A program from two shipped shader files (``glsl/``), cached and released with this renderer.

        Call it with the context current (``with renderer.ctx:``)."""
        key = ("files", vertex, fragment)
        prog = self.programs.get(key)
        if prog is None:
            head = f"#version {self.version} core\n"
            prog = self.programs.put(key, self.ctx.program(vertex_shader=head + glsl(vertex), fragment_shader=head + glsl(fragment)))
        return prog

    def volume_texture(self, volume: Volume, volume_format: str):
        key = (id(volume), volume_format)
        hit = self.volumes.get(key, (volume,))
        if hit is not None:
            return hit
        dtype, _ = VOLUME_FORMATS[volume_format]
        q, (lo, scale) = _quantized(volume, volume_format)
        data = volume.data.astype(np.float32) if q is None else q
        tex = self._texture3d(np.ascontiguousarray(data.transpose(2, 1, 0)), 1, dtype)
        return self.volumes.put(key, (tex, lo, scale), (volume,))

    def quad_texture(self, volume: Volume, volume_format: str):
        """The 4-channel "quad" texture: texel (i, j, k) = nodes (i, j, k), (i+1, j, k), (i, j+1, k), (i+1, j+1, k).

        Lets manual trilinear interpolation read a cell's eight nodes with two
        texelFetch (edges clamped: the extra nodes are never weighted there).
        """
        key = (id(volume), volume_format, "quad")
        hit = self.volumes.get(key, (volume,))
        if hit is not None:
            return hit
        dtype, _ = VOLUME_FORMATS[volume_format]
        q, _ = _quantized(volume, volume_format)
        v = volume.data.astype(np.float32) if q is None else q

        def up(a, axis):  # a[i + 1] along axis, the last node repeated
            return np.concatenate([np.delete(a, 0, axis=axis), np.take(a, [-1], axis=axis)], axis=axis)

        vx = up(v, 0)
        packed = np.stack([v, vx, up(v, 1), up(vx, 1)], axis=-1)
        tex = self._texture3d(np.ascontiguousarray(packed.transpose(2, 1, 0, 3)), 4, dtype)
        return self.volumes.put(key, tex, (volume,))

    def classified_texture(self, volume: Volume, transfer, volume_format: str):
        key = (id(volume), id(transfer), volume_format)
        hit = self.classified.get(key, (volume, transfer))
        if hit is not None:
            return hit
        source = quantize(volume, volume_format)
        optical = weighted_volume(source, transfer).data.astype(np.float32)  # (nx, ny, nz, 4): sigma_t, sigma_t Lv
        tex = self._texture3d(np.ascontiguousarray(optical.transpose(2, 1, 0, 3)), 4, "f4")
        return self.classified.put(key, tex, (volume, transfer))

    def labels_texture(self, volume: Volume):
        """The label indicators as an RGBA float texture (classify_labels.glsl): one channel per label, at most four.

        Parameters
        ----------
        volume : Volume
            A label volume of integers 0 .. 3 (:func:`volkit.labels.label_count`).

        Returns
        -------
        moderngl.Texture3D
        """
        key = (id(volume), "labels")
        hit = self.classified.get(key, (volume,))
        if hit is not None:
            return hit
        ind = indicator_volume(volume).data
        k = ind.shape[-1]
        if k > 4:
            raise VolkitError(f"classify='labels' on the GPU takes at most 4 labels (one RGBA texture of indicators); "
                              f"the volume holds {k}: render it with backend='cpu', or merge labels")
        rgba = np.zeros(ind.shape[:3] + (4,), dtype=np.float32)
        rgba[..., :k] = ind
        tex = self._texture3d(np.ascontiguousarray(rgba.transpose(2, 1, 0, 3)), 4, "f4")
        return self.classified.put(key, tex, (volume,))

    def occupancy_texture(self, volume: Volume, transfer, classify: str, volume_format: str):
        """The brick occupancy grid for empty-space skipping: 1 where sigma_t may be > 0."""
        key = (id(volume), id(transfer), classify, volume_format)
        hit = self.occupancy.get(key, (volume, transfer))
        if hit is not None:
            return hit
        table = transfer.table(TABLE_SIZE)
        if classify == "pre":
            optical = classified_volume(quantize(volume, volume_format), self.tabulated(transfer))
            occupied = brick_ranges(optical.data[..., 0])[1] > 0
        else:
            rkey = (id(volume), volume_format)
            ranges = self._ranges.get(rkey, (volume,))
            if ranges is None:
                ranges = self._ranges.put(rkey, brick_ranges(quantize(volume, volume_format).data), (volume,))
            lo, hi = transfer.domain
            f = lambda v: np.clip((v - lo) / (hi - lo) * (TABLE_SIZE - 1), 0, TABLE_SIZE - 1)
            # texels j0 - 1 .. j1 + 1 around the value range (one texel of slack for float32 rounding)
            j0 = np.clip(np.floor(f(ranges[0])).astype(np.int64) - 1, 0, TABLE_SIZE - 1)
            j1 = np.clip(np.ceil(f(ranges[1])).astype(np.int64) + 1, 0, TABLE_SIZE - 1)
            nonzero = np.concatenate([[0], np.cumsum((table[:, :-3] > 0).any(axis=1))])  # any channel's extinction
            occupied = nonzero[j1 + 1] - nonzero[j0] > 0
        data = np.ascontiguousarray((occupied * 255).astype(np.uint8).transpose(2, 1, 0))
        tex = self._texture3d(data, 1, "nu1")
        import moderngl

        tex.filter = (moderngl.NEAREST, moderngl.NEAREST)
        return self.occupancy.put(key, (tex, occupied.shape, 1.0 - float(occupied.mean())), (volume, transfer))

    def step_texture(self, grid):
        """A StepGrid's stored steps as a nearest-filtered float texture (-1 in empty bricks, 0 in bulk ones)."""
        hit = self.step_grids.get(id(grid), (grid,))
        if hit is not None:
            return hit
        steps = np.where(np.isinf(grid.steps), -1.0, np.where(grid.bulk, 0.0, grid.steps)).astype(np.float32)
        tex = self._texture3d(np.ascontiguousarray(steps.transpose(2, 1, 0)), 1, "f4")
        import moderngl

        tex.filter = (moderngl.NEAREST, moderngl.NEAREST)
        return self.step_grids.put(id(grid), tex, (grid,))

    def majorant_texture(self, grid):
        """A ``volkit.montecarlo.MajorantGrid``'s per-brick majorants as a float texture (march_path.glsl, texelFetch)."""
        hit = self.step_grids.get(("majorants", id(grid)), (grid,))
        if hit is not None:
            return hit
        tex = self._texture3d(np.ascontiguousarray(grid.sigma.astype(np.float32).transpose(2, 1, 0)), 1, "f4")
        import moderngl

        tex.filter = (moderngl.NEAREST, moderngl.NEAREST)
        return self.step_grids.put(("majorants", id(grid)), tex, (grid,))

    def control_texture(self, control, residual):
        """Residual ratio tracking's per-brick (control, residual majorant) as a two-channel float texture (march_path.glsl)."""
        hit = self.step_grids.get(("controls", id(control), id(residual)), (control, residual))
        if hit is not None:
            return hit
        cr = np.stack([control.sigma, residual.sigma], axis=-1).astype(np.float32)
        tex = self._texture3d(np.ascontiguousarray(cr.transpose(2, 1, 0, 3)), 2, "f4")
        import moderngl

        tex.filter = (moderngl.NEAREST, moderngl.NEAREST)
        return self.step_grids.put(("controls", id(control), id(residual)), tex, (control, residual))

    def preintegration_texture(self, transfer, step, n=TABLE_SIZE, lit=False):
        """The pre-integration table of ``transfer`` at ``step`` as an n x 2n float texture (classify_preintegrated.glsl).

        Built from the tabulated transfer function (:meth:`tabulated`), the table the CPU twin builds; ``lit``:
        n x 4n, the albedo table (:func:`volkit.preintegrate.albedo_table`) in rows 2n .. 4n.
        """
        key = ("preintegrated", id(transfer), float(step), n, bool(lit))
        hit = self.tables.get(key, (transfer,))
        if hit is not None:
            return hit
        tables = [preintegration_table(self.tabulated(transfer, n), step, n)]
        if lit:
            tables.append(albedo_table(self.tabulated(transfer, n), step, n))
        layers = []
        for table in tables:
            layers.append(np.concatenate([table.sigma[..., None], table.emission[:, :, 0]], axis=-1))  # row i, column j
            layers.append(np.concatenate([np.zeros((n, n, 1)), table.emission[:, :, 1] - table.emission[:, :, 0]], axis=-1))
        data = np.ascontiguousarray(np.concatenate(layers, axis=0).astype(np.float32))  # (2n or 4n, n, 4)
        tex = self.ctx.texture((n, len(layers) * n), 4, data.tobytes(), dtype="f4")
        tex.repeat_x = tex.repeat_y = False
        import moderngl

        tex.filter = (moderngl.NEAREST, moderngl.NEAREST)
        return self.tables.put(key, tex, (transfer,))

    def tabulated(self, transfer, n=TABLE_SIZE):
        """``transfer.tabulate(n)``, cached: the CPU twin of the GPU's lookup table."""
        key = (id(transfer), n)
        hit = self._tabulated.get(key, (transfer,))
        if hit is None:
            hit = self._tabulated.put(key, transfer.tabulate(n), (transfer,))
        return hit

    def table_texture(self, transfer, n=TABLE_SIZE):
        key = (id(transfer), n)
        hit = self.tables.get(key, (transfer,))
        if hit is not None:
            return hit
        table = transfer.table(n)
        if table.shape[1] == 6:  # an RGB extinction: (largest sigma, r, g, b) here, the three in extinction_texture
            table = np.column_stack([table[:, :3].max(axis=1), table[:, 3:]])
        table = table.astype(np.float32)
        tex = self.ctx.texture((n, 1), 4, np.ascontiguousarray(table).tobytes(), dtype="f4")
        tex.repeat_x = tex.repeat_y = False
        import moderngl

        tex.filter = (moderngl.LINEAR, moderngl.LINEAR)
        return self.tables.put(key, tex, (transfer,))

    def table2d_texture(self, transfer):
        """A 2D transfer function's table (:meth:`volkit.TransferFunction2D.table`) as an n x m float texture.

        Texel (i, j): value node i, gradient-magnitude node j (classify_post2d.glsl); the CPU twin is
        ``transfer.tabulate()``.
        """
        key = ("table2d", id(transfer))
        hit = self.tables.get(key, (transfer,))
        if hit is not None:
            return hit
        table = transfer.table().astype(np.float32)  # (n, m, 4); rows of the texture run along the value axis
        n, m = table.shape[:2]
        tex = self.ctx.texture((n, m), 4, np.ascontiguousarray(table.transpose(1, 0, 2)).tobytes(), dtype="f4")
        tex.repeat_x = tex.repeat_y = False
        import moderngl

        tex.filter = (moderngl.NEAREST, moderngl.NEAREST)
        return self.tables.put(key, tex, (transfer,))

    @staticmethod
    def table2d_uniforms(transfer) -> dict:
        """The uniforms of classify_post2d.glsl's table: its size, the ranges' lower ends and the node scales."""
        n, m = _VALUE_TEXELS, _GRADIENT_TEXELS
        (lo, hi), (glo, ghi) = transfer.domain, transfer.gradient_range
        return {"u_tf2d_size": (n, m), "u_tf2d_lo": (lo, glo), "u_tf2d_scale": ((n - 1) / (hi - lo), (m - 1) / (ghi - glo))}

    def gradient_texture(self, volume: Volume, volume_format: str):
        """The central-difference gradient of the volume the GPU samples (:func:`quantize`), a 3-channel float texture.

        :func:`volkit.reconstruct.gradient_volume` of the quantized volume, so the CPU twin
        (:func:`volkit.gpu.cpu_twin`) reads the same gradients (shade_phong.glsl, classify_post2d.glsl).
        """
        key = (id(volume), volume_format, "gradient")
        tex = self.volumes.get(key, (volume,))
        if tex is None:
            grad = _reconstruct.gradient_volume(quantize(volume, volume_format)).data.astype(np.float32)
            tex = self.volumes.put(key, self._texture3d(np.ascontiguousarray(grad.transpose(2, 1, 0, 3)), 3, "f4"), (volume,))
        return tex

    def extinction_texture(self, transfer, n=TABLE_SIZE):
        """An RGB extinction's table, ``(sigma_r, sigma_g, sigma_b, 0)`` on the n table nodes (extinction_rgb.glsl)."""
        key = ("extinction", id(transfer), n)
        hit = self.tables.get(key, (transfer,))
        if hit is not None:
            return hit
        table = transfer.table(n)
        sigma = table[:, :3] if table.shape[1] == 6 else np.repeat(table[:, :1], 3, axis=1)
        data = np.concatenate([sigma, np.zeros((n, 1))], axis=1).astype(np.float32)
        tex = self.ctx.texture((n, 1), 4, np.ascontiguousarray(data).tobytes(), dtype="f4")
        tex.repeat_x = tex.repeat_y = False
        return self.tables.put(key, tex, (transfer,))

    def albedo_texture(self, transfer, n=TABLE_SIZE):
        """The scattering albedo on the transfer function's table nodes, an n x 1 RGBA texture."""
        key = ("albedo", id(transfer), n)
        hit = self.tables.get(key, (transfer,))
        if hit is not None:
            return hit
        x = np.linspace(transfer.domain[0], transfer.domain[1], n)
        table = np.concatenate([transfer.albedo(x), np.zeros((n, 1))], axis=1).astype(np.float32)
        tex = self.ctx.texture((n, 1), 4, np.ascontiguousarray(table).tobytes(), dtype="f4")
        tex.repeat_x = tex.repeat_y = False
        return self.tables.put(key, tex, (transfer,))

    LOOP_LIMIT = LOOP_LIMIT  # llvmpipe stops a shader's loops after this many iterations per pixel, all loops together

    def loop_budget(self) -> int:
        """Loop iterations a path-tracing pass lets one pixel take: below llvmpipe's cap there, 2**24 elsewhere."""
        return self.LOOP_LIMIT - 512 if "llvmpipe" in self.ctx.info.get("GL_RENDERER", "") else 1 << 24

    def first_sample_texture(self, first):
        """The path tracer's per-pixel first sample index, ``(height, width)`` with row 0 at the top, as an integer texture."""
        first = np.ascontiguousarray(first, dtype=np.int32)
        height, width = first.shape
        key = ("first", width, height)
        tex = self.targets.get(key)
        if tex is None:
            import moderngl

            tex = self.targets.put(key, self.ctx.texture((width, height), 1, dtype="i4"))
            tex.filter = (moderngl.NEAREST, moderngl.NEAREST)
        tex.write(first.tobytes())
        return tex

    def check_loop_budget(self, scene, width, height, step, shadow_step):
        """Refuse a lit render whose shadow loop would exceed llvmpipe's per-pixel iteration cap.

        llvmpipe (Mesa) silently ends a loop after 65535 iterations per fragment,
        counted over all entries of that loop -- here every shadow ray of every
        sample of the pixel's ray. The shader marches shadow rays four intervals per
        iteration; this bound uses the longest camera chord of the image and the
        volume's diagonal for shadow rays. NVIDIA drivers have no such cap.
        """
        if "llvmpipe" not in self.ctx.info.get("GL_RENDERER", ""):
            return
        diagonal = float(np.linalg.norm(scene.volume.extent))
        n_shadow = int(np.ceil(diagonal / shadow_step)) + 1
        sources = sum(1 for l in scene.lights if not isinstance(l, _light.AmbientLight))
        occluders = loop_iterations(getattr(scene, "surfaces", ()))  # each shadow ray also loops over the surfaces (V)
        worst = (int(np.ceil(diagonal / step)) + 1) * sources * (n_shadow / 4 + 1 + occluders)
        if worst <= self.LOOP_LIMIT:  # the diagonal bounds every chord: no need to look at the rays
            return
        o, d = scene.camera.rays(width, height)
        te, tx = intersect_box(o.reshape(-1, 3), d.reshape(-1, 3), *scene.volume.bounds)
        n_cam = int(np.ceil(float(np.max(tx - te, initial=0.0)) / step)) + 1
        worst = n_cam * sources * (n_shadow / 4 + 1 + occluders)
        if worst > self.LOOP_LIMIT:
            raise VolkitError(f"this lit render needs up to ~{worst:.0f} shadow-loop iterations per pixel, more than "
                              f"llvmpipe's {self.LOOP_LIMIT}; use a larger shadow_step (e.g. {1.1 * shadow_step * worst / self.LOOP_LIMIT:.3g}) "
                              "or step, fewer mesh triangles, or backend='cpu'")

    def light_inputs(self, scene, step, shadow_step, reconstruct, classify, lit=True):
        """Uniforms and textures of a lit render (``VOLKIT_LIGHTS``, lights.glsl), of lit surfaces or gradient shading.

        Parameters
        ----------
        scene : volkit.Scene
        step : float
        shadow_step : float or None
            The shadow rays' step (default ``step``).
        reconstruct, classify : str
        lit : bool
            The medium scatters (the albedo table is needed).

        Returns
        -------
        values, textures : dict
        """
        shadow_step = step if shadow_step is None else check_positive(shadow_step, "shadow_step")
        projectors = [l for l in scene.lights if isinstance(l, _light.ProjectiveLight)]
        if len(projectors) > 1:
            raise VolkitError(f"the GPU renderer takes one projective light, the scene has {len(projectors)} "
                              "(use backend='cpu')")
        textures = {"u_projector": self.projector_texture(projectors[0] if projectors else None)}
        if lit:
            textures["u_albedo"] = self.albedo_texture(scene.transfer)
        return self.light_uniforms(scene, shadow_step, reconstruct, classify), textures

    @staticmethod
    def light_uniforms(scene, shadow_step, reconstruct, classify):
        """Uniform values of the VOLKIT_LIGHTS block: the scene's lights, phase function and shadow step."""
        sources = [l for l in scene.lights if not isinstance(l, _light.AmbientLight)]
        if len(sources) > 4:
            raise VolkitError(f"the GPU renderer takes at most 4 point/directional lights, the scene has {len(sources)}")
        ambient = sum((l.radiance for l in scene.lights if isinstance(l, _light.AmbientLight)), np.zeros(3))
        rows = [_light_row(l) for l in sources] + [_light_row(None)] * (4 - len(sources))
        kinds, vecs, rgbs, axes, rights, ups, cones = (list(col) for col in zip(*rows))
        projector = next((l for l in sources if isinstance(l, _light.ProjectiveLight)), None)
        g = float(getattr(scene.phase, "g", 0.0)) if scene.phase is not None else 0.0
        if scene.phase is not None and scene.phase is not _light.isotropic and not hasattr(scene.phase, "g"):
            raise VolkitError("the GPU renderer knows the isotropic and Henyey-Greenstein phase functions only")
        homogeneous = is_homogeneous(scene) and isinstance(reconstruct, str) and isinstance(classify, str)
        return {"u_n_lights": len(sources), "u_light_kind": kinds, "u_light_vec": vecs, "u_light_rgb": rgbs,
                "u_light_axis": axes, "u_light_right": rights, "u_light_up": ups, "u_light_cone": cones,
                "u_projector_size": (1, 1) if projector is None else tuple(int(n) for n in projector.texture.shape[1::-1]),
                "u_ambient": tuple(float(c) for c in ambient), "u_phase_g": g, "u_shadow_step": float(shadow_step),
                "u_homogeneous": int(homogeneous), "u_spacing": tuple(scene.volume.spacing)}

    def _texture3d(self, data, components, dtype):
        import moderngl

        nz, ny, nx = data.shape[:3]
        limit = self.ctx.info.get("GL_MAX_3D_TEXTURE_SIZE", 2048)
        if max(nx, ny, nz) > limit:
            raise GPUError(f"volume {nx}x{ny}x{nz} exceeds this GPU's 3-D texture limit {limit}; downsample it")
        tex = self.ctx.texture3d((nx, ny, nz), components, data.tobytes(), dtype=dtype)
        tex.filter = (moderngl.LINEAR, moderngl.LINEAR)
        tex.repeat_x = tex.repeat_y = tex.repeat_z = False
        return tex

    def target(self, width, height, diagnostics, transmittance=False):
        key = (width, height, diagnostics) + (("rgb",) if transmittance else ())
        hit = self.targets.get(key)
        if hit is not None:
            return hit
        limit = int(self.ctx.info.get("GL_MAX_RENDERBUFFER_SIZE", 16384))
        if max(width, height) > limit:
            raise GPUError(f"image {width}x{height} exceeds this GPU's render-target limit {limit}; render smaller tiles")
        color = self.ctx.renderbuffer((width, height), 4, dtype="f4")
        attachments = [color]
        if diagnostics or transmittance:
            attachments.append(self.ctx.renderbuffer((width, height), 4, dtype="f4"))
        if transmittance:  # an RGB extinction's T per channel (extinction_rgb.glsl)
            attachments.append(self.ctx.renderbuffer((width, height), 4, dtype="f4"))
        fbo = self.ctx.framebuffer(color_attachments=attachments)
        return self.targets.put(key, (fbo, *attachments))

    def release(self):
        """Release every cached GL object (the context stays; see :func:`volkit.gpu.close`)."""
        with self.ctx:
            self._release_all()

    def _release_all(self):
        for cache in (self.programs, self.volumes, self.classified, self.tables, self.targets, self._tabulated,
                      self.occupancy, self._ranges, self.step_grids):
            cache.clear()

    # ---- rendering ---------------------------------------------------------------------------------------------
    @staticmethod
    def snippets(reconstruct="trilinear", classify="post", hardware_filter=False, slots=None) -> dict:
        """The slot sources a render with these stage choices uses (``slots`` override them)."""
        reconstruct = _stage_name(reconstruct, "reconstruct")
        classify = _stage_name(classify, "classify")
        if reconstruct not in registry.names("reconstruct", gpu=True):
            raise VolkitError(registry.unknown("reconstruct", reconstruct, registry.names("reconstruct", gpu=True)) + " (for the GPU)")
        if classify not in SLOT_CHOICES["classify"]:
            raise VolkitError(registry.unknown("classify", classify, sorted(SLOT_CHOICES["classify"])) + " (for the GPU)")
        hw = bool(hardware_filter) and reconstruct == "trilinear"
        chosen = {
            "jitter": slot_source("jitter", "pcg"),
            "reconstruct": slot_source("reconstruct", "hardware" if hw else reconstruct),
            "transfer": slot_source("transfer", "hardware" if hardware_filter else "table"),
            "classify": slot_source("classify", classify),
            "composite": slot_source("composite", "front_to_back"),
            "terminate": slot_source("terminate", "threshold"),
        }
        chosen.update(user_snippets(slots))
        return chosen

    def render(self, scene: Scene, width: int = 256, height: int = 256, **kwargs) -> Image:
        """Render like :func:`volkit.gpu.render` (which documents the arguments) with this renderer's objects."""
        require_axis_aligned(scene.volume, "the GPU renderer")  # textures are axis-aligned (volkit/_oblique.py)
        # Make our context current for the call (another library, VTK for one, may have made its own current).
        with self.ctx:
            return self._render(scene, width, height, **kwargs)

    def _render(self, scene: Scene, width: int = 256, height: int = 256, *, step=None, reconstruct="trilinear",
                classify="post", march="auto", post=None, threshold=1e-3, seed=None, slots=None,
                hardware_filter=False, volume_format="float32", diagnostics=True, skip_empty=None,
                shadow_step=None, clip=None, shading=None) -> Image:
        if not isinstance(scene, Scene):
            raise VolkitError(f"render expects a volkit.Scene, got {type(scene).__name__}")
        width, height = check_image_size(width, height)
        check_transfer(scene.transfer, classify)  # a 2D transfer function takes post2d, and post2d only it
        row, params = self.marcher(march, scene, reconstruct, classify, seed, hardware_filter)
        rgb = self.coloured(scene, row, classify, shading, slots)
        shading = self.shading(shading, row, classify)
        lit = False if shading is not None else self.lighting(row, scene, reconstruct, classify, hardware_filter)
        surfaces = self.surfacing(row, scene)
        snippets = self.snippets(reconstruct, classify, hardware_filter, slots)
        # the CPU's rule (_render._stages): the transfer function's step where it is integrated along a continuous value
        integrates = row.name != "isosurface" and not getattr(row, "value", False) and reconstruct != "nearest"
        step, threshold, seed = _options(scene, step, threshold, seed, volume_format, classify if integrates else None,
                                         self.tabulated(scene.transfer))
        post_fn = _post.get_post(post)
        t0 = time.perf_counter()
        skip = self.skipping(row, scene, skip_empty, reconstruct, classify, volume_format, slots, lit)
        planes = self.clipping(clip, row, reconstruct)
        prog, vao = self.program(snippets, row, (("VOLKIT_SKIP_EMPTY",) if skip else ()) + (("VOLKIT_LIGHTS",) if lit else ())
                                 + (("VOLKIT_SURFACES",) if surfaces else ()) + (("VOLKIT_CLIP",) if planes else ())
                                 + (("VOLKIT_PHONG",) if shading is not None else ())
                                 + (("VOLKIT_RGB_EXTINCTION",) if rgb else ()))
        values, textures = self.inputs(prog, scene, width, height, step, threshold, seed, volume_format, skip)
        for more in (row.uniforms(self, scene, params, step), _clip_uniforms(planes),
                     self.phong_inputs(scene, shading, volume_format) if shading is not None else ({}, {}),
                     self.light_inputs(scene, step, shadow_step, reconstruct, classify, lit)
                     if lit or surfaces or shading is not None or row.light_sources else ({}, {}),
                     (self.surface_uniforms(scene), {"u_mesh": self.mesh_texture(scene.surfaces)}) if surfaces
                     else ({}, {})):
            values.update(more[0])
            textures.update(more[1])
        self.check_budgets(row, scene, width, height, step, values.get("u_shadow_step") if lit else None)
        if surfaces:
            self.check_surface_budget(scene, values["u_shadow_step"])
        # the second target: diagnostics, the path tracer's moments, or a projection's values
        second = bool(diagnostics) or row.moments or row.value
        t_setup = time.perf_counter()
        rad, diag, trans = self.draw(prog, vao, values, textures, width, height, second, rgb)
        t_draw = time.perf_counter()
        info = dict(step=step, setup_seconds=t_setup - t0, draw_seconds=t_draw - t_setup, skip_empty=skip is not None,
                    backend="gpu", threshold=threshold, seed=seed, reconstruct=_label(reconstruct),
                    classify=_label(classify), march=row.name, hardware_filter=bool(hardware_filter),
                    volume_format=volume_format, table_size=TABLE_SIZE, renderer=self.ctx.info.get("GL_RENDERER", "?"),
                    slots=sorted(user_snippets(slots)))
        if planes:
            info["clip"] = [(p.normal, p.offset) for p in planes]
        if shading is not None:
            info["shading"] = shading.__name__
        img = _image(rad, diag, row, params, bool(diagnostics), post_fn, info, trans)
        img.info.update(seconds=time.perf_counter() - t0, read_seconds=time.perf_counter() - t_draw)
        return img

    # ---- the steps of a render -----------------------------------------------------------------------------------
    @staticmethod
    def marcher(march, scene, reconstruct, classify, seed=None, hardware_filter=False):
        """The dispatch-table row and parameters of ``march=``, after the row's own checks.

        Parameters
        ----------
        march : str, marcher value or dict
            As for :func:`volkit.gpu.render` (see :func:`volkit.gpu._marchers.marcher_spec`).
        scene : volkit.Scene
        reconstruct, classify : str
        seed : int or None
        hardware_filter : bool

        Returns
        -------
        row : GPUMarcher
        params : dict or spec
        """
        if isinstance(march, str) and march == "auto":  # the CPU's rule: the closed form where it is exact
            march = resolve_march(scene, march, reconstruct, classify)
        row, params = marcher_spec(march)
        if row is None:
            _stage_name(march, "march")  # a Python function: the error points to the slot mechanism
        row = classify_row(row, classify)
        options = dict(reconstruct=reconstruct, classify=classify, seed=seed, hardware_filter=hardware_filter,
                       lit=bool(getattr(scene, "lit", False)))
        row.check(params, options)
        return row, params

    @staticmethod
    def coloured(scene, row, classify, shading, slots) -> bool:
        """Whether the medium has an RGB extinction (``VOLKIT_RGB_EXTINCTION``); refuses, by name, what cannot carry it.

        The CPU's refusals (:func:`volkit._render.check_rgb_extinction`), and the slots whose scalar contract
        would be bypassed (a custom classify, transfer or composite).

        Parameters
        ----------
        scene : volkit.Scene
        row : GPUMarcher
        classify : str
        shading : as for :func:`volkit.gpu.render`
        slots : dict or None

        Returns
        -------
        bool
        """
        if not getattr(scene.transfer, "rgb_extinction", False):  # (a 2D transfer function has none)
            return False
        check_rgb_extinction(scene, row.name, classify, shading)
        custom = sorted(set(user_snippets(slots)) & {"classify", "transfer", "composite"})
        if custom:
            raise rgb_extinction_error(scene.transfer, f"a custom {custom[0]!r} slot has the scalar contract (one "
                                       "sigma_t, one T); render it with the shipped slots or a scalar sigma_t")
        return True

    @staticmethod
    def lighting(row, scene, reconstruct, classify, hardware_filter) -> bool:
        """Whether the render is lit (``VOLKIT_LIGHTS``); refuses the lit configurations the GPU cannot light.

        Parameters
        ----------
        row : GPUMarcher
        scene : volkit.Scene
        reconstruct, classify : str
        hardware_filter : bool

        Returns
        -------
        bool
        """
        lit = bool(getattr(scene, "lit", False)) and row.lights != "ignored"  # an isosurface is shaded, not lit
        if not lit or row.lights == "own":
            return lit
        bad = [f"march={row.name!r}"] if row.lights != "medium" else []
        bad += [f"reconstruct={reconstruct!r}"] if reconstruct != "trilinear" else []
        bad += [f"classify={classify!r}"] if classify not in ("post", "pre", "preintegrated") else []
        bad += ["hardware_filter=True"] if hardware_filter else []
        if bad:
            raise VolkitError(f"GPU lighting supports front_to_back marching with trilinear reconstruction and "
                              f"post, pre or preintegrated classification; got {', '.join(bad)} (use backend='cpu')")
        return True

    @staticmethod
    def surfacing(row, scene) -> bool:
        """Whether the render has opaque surfaces (``VOLKIT_SURFACES``, surfaces.glsl); refuses what the GPU cannot do.

        Parameters
        ----------
        row : GPUMarcher
        scene : volkit.Scene

        Returns
        -------
        bool
        """
        surfaces = tuple(getattr(scene, "surfaces", ()))
        if not surfaces:
            return False
        if row.value:  # a projection: no L + T * background
            raise VolkitError(f"march={row.name!r} does not see surfaces on the GPU; render the scene with a compositing "
                              "marcher (front_to_back) or backend='cpu'")
        return True

    def check_surface_budget(self, scene, shadow_step):
        """Refuse a render whose surface shadow rays could pass llvmpipe's loop cap (one per light and pixel)."""
        if "llvmpipe" not in self.ctx.info.get("GL_RENDERER", ""):
            return
        sources = sum(1 for l in scene.lights if not isinstance(l, _light.AmbientLight))
        n = loop_iterations(scene.surfaces)  # the camera ray's and each light's visibility loop (meshes: their triangles)
        worst = n * (1 + sources) + sources * (float(np.linalg.norm(scene.volume.extent)) / shadow_step / 4 + 2)
        if worst > self.LOOP_LIMIT:
            raise VolkitError(f"the surfaces' shadow rays need up to ~{worst:.0f} loop iterations per pixel, more than "
                              f"llvmpipe's {self.LOOP_LIMIT}; use a larger shadow_step, fewer mesh triangles or backend='cpu'")

    @staticmethod
    def surface_uniforms(scene):
        """Uniform values of the VOLKIT_SURFACES block (surfaces.glsl): planes, spheres and meshes with their BRDFs.

        A mesh's triangles are the ``u_mesh`` texture (:meth:`mesh_texture`); here its box and its rows."""
        surfaces = tuple(scene.surfaces)
        if len(surfaces) > 8:
            raise VolkitError(f"the GPU renderer takes at most 8 surfaces, the scene has {len(surfaces)}")
        _, spans = pack_triangles(surfaces)  # refuses more than MAX_TRIANGLES triangles
        pad = 8 - len(surfaces)
        kinds = [0 if isinstance(s, Plane) else 2 if isinstance(s, Mesh) else 1 for s in surfaces] + [0] * pad
        a = [tuple(s.point) if isinstance(s, Plane) else span[2] if isinstance(s, Mesh) else tuple(s.center)
             for s, span in zip(surfaces, spans)] + [(0.0, 0.0, 0.0)] * pad
        b = [tuple(s.normal) + (0.0,) if isinstance(s, Plane) else span[3] + (0.0,) if isinstance(s, Mesh)
             else (s.radius, 0.0, 0.0, 0.0) for s, span in zip(surfaces, spans)]
        albedo = [tuple(s.material.albedo) for s in surfaces] + [(0.0, 0.0, 0.0)] * pad
        spec = [tuple(getattr(s.material, "specular", (0.0, 0.0, 0.0))) for s in surfaces] + [(0.0, 0.0, 0.0)] * pad
        shine = [float(getattr(s.material, "shininess", 1.0)) for s in surfaces] + [1.0] * pad
        return {"u_n_surfaces": len(surfaces), "u_surf_kind": kinds, "u_surf_a": a, "u_surf_b": b + [(0.0,) * 4] * pad,
                "u_surf_albedo": albedo, "u_surf_spec": spec, "u_surf_shine": shine,
                "u_surf_tris": [span[:2] for span in spans] + [(0, 0)] * pad, "u_surf_iters": loop_iterations(surfaces)}

    def mesh_texture(self, surfaces):
        """The scene's mesh triangles as a (6, F) float texture (:func:`volkit.gpu._meshes.pack_triangles`), cached."""
        meshes = tuple(s for s in surfaces if isinstance(s, Mesh))
        key = ("mesh",) + tuple(id(m) for m in meshes)
        hit = self.tables.get(key, meshes)
        if hit is not None:
            return hit
        rows, _ = pack_triangles(meshes)
        tex = self.ctx.texture((rows.shape[1], len(rows)), 4, rows.tobytes(), dtype="f4")
        import moderngl

        tex.filter = (moderngl.NEAREST, moderngl.NEAREST)
        return self.tables.put(key, tex, meshes)

    def projector_texture(self, light):
        """A projective light's texture as an RGBA float texture (row 0 the top of the picture), or a 1 x 1 black one."""
        tex_data = np.zeros((1, 1, 3)) if light is None else light.texture
        key = ("projector", id(light))
        hit = self.tables.get(key, () if light is None else (light,))
        if hit is not None:
            return hit
        h, w = tex_data.shape[:2]
        rgba = np.concatenate([tex_data, np.zeros((h, w, 1))], axis=-1).astype(np.float32)
        tex = self.ctx.texture((w, h), 4, np.ascontiguousarray(rgba).tobytes(), dtype="f4")
        import moderngl

        tex.filter = (moderngl.NEAREST, moderngl.NEAREST)
        return self.tables.put(key, tex, () if light is None else (light,))

    @staticmethod
    def shading(shading, row, classify):
        """The render's gradient shading (:func:`volkit._render.resolve_shading`), refused where the GPU cannot shade.

        Parameters
        ----------
        shading : None, "phong" or a volkit.shade.Phong value
        row : GPUMarcher
        classify : str

        Returns
        -------
        volkit.shade.Phong or None
        """
        shading = resolve_shading(shading)
        if shading is not None and registry.kind_of(shading) != "phong":
            raise VolkitError("a Python shading stage runs on the CPU only; the GPU shades with shading='phong' "
                              "(volkit.shade.Phong) or use backend='cpu'")
        if shading is not None and (row.lights in ("ignored", "own") or row.value):
            raise VolkitError(f"march={row.name!r} does not shade samples; gradient shading takes a compositing marcher "
                              "(front_to_back, trapezoid, adaptive, ...)")
        if shading is not None and classify not in ("post", "pre", "post2d"):
            raise VolkitError(f"gradient shading on the GPU takes classify='post', 'pre' or 'post2d', not {classify!r}")
        return shading

    def phong_inputs(self, scene, phong, volume_format):
        """Uniforms and the gradient texture of shade_phong.glsl (VOLKIT_PHONG).

        The gradient of the volume the GPU samples (:func:`quantize`), so the CPU twin
        (:func:`volkit.gpu.cpu_twin`) shades with the same normals.

        Returns
        -------
        values, textures : dict
        """
        volume = scene.volume
        tex = self.gradient_texture(volume, volume_format)
        lo, hi = volume.range  # the lights are lights.glsl's (light_inputs): point, directional, spot, projective
        values = {"u_phong": (phong.ambient, phong.diffuse, phong.specular, phong.shininess),
                  "u_phong_floor": phong.floor * max(hi - lo, 1e-300) / float(volume.spacing.min())}
        return values, {"u_gradient": tex}

    @staticmethod
    def clipping(clip, row, reconstruct) -> tuple:
        """The render's clipping planes (:func:`volkit.clip.clip_planes`), refused where the GPU cannot clip.

        Parameters
        ----------
        clip : as for :func:`volkit.gpu.render`
        row : GPUMarcher
        reconstruct : str

        Returns
        -------
        tuple of volkit.clip.ClipPlane
        """
        planes = _clip.clip_planes(clip)
        if planes and reconstruct == "nearest":  # snap_nearest.glsl re-derives the box interval in double precision
            raise VolkitError("clipping planes on the GPU take trilinear or catmull_rom reconstruction, not 'nearest' "
                              "(use backend='cpu')")
        return planes

    def skipping(self, row, scene, skip_empty, reconstruct, classify, volume_format, slots, lit):
        """Whether empty-space skipping is on: shipped stages, a row that allows it, enough empty bricks.

        Parameters
        ----------
        row : GPUMarcher
        scene : volkit.Scene
        skip_empty : bool or None
            As for :func:`volkit.gpu.render` (None: only where at least 20% of the bricks are empty).
        reconstruct, classify, volume_format : str
        slots : dict or None
        lit : bool

        Returns
        -------
        tuple or None
            ``(occupancy texture, bricks per axis)`` when skipping, else None.
        """
        custom = set(user_snippets(slots))
        if skip_empty is None and row.skip_empty == "always":  # a marcher that asks for skipping (accel.skip_empty)
            skip_empty = True
        if (skip_empty is False or not row.skip_empty or reconstruct not in ("nearest", "trilinear")
                or classify not in ("post", "pre") or custom & set(_SKIP_SLOTS) or lit):  # bricks bound 1D tables
            return None
        occ, bricks, empty = self.occupancy_texture(scene.volume, scene.transfer, classify, volume_format)
        # "auto" (None): skip only where it pays; the occupancy fetch costs each sample a texture read
        return (occ, bricks) if skip_empty is True or empty >= SKIP_MIN_EMPTY else None

    def inputs(self, prog, scene, width, height, step, threshold, seed, volume_format, skip):
        """The uniforms and textures every marcher reads (the template's), for this program.

        ``skip`` is what :meth:`skipping` returned.

        Returns
        -------
        values : dict
            Uniform name -> value.
        textures : dict
            Uniform name -> texture.
        """
        volume, camera, transfer = scene.volume, scene.camera, scene.transfer
        lo, scale = (0.0, 1.0) if VOLUME_FORMATS[volume_format][1] is None else _value_scale(volume)
        # only what the program reads (trilinear reads the scalar volume through the quad texture alone)
        textures = {name: make(self, scene, volume_format) for name, make in SAMPLERS.items() if name in prog}
        bound = (tuple(emission_bound(quantize(volume, volume_format), self.tabulated(transfer)))
                 if "u_emission_max" in prog else (0.0, 0.0, 0.0))  # classify_pre.glsl's cap, the CPU's
        bricks = (1, 1, 1)
        if skip is not None:  # (occupancy texture, bricks) of skipping()
            textures["u_occupancy"], bricks = skip[0], tuple(int(b) for b in skip[1])
        lower, upper = volume.bounds
        hy = float(camera.half_extent)
        hx = hy * (width / height)
        values = {
            "u_shape": tuple(int(n) for n in volume.shape),
            "u_origin": tuple(volume.origin), "u_inv_spacing": tuple(1.0 / volume.spacing),
            "u_lower": tuple(lower), "u_upper": tuple(upper),
            "u_value_offset": lo, "u_value_scale": scale,
            "u_domain": tuple(transfer.domain), "u_table_size": TABLE_SIZE,
            "u_table_scale": (TABLE_SIZE - 1) / (transfer.domain[1] - transfer.domain[0]),
            "u_inv_shape": tuple(1.0 / np.asarray(volume.shape, dtype=np.float64)),
            "u_eye": tuple(camera.eye), "u_forward": tuple(camera.forward), "u_right": tuple(camera.right),
            "u_up": tuple(camera.true_up), "u_half": (hx, hy), "u_ortho": int(camera.projection == "orthographic"),
            "u_size": (width, height), "u_step": step, "u_threshold": threshold, "u_emission_max": bound,
            "u_background": tuple(scene.background), "u_brick": BRICK,
            "u_bricks": bricks, "u_use_jitter": int(seed is not None),
            "u_seed": 0 if seed is None else seed % 2**32,
            # double-precision twins for the exact nearest-neighbour decision
            "u_eye_d": tuple(camera.eye), "u_forward_d": tuple(camera.forward), "u_right_d": tuple(camera.right),
            "u_up_d": tuple(camera.true_up), "u_half_d": (hx, hy), "u_lower_d": tuple(lower), "u_upper_d": tuple(upper),
            "u_origin_d": tuple(volume.origin), "u_spacing_d": tuple(volume.spacing), "u_step_d": step,
        }
        if "u_transfer2d" in prog:  # classify_post2d.glsl's table
            values.update(self.table2d_uniforms(transfer))
        return values, textures

    def check_budgets(self, row, scene, width, height, step, shadow_step=None):
        """Refuse renders that llvmpipe's loop cap could cut short: the row's camera loop, the lit shadow loop.

        Parameters
        ----------
        row : GPUMarcher
        scene : volkit.Scene
        width, height : int
        step : float
        shadow_step : float or None
            The shadow rays' step of a lit render (None: unlit).
        """
        if shadow_step is not None and row.lights == "medium":  # the lit marcher: optically thick steps?
            _light.warn_thick_steps(_thickest(scene), step, shadow_step, stacklevel=5)
        if "llvmpipe" not in self.ctx.info.get("GL_RENDERER", ""):
            return
        if row.budget is not None:
            row.budget(scene, step)
        if shadow_step is not None:
            self.check_loop_budget(scene, width, height, step, shadow_step)

    def draw(self, prog, vao, values, textures, width, height, second, third=False):
        """Set the uniforms, bind the textures, draw the full-screen triangle and read the targets back.

        Returns
        -------
        radiance : ndarray (height, width, 4) float32
            Rows from the top: (L.r, L.g, L.b, T).
        second : ndarray (height, width, 4) float32 or None
            The second target (diagnostics or moments), when ``second``.
        third : ndarray (height, width, 4) float32 or None
            An RGB extinction's transmittance per channel (``third``; ``second`` is then read too).
        """
        second = bool(second) or bool(third)
        fbo = self.target(width, height, second, bool(third))
        for name, value in values.items():
            if name in prog:
                prog[name].value = value
        for unit, (name, tex) in enumerate(textures.items()):
            if name in prog:
                tex.use(location=unit)
                prog[name].value = unit
        fbo[0].use()
        fbo[0].viewport = (0, 0, width, height)
        import moderngl

        vao.render(mode=moderngl.TRIANGLES, vertices=3)
        self.ctx.finish()

        def read(attachment):
            data = fbo[0].read(components=4, attachment=attachment, dtype="f4")
            return np.frombuffer(data, dtype=np.float32).reshape(height, width, 4)[::-1]

        return read(0), (read(1) if second else None), (read(2) if third else None)


def _light_row(light):
    """One light's uniforms in lights.glsl: (kind, vec, rgb, axis, right, up, cone); zeros for None (padding)."""
    zero = (0.0, 0.0, 0.0)
    if light is None:
        return 0, zero, zero, zero, zero, zero, (0.0,) * 4
    if isinstance(light, _light.DirectionalLight):
        return 1, tuple(light.direction), tuple(light.irradiance), zero, zero, zero, (0.0,) * 4
    if isinstance(light, _light.SpotLight):
        co, ci = light.cos_cone
        return 2, tuple(light.position), tuple(light.intensity), tuple(light.direction), zero, zero, (co, ci, 0.0, 0.0)
    if isinstance(light, _light.ProjectiveLight):
        fwd, right, up = light.frame
        tx, ty = light.tan_half
        return 3, tuple(light.position), tuple(light.intensity), tuple(fwd), tuple(right), tuple(up), (0.0, 0.0, tx, ty)
    if isinstance(light, _light.PointLight):
        return 0, tuple(light.position), tuple(light.intensity), zero, zero, zero, (0.0,) * 4
    raise VolkitError(f"the GPU renderer has no twin of the light {type(light).__name__}; use backend='cpu'")


def _options(scene, step, threshold, seed, volume_format, classify="post", table=None):
    """The CPU's validation of the shared options (step, threshold, seed) and the texture format.

    The default step follows the transfer function the GPU renders, its table (``table``): the CPU twin's."""
    step = resolve_step(scene, step, classify, table)
    threshold = check_threshold(threshold)
    if seed is not None:
        seed = check_seed(seed)
    if volume_format not in VOLUME_FORMATS:
        raise VolkitError(f"unknown volume_format {volume_format!r}; choose one of {sorted(VOLUME_FORMATS)}")
    if scene.volume.channels != 1:
        raise VolkitError(f"the GPU renderer needs a scalar volume, got {scene.volume.channels} channels")
    return step, threshold, seed


def _clip_uniforms(planes):
    """Uniforms of clip_planes.glsl (VOLKIT_CLIP): the planes, padded to the shader's array size."""
    if not planes:
        return {}, {}
    pad = _clip.MAX_PLANES - len(planes)
    return {"u_n_clip": len(planes), "u_clip_normal": [p.normal for p in planes] + [(0.0, 0.0, 0.0)] * pad,
            "u_clip_offset": [p.offset for p in planes] + [0.0] * pad}, {}


def _label(value):
    return getattr(value, "__name__", value)


def _radiance(rad):
    L = rad[..., :3].astype(np.float64)
    T = rad[..., 3].astype(np.float64)
    if not (np.all(np.isfinite(L)) and np.all(np.isfinite(T))):
        bad = int(np.count_nonzero(~np.isfinite(L).all(axis=-1) | ~np.isfinite(T)))
        raise VolkitError(f"GPU render produced {bad} non-finite pixel(s); a shader slot returned NaN or inf")
    return L, T


def _diagnostics(diag):
    """(samples, depth, terminated, evaluated) from the second target."""
    return (diag[..., 0].astype(np.int64), diag[..., 1].astype(np.float64), diag[..., 2] > 0.5,
            int(diag[..., 3].astype(np.int64).sum()))


def _image(rad, diag, row, params, diagnostics, post_fn, info, transmittance=None) -> Image:
    """The Image of the read-back targets (``info`` completed with what they hold); ``transmittance``: T per channel."""
    L, T = _radiance(rad)
    if transmittance is not None:  # an RGB extinction (extinction_rgb.glsl): (height, width, 3)
        T = np.asarray(transmittance[..., :3], dtype=np.float64)
        if not np.all(np.isfinite(T)):
            raise VolkitError("GPU render produced non-finite transmittance; a shader slot returned NaN or inf")
    height, width = T.shape[:2]
    if row.moments:  # the path tracer: the alpha channel counts the samples each pixel completed
        samples, depth, terminated, evaluated = _no_diagnostics(height, width)
        info.update(_path_info(L, diag, params), done=T.astype(np.int64), backend="gpu-montecarlo", diagnostics=False)
        T = np.ones_like(T)
    else:
        samples, depth, terminated, evaluated = _diagnostics(diag) if diagnostics else _no_diagnostics(height, width)
        info.update(diagnostics=diagnostics)
    value = None
    if row.value:  # a projection: the third channel is the projected value, and nothing terminates
        value, terminated = np.ascontiguousarray(diag[..., 2], dtype=np.float64), np.zeros((height, width), dtype=bool)
    info.update(samples=int(samples.sum()), evaluated=evaluated, terminated=terminated)
    return Image(np.ascontiguousarray(L), np.ascontiguousarray(T), np.ascontiguousarray(samples),
                 np.ascontiguousarray(depth), post=post_fn, info=info, value=value)


def _no_diagnostics(height, width):
    return np.zeros((height, width), dtype=np.int64), np.zeros((height, width)), np.zeros((height, width), dtype=bool), 0


def _path_info(L, diag, path):
    """One path-tracing pass: per pixel the sums of L (first target) and L^2 (second) over the samples it completed."""
    return dict(spp=int(param(path, "spp")), max_bounces=int(param(path, "max_bounces")), seed=int(param(path, "seed")),
                sigma_max=float(param(path, "sigma_max")), sums=L, sums2=diag[..., :3].astype(np.float64),
                budget=int(param(path, "budget")),
                majorant_ratio=float(max(diag[..., 3].max(), 0.0)),  # the largest sigma_t / majorant met
                # march_path.glsl writes minus the largest |sigma_t - sigma_c| / sigma_r where it exceeds 1
                residual_ratio=float(max(-diag[..., 3].min(), 0.0)))


def _explain(log: str, origins: dict, max_lines: int = 12) -> str:
    """Rewrite compiler positions ``0:LINE(COL)`` as ``[slot NAME] line L`` (see :func:`assemble`); keep the first lines."""
    def name(m):
        line = int(m.group(2))
        return f"[{origins.get(line // 1000, '?')}] line {line % 1000}"

    lines = [ln for ln in re.sub(r"\b(\d+):(\d+)\(\d+\)", name, log).splitlines() if "error" in ln or "warning" in ln]
    more = len(lines) - max_lines
    return "\n".join(lines[:max_lines] + ([f"... ({more} more lines)"] if more > 0 else []))


_default = {"renderer": None}


def default_renderer() -> Renderer:
    """The process-wide renderer used by :func:`volkit.gpu.render` (created on first use)."""
    if _default["renderer"] is None:
        _default["renderer"] = Renderer()
    return _default["renderer"]


def release():
    """Release the default renderer's GL objects (textures, programs, framebuffers)."""
    r, _default["renderer"] = _default["renderer"], None
    if r is not None:
        r.release()
