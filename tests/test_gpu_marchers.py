"""The GPU dispatch table (volkit.gpu._marchers.MARCHERS): one row and one .glsl file per marcher.

A new marcher is one GLSL file and one row: the test-only maximum intensity projection
below is registered in the table and renders, while the template and the renderer stay
as shipped. GPU tests fail (never skip) without an OpenGL context; deselect knowingly
with -m "not gpu".
"""

import importlib
import re

import numpy as np
import pytest

import volkit
from volkit import accel as A
from volkit import gpu
from volkit import light as Lt
from volkit.gpu import _marchers
from volkit.gpu._marchers import MARCHERS, GPUMarcher
from volkit.march import intersect_box, interval_edges

from gpu_parity import assert_gpu_parity

# A ray marcher with its own loop (raymarch.glsl's contract: VOLKIT_MARCH_RAY and march_ray):
# the largest reconstructed value at the unjittered interval midpoints of volkit.march.
MIP = """// test-only: maximum intensity projection of the reconstructed value.
// CPU twin: the brute-force maximum in test_gpu_marchers.py.
#define VOLKIT_MARCH_RAY 1
void march_ray(int px, int py, vec3 o, vec3 d, float t_enter, float t_exit, out vec4 radiance, out vec4 diag) {
    float chord = t_exit - t_enter;
    int n = interval_count(chord, 0.0);
    vec3 dg = d * u_inv_spacing;
    vec3 g_enter = (o + t_enter * d - u_origin) * u_inv_spacing;
    float m = 0.0;
    for (int k = 0; k < n; ++k) {
        float s = min(float(k) * u_step, chord);
        float e = (k + 1 == n) ? chord : min(float(k + 1) * u_step, chord);
        float value, sigma_t;
        vec3 Lv;
        classify(g_enter + (s + 0.5 * (e - s)) * dg, value, sigma_t, Lv);
        m = max(m, value);
    }
    radiance = vec4(vec3(m), 1.0);
    diag = vec4(float(n), t_exit, 0.0, float(n));
}
"""


def _cpu_mip(scene, width, height, step):
    """The maximum of trilinear values at the midpoints of volkit.march's intervals, ray by ray."""
    o, d = scene.camera.rays(width, height)
    o, d = o.reshape(-1, 3), d.reshape(-1, 3)
    te, tx = intersect_box(o, d, *scene.volume.bounds)
    out = np.zeros(len(o))
    for i in range(len(o)):
        edges = interval_edges(te[i], tx[i], step)
        if len(edges) < 2:
            continue
        mid = 0.5 * (edges[:-1] + edges[1:])
        out[i] = volkit.reconstruct.trilinear(scene.volume, o[i] + mid[:, None] * d[i]).max()
    return out.reshape(height, width)


@pytest.mark.gpu
def test_a_new_marcher_is_one_glsl_file_and_one_table_row(gpu_context, tmp_path, monkeypatch):
    scene = volkit.load_scene("blobs")
    template = gpu.glsl("raymarch.glsl")
    with pytest.raises(volkit.VolkitError, match="unknown marcher 'test_mip'"):
        gpu.render(scene, 8, 8, march="test_mip")
    path = tmp_path / "march_test_mip.glsl"
    path.write_text(MIP)
    monkeypatch.setitem(MARCHERS, "test_mip", GPUMarcher("test_mip", path, "test_gpu_marchers._cpu_mip"))
    r = gpu.Renderer()
    try:
        img = r.render(scene, 24, 20, march="test_mip")
    finally:
        r.release()
    assert gpu.glsl("raymarch.glsl") == template  # the template is as shipped
    assert img.info["march"] == "test_mip"
    ref = _cpu_mip(scene, 24, 20, img.info["step"])
    assert ref.max() > 0.5  # the blobs are seen
    # float32 sample positions are off by ~1e-5 voxel (grid-sized offsets from the entry point), which
    # moves a trilinear value by at most that times the largest neighbour difference D; the lerps
    # round by a few ulps of 1. The maximum of such values moves by no more than each of them.
    data = scene.volume.data
    D = max(np.abs(np.diff(data, axis=a)).max() for a in range(3))
    tol = 1e-4 * D + 1e-6
    assert np.abs(img.radiance[..., 0] - ref).max() <= tol, np.abs(img.radiance[..., 0] - ref).max()
    assert np.array_equal(img.samples, volkit.march.interval_count(
        *intersect_box(*(a.reshape(-1, 3) for a in scene.camera.rays(24, 20)), *scene.volume.bounds),
        img.info["step"]).reshape(20, 24))


