"""Label (segmentation) volumes: one colour and extinction per label (TransferFunction.labels), nearest reconstruction."""

import numpy as np
import pytest

import volkit
from volkit import Camera, Scene, TransferFunction, Volume, VolkitError

RED, BLUE = np.array([1.0, 0.1, 0.0]), np.array([0.0, 0.2, 1.0])


def _blocks():
    """Labels along x (nodes x = 0 .. 7, spacing 1): 0 0 1 1 1 2 2 0, constant in y and z."""
    labels = np.array([0, 0, 1, 1, 1, 2, 2, 0], dtype=float)
    vol = Volume(np.broadcast_to(labels[:, None, None], (8, 4, 4)).copy())
    tf = TransferFunction.labels([[0.5, 0.5, 0.5], RED, BLUE], [0.0, 0.4, 0.7])
    cam = Camera(eye=(-10, 1.5, 1.5), target=(3.5, 1.5, 1.5), projection="orthographic", ortho_height=1.0)
    return Scene(vol, tf, cam, background=(0.05, 0.05, 0.05))


def test_every_label_reads_its_own_entry():
    tf = TransferFunction.labels(np.eye(3)[[0, 1, 2, 0]], [0.0, 1.0, 2.0, 3.0])
    for t in (tf, tf.tabulate(256)):  # and the GPU's table
        s, e = t(np.arange(4.0))
        assert np.array_equal(s, [0.0, 1.0, 2.0, 3.0]) and np.array_equal(e, np.eye(3)[[0, 1, 2, 0]])
    with pytest.raises(VolkitError, match=r"\(K, 3\)"):
        TransferFunction.labels([[1, 0, 0]], [1.0, 2.0])


def test_a_ray_through_label_blocks_matches_beers_law():
    """Nearest reconstruction puts the label boundaries at the half-integers: label 1 over x in [1.5, 4.5] (length 3),
    label 2 over [4.5, 6.5] (length 2). At the grid's step 0.5 the interval edges fall on them, so each sample sees
    one label and the march is exact: L = Lv1 (1 - e^-3 s1) + e^-3 s1 Lv2 (1 - e^-2 s2) + T background."""
    scene = _blocks()
    img = volkit.render(scene, 3, 3, reconstruct="nearest", threshold=0, progress=False)
    assert img.info["step"] == 0.5
    t1, t2 = np.exp(-3 * 0.4), np.exp(-2 * 0.7)
    expected = RED * (1 - t1) + t1 * BLUE * (1 - t2) + t1 * t2 * np.array(scene.background)
    assert np.allclose(img.radiance, expected, rtol=0, atol=1e-12)
    assert np.allclose(img.transmittance, t1 * t2, rtol=0, atol=1e-12)


def test_gpu_labels(gpu_context):
    """The GPU's nearest reconstruction and 256-entry table read the same labels: the closed form to float32."""
    from volkit import gpu

    scene = _blocks()
    img = gpu.render(scene, 3, 3, reconstruct="nearest", threshold=0)
    ref = volkit.render(gpu.cpu_twin(scene), 3, 3, reconstruct="nearest", threshold=0, progress=False)
    assert np.abs(img.radiance - ref.radiance).max() <= 1e-5  # float32 exp and products of a dozen samples
