"""The GPU twin of :func:`volkit.splat.render`: footprints and sheet compositing in OpenGL.

The object-order part (which voxels, where they project, their opacity and
footprint size) is :func:`volkit.splat.sheets`, shared with the CPU. Per
sheet, every splat is one instanced quad over its footprint window
(``glsl/splat_vert.glsl``); the fragment shader evaluates the Gaussian
footprint and the sheet buffer (float32) sums them with additive blending
(``splat_frag.glsl``). Then a full-screen pass composites the sheet under the
image so far with the blend factors (ONE_MINUS_DST_ALPHA, ONE)
(``splat_under.glsl``), the front-to-back "under" operator.
"""

from __future__ import annotations

import time

import numpy as np

import volkit.post as _post
import volkit.splat as _cpu
from .._errors import VolkitError
from .._scene import Image
from ._renderer import default_renderer

__all__ = ["splat"]


def splat(scene, width=128, height=128, *, footprint=None):
    """Splat ``scene`` on the GPU; the same arguments and result as :func:`volkit.splat.render` (``backend="gpu"``)."""
    import moderngl

    footprint = _cpu.FOOTPRINT_SIGMA if footprint is None else float(footprint)
    if not footprint > 0:
        raise VolkitError(f"footprint must be a positive number of projected voxel spacings, got {footprint!r}")
    width, height = _cpu._check(scene, width, height)
    renderer = default_renderer()
    ctx = renderer.ctx
    t0 = time.perf_counter()
    with ctx:
        prog = renderer.shader_program("splat_vert.glsl", "splat_frag.glsl")
        under = renderer.shader_program("fullscreen_vert.glsl", "splat_under.glsl")
        sheet_tex = ctx.texture((width, height), 4, dtype="f4")
        image_tex = ctx.texture((width, height), 4, dtype="f4")
        sheet_fbo = ctx.framebuffer(color_attachments=[sheet_tex])
        image_fbo = ctx.framebuffer(color_attachments=[image_tex])
        quad = ctx.buffer(np.array([-1, -1, 1, -1, -1, 1, 1, 1], dtype="f4").tobytes())
        objects = [sheet_tex, image_tex, sheet_fbo, image_fbo, quad]
        under_vao = ctx.vertex_array(under, [])
        objects.append(under_vao)
        prog["u_size"].value = (width, height)
        prog["u_norm"].value = 1.0 / (2 * np.pi * footprint * footprint)
        image_fbo.use()
        image_fbo.clear(0.0, 0.0, 0.0, 0.0)
        splats = 0
        try:
            ctx.enable(moderngl.BLEND)
            for x, y, s, r, alpha, rgb in _cpu.sheets(scene, width, height, footprint):
                inst = np.column_stack([x, y, s, np.full(len(x), float(r)), alpha, rgb]).astype("f4")
                ibuf = ctx.buffer(inst.tobytes())
                vao = ctx.vertex_array(prog, [(quad, "2f", "in_corner"),
                                              (ibuf, "2f 1f 1f 1f 3f/i", "in_center", "in_sigma", "in_radius", "in_alpha", "in_rgb")])
                sheet_fbo.use()
                sheet_fbo.clear(0.0, 0.0, 0.0, 0.0)
                ctx.blend_func = moderngl.ONE, moderngl.ONE
                vao.render(moderngl.TRIANGLE_STRIP, instances=len(x))
                image_fbo.use()
                ctx.blend_func = moderngl.ONE_MINUS_DST_ALPHA, moderngl.ONE
                sheet_tex.use(0)
                under["u_sheet"].value = 0
                under_vao.render(moderngl.TRIANGLES, vertices=3)
                vao.release()
                ibuf.release()
                splats += len(x)
            ctx.finish()
            out = np.frombuffer(image_fbo.read(components=4, dtype="f4"), dtype=np.float32).reshape(height, width, 4)[::-1]
        finally:
            ctx.disable(moderngl.BLEND)
            ctx.blend_func = moderngl.SRC_ALPHA, moderngl.ONE_MINUS_SRC_ALPHA
            for obj in objects:
                obj.release()
    L = out[..., :3].astype(np.float64)
    T = 1.0 - out[..., 3].astype(np.float64)
    L = L + T[..., None] * np.asarray(scene.background)
    zeros = np.zeros((height, width))
    axis = int(np.argmax(np.abs(scene.camera.forward)))
    info = dict(backend="gpu-splatting", seconds=time.perf_counter() - t0, splats=splats, axis=axis,
                renderer=ctx.info.get("GL_RENDERER", "?"))
    return Image(L, T, zeros.astype(np.int64), zeros, post=_post.default, info=info)