def _twin(address):
    module, _, attr = address.rpartition(".")
    return getattr(importlib.import_module(module), attr)


def test_every_row_names_its_glsl_file_and_cpu_twin():
    """Each row's file is shipped, says in its header which Python function it mirrors, and that function exists."""
    for name, row in MARCHERS.items():
        assert row.name == name
        src = gpu.glsl("skip_empty.glsl" if row.skip_empty == "always" else row.glsl)  # skipping's twin: its file
        header = "\n".join(line for line in src.splitlines()[:8] if line.startswith("//"))
        assert f"CPU twin: {row.cpu_twin}" in header, (row.glsl, header)
        assert callable(_twin(row.cpu_twin))


def test_glsl_headers_name_callable_cpu_twins():
    """Every 'CPU twin:' line of a shipped file names Python functions that exist."""
    for name in gpu.glsl_files():
        for line in gpu.glsl(name).splitlines():
            if line.startswith("// CPU twin:"):
                for address in re.findall(r"volkit(?:\.\w+)+", line):
                    assert callable(_twin(address)), (name, address)
    for name in gpu.glsl_files():
        slot = name.startswith(("march_", "reconstruct_", "classify_", "composite_", "terminate_", "jitter_"))
        if (slot and name != "reconstruct_hardware.glsl") or name in ("lights.glsl", "skip_empty.glsl", "snap_nearest.glsl",
                                                                     "intersect_box.glsl"):
            assert "// CPU twin: volkit." in gpu.glsl(name), name


def test_the_template_has_no_branch_per_marcher():
    """Marchers are chosen by the table's file in the march slot, not by preprocessor branches."""
    for name in gpu.glsl_files():
        assert "VOLKIT_MARCH ==" not in gpu.glsl(name) and "VOLKIT_MARCH !=" not in gpu.glsl(name), name
    assert "//@slot march" in gpu.glsl("raymarch.glsl")
    assert sorted(gpu.MARCH_RULES) == sorted(_marchers.string_marchers())


def test_shader_sources_per_marcher_are_their_files():
    """The assembled source of each row holds its own file and none of the other marchers' files, but those its own
    file includes (march_iso_medium.glsl marches the medium with the midpoint rule's hooks)."""
    snippets = gpu.Renderer.snippets()
    own = {name: row.glsl for name, row in MARCHERS.items()}
    for name, row in MARCHERS.items():
        src, origins = gpu.assemble(snippets, row)
        assert any(row.glsl in label for label in origins.values()), (name, origins)
        included = set(re.findall(r"^//@include ([\w.]+)", gpu.glsl(row.glsl), re.M))
        others = {f for n, f in own.items() if n != name} - included
        assert not others & {label.split(" ")[0] for label in origins.values()} - {row.glsl}, (name, origins)


@pytest.fixture(scope="module")
def lit_cube():
    n = 25
    g = np.abs(np.linspace(-1, 1, n))
    inside = (g[:, None, None] <= 0.5) & (g[None, :, None] <= 0.5) & (g[None, None, :] <= 0.5)
    vol = volkit.Volume(inside.astype(float), spacing=(2.0 / (n - 1),) * 3, origin=(-1.0, -1.0, -1.0))
    tf = volkit.TransferFunction.from_points([0.0, 0.5, 1.0], [0.0, 0.0, 10.0], [[0, 0, 0]] * 3, albedo=[[0.9] * 3] * 3)
    return volkit.Scene(vol, tf, volkit.Camera.orbit(distance=4.0, azimuth=25, elevation=30),
                        lights=(Lt.DirectionalLight(direction=(0, 0, -1), irradiance=(2, 2, 2)),))


