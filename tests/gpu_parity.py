"""The GPU renderer's parity bounds against its CPU twin (docs/ARCHITECTURE.md), derived once for every test file.

The CPU reference is rendered from :func:`volkit.gpu.cpu_twin` (the scene with ``transfer.tabulate(256)``, what
the GPU's lookup table computes), so the two renderers compute the same function of the same samples. Bounds on
radiance in [0, 1], with why they hold:

* float32 rounding: each sample's contribution T (1 - b) Lv is computed with relative error of a few float32
  ulps (~1e-6), and the ~130 samples of a ray sum to at most 1, so rounding alone stays below ~1e-5 per pixel;
* early termination: where T lands within rounding of the threshold, one renderer may stop a sample earlier than
  the other. What the other then adds is at most T * max(Lv, background) <= threshold * 1 = 1e-3.

Hence max <= 2e-3 per pixel. Such ties touch a handful of pixels at most, so the mean over the image stays far
below 1e-4. Test modules import it as ``from gpu_parity import ...`` (pytest's default import mode puts the
tests folder on ``sys.path``).
"""

import numpy as np

MAX_TOL = 2e-3
MEAN_TOL = 1e-4


def assert_gpu_parity(got, cpu):
    """Assert the GPU's ``got`` within the parity bounds of the CPU twin's ``cpu`` (arrays of one shape):
    ``max |got - cpu| <= MAX_TOL`` and its mean ``<= MEAN_TOL``; the failure message gives both."""
    d = np.abs(np.asarray(got) - np.asarray(cpu))
    assert d.max() <= MAX_TOL and d.mean() <= MEAN_TOL, (d.max(), d.mean())
