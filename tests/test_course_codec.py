"""The grader's encoding of values sent to a sandboxed worker: a scene arrives with every field it had."""

import numpy as np
import pytest

import volkit
from volkit.scenes import load_scene

PROBE = '''import numpy as np
import volkit

COSINES = np.linspace(-1.0, 1.0, 7)


def fields(x):
    """A surface or material as plain data, nested values included."""
    return (type(x).__name__, {k: fields(v) if hasattr(v, "__dataclass_fields__") else np.asarray(v)
                               for k, v in vars(x).items()})


def describe(scene):
    """Every field of the scene as the worker sees it, as plain data."""
    tf, cam, vol = scene.transfer, scene.camera, scene.volume
    values = np.linspace(*tf.domain, 9)
    sigma, emission = tf(values)
    return {
        "name": scene.name, "background": scene.background, "options": scene.options, "lit": scene.lit,
        "lights": [(type(lt).__name__, {k: np.asarray(v) for k, v in vars(lt).items()}) for lt in scene.lights],
        "surfaces": [fields(sf) for sf in scene.surfaces],
        "phase": None if scene.phase is None else np.asarray(scene.phase(COSINES)),
        "transfer": (tf.name, tf.domain, sigma, emission, tf.scatters, tf.albedo(values)),
        "camera": (cam.eye, cam.target, cam.up, cam.fov, cam.projection, cam.ortho_height),
        "volume": (vol.data, vol.spacing, vol.origin, vol.name, vol.direction),
    }


def render(scene):
    return volkit.render(scene, 6, 5).radiance


def march_result():
    """A marcher's result with the optional fields set: a projection's values, the evaluated count."""
    from volkit.march import MarchResult

    return MarchResult(np.ones((3, 3)), np.ones(3), np.arange(3), np.zeros(3, dtype=bool), np.ones(3), evaluated=5,
                       value=np.array([0.5, -1.0, 2.0]))
'''


def describe_here(scene):
    ns = {}
    exec(PROBE, ns)
    return ns["describe"](scene), ns["render"](scene)


def same(a, b, path="scene"):
    """Field by field, exactly: the worker decodes the very numbers the test process sent."""
    if isinstance(a, dict):
        assert isinstance(b, dict) and a.keys() == b.keys(), (path, a.keys(), getattr(b, "keys", lambda: b)())
        for k in a:
            same(a[k], b[k], f"{path}.{k}")
    elif isinstance(a, (list, tuple)):
        assert isinstance(b, (list, tuple)) and len(a) == len(b), (path, a, b)
        for i, (x, y) in enumerate(zip(a, b)):
            same(x, y, f"{path}[{i}]")
    elif isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        assert np.array_equal(np.asarray(a), np.asarray(b)), path
    else:
        assert a == b, (path, a, b)


@pytest.fixture(scope="module")
def worker(tmp_path_factory):
    from volkit.course.sandbox import SandboxPool

    folder = tmp_path_factory.mktemp("probe")
    (folder / "probe.py").write_text(PROBE)
    pool = SandboxPool(time_limit=60)
    yield pool.proxy("probe", folder / "probe.py")
    pool.close()


@pytest.mark.slow
@pytest.mark.parametrize("name", volkit.scene_names())
def test_every_preset_reaches_the_worker_unchanged(worker, name):
    scene = load_scene(name)
    want, image = describe_here(scene)
    got = worker.call("describe", (scene,), {})
    same(want, got)
    # and renders alike: the same numbers through the same code; only the worker's single BLAS thread (the test
    # process may use several) can reorder a sum, which moves a result by a few units of float64 rounding
    np.testing.assert_allclose(worker.call("render", (scene,), {}), image, rtol=1e-12, atol=1e-15)


def test_a_lit_preset_keeps_its_lights_phase_and_options(worker):
    """The case that was lost: ``smoke_lit`` arrived with no lights, no phase, no options and ``lit=False``."""
    scene = load_scene("smoke_lit")
    assert scene.lit and scene.lights and scene.phase is not None and scene.options
    got = worker.call("describe", (scene,), {})
    assert got["lit"] and len(got["lights"]) == len(scene.lights) and got["phase"] is not None and got["options"]


def test_an_oblique_volume_keeps_its_direction(worker):
    """A rotated grid used to arrive axis-aligned (only data, spacing, origin and name were sent), so a student's
    stage would have been graded on other world positions without a word."""
    c, s_ = np.cos(0.3), np.sin(0.3)
    rot = np.array([[c, -s_, 0.0], [s_, c, 0.0], [0.0, 0.0, 1.0]])
    data = np.random.default_rng(4).random((5, 6, 7))
    vol = volkit.Volume(data, spacing=(0.5, 0.4, 0.3), origin=(-1.0, -1.2, -0.9), direction=rot)
    scene = volkit.Scene(vol, volkit.TransferFunction.preset("ramp", domain=(0.0, 1.0)),
                         volkit.Camera(eye=(0.2, -4.0, 0.3), target=(0.0, 0.0, 0.0), up=(0.0, 0.0, 1.0)))
    want, image = describe_here(scene)
    got = worker.call("describe", (scene,), {})
    same(want, got)
    assert np.array_equal(got["volume"][4], rot)
    np.testing.assert_allclose(worker.call("render", (scene,), {}), image, rtol=1e-12, atol=1e-15)


def test_surfaces_and_the_spot_and_projective_lights_reach_the_worker(worker):
    """Issue 12: a scene's opaque surfaces (with their BRDFs) and the anisotropic lights arrive field by field, and the
    worker renders the same image (a surface lost in the codec would change the pixels that see it)."""
    from volkit import light as Lt, surface as S

    scene = volkit.load_scene("smoke_lit")
    texture = np.random.default_rng(5).random((3, 4, 3))
    scene = volkit.Scene(scene.volume, scene.transfer, scene.camera, lights=(
        Lt.SpotLight((0.2, -0.3, 2.0), (0.0, 0.1, -1.0), (9.0, 8.0, 7.0), 12.0, 25.0),
        Lt.ProjectiveLight((-1.0, 1.0, 2.0), (0.0, 0.0, 0.0), texture, up=(0.0, 0.0, 1.0), fov=40.0, intensity=3.0)),
        surfaces=(S.Plane((0.0, 0.0, -0.9), (0.0, 0.1, 1.0), S.Lambert((0.6, 0.5, 0.4))),
                  S.Sphere((0.3, -0.2, -0.5), 0.3, S.BlinnPhong(0.5, 0.2, 16.0)),
                  S.Mesh([[0.0, 0.0, -0.8], [0.5, 0.0, -0.8], [0.0, 0.5, -0.6]], [[0, 1, 2]])))
    want, image = describe_here(scene)
    got = worker.call("describe", (scene,), {})
    same(want, got)
    assert [name for name, _ in got["surfaces"]] == ["Plane", "Sphere", "Mesh"] and len(got["lights"]) == 2
    np.testing.assert_allclose(worker.call("render", (scene,), {}), image, rtol=1e-12, atol=1e-15)


def test_a_march_result_keeps_its_projected_values(worker):
    """Exercise 20's marcher returns MarchResult.value (Image.value of a projection); the codec sent only the
    compositing fields, so the grader's render got value None and failed a correct solution."""
    got = worker.call("march_result", (), {})
    assert np.array_equal(got.value, [0.5, -1.0, 2.0]) and got.evaluated == 5