@pytest.mark.gpu
def test_bulk_integration_is_refused_on_a_lit_scene(gpu_context, lit_cube):
    """StepGrid(bulk=True) crosses a homogeneous brick with one midpoint sample: exact for Beer's law,
    not for the in-scattered light, which shadowing makes vary inside the brick. The GPU refuses it
    (naming bulk), and a lit stored-steps render without bulk is refused as unsupported, never wrong."""
    assert lit_cube.lit
    grid = A.StepGrid(gpu.cpu_twin(lit_cube), tau_max=0.05, brick=4, bulk=True)
    assert grid.bulk.any()
    bulk = A.stored_steps(grid)
    with pytest.raises(volkit.VolkitError, match="bulk"):
        gpu.render(lit_cube, 8, 8, march=bulk, threshold=0.0, step=0.02)
    plain = A.stored_steps(A.StepGrid(gpu.cpu_twin(lit_cube), tau_max=0.05, brick=4))
    with pytest.raises(volkit.VolkitError, match="GPU lighting supports"):
        gpu.render(lit_cube, 8, 8, march=plain, threshold=0.0, step=0.02)
    # unlit, the same bulk grid renders (tests/test_gpu_accel.py checks it against the CPU)
    unlit = volkit.Scene(lit_cube.volume, lit_cube.transfer, lit_cube.camera)
    assert gpu.render(unlit, 8, 8, march=bulk, threshold=0.0, step=0.02).info["march"] == "stored_steps"


def test_the_table_and_the_registry_name_the_same_files():
    """Each registry marcher with a GLSL twin has its row, and the row's file is the registry's."""
    from volkit import registry

    for entry in registry.entries("march"):
        if entry.glsl is None:
            continue
        row = MARCHERS[entry.name]
        # skip_empty: the midpoint rule with skip_empty.glsl switched on
        assert row.glsl == entry.glsl or (row.skip_empty == "always" and entry.glsl == "skip_empty.glsl"), entry
    named = set(registry.names("march"))
    # rows a classification brings (classify="preintegrated" runs its own rule, _marchers.CLASSIFY_ROWS)
    brought = {row for swap in _marchers.CLASSIFY_ROWS.values() for row in swap.values()} - named
    assert set(_marchers.CLASSIFY_ROWS) <= set(registry.names("classify", gpu=True))
    for name, row in MARCHERS.items():
        assert name in named or name in brought, name  # every row is a registry marcher or one a classification brings


@pytest.mark.gpu
def test_the_skip_empty_marcher_skips_on_the_gpu(gpu_context):
    """accel.skip_empty(grid) on the GPU: front-to-back with skipping on, the CPU's image (skipping is exact:
    an empty sample adds T (1 - exp(0)) Lv = 0), fewer samples evaluated than taken."""
    vol = volkit.acquire.gaussian_blobs(shape=(40, 40, 40), centers=[[-0.4, -0.3, 0.0]], sigmas=[0.15])
    tf = volkit.TransferFunction.from_points([0.0, 0.05, 1.0], [0.0, 0.0, 12.0], [[0, 0, 0], [0.2, 0.1, 0.0], [1.0, 0.7, 0.3]])
    scene = volkit.Scene(vol, tf, volkit.Camera.orbit(distance=4.0, azimuth=30, elevation=20), background=(0.1, 0.1, 0.2))
    march = A.skip_empty(A.MacroGrid(scene))
    img = gpu.render(scene, 24, 24, march=march, seed=2)
    ref = volkit.render(gpu.cpu_twin(scene), 24, 24, march=march, seed=2)
    assert img.info["skip_empty"] and img.info["march"] == "skip_empty"
    assert img.info["evaluated"] < 0.8 * img.info["samples"]
    plain = gpu.render(scene, 24, 24, seed=2, skip_empty=False)
    assert np.array_equal(img.radiance, plain.radiance) and np.array_equal(img.samples, plain.samples)
    assert_gpu_parity(img.radiance, ref.radiance)  # tolerances of test_gpu.py (float32 rounding, termination ties)


@pytest.mark.gpu
def test_spec_values_dispatch_on_their_registry_kind(gpu_context):
    """A marcher value finds its row by its kind; a marcher the GPU has no twin of says so."""
    scene = volkit.load_scene("blobs")
    img = gpu.render(scene, 8, 8, march=A.adaptive(power=1.0, max_factor=2.0))
    assert img.info["march"] == "adaptive"
    with pytest.raises(volkit.VolkitError, match="did you mean 'trapezoid'"):
        gpu.render(scene, 8, 8, march="trapezium")
