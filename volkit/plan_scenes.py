"""Seeded scenes for checking the planner (:mod:`volkit._plan`): random blobs, fog, sharp transfer functions, thin shells, lit smoke.

Each kind is a function ``f(rng, n) -> Scene`` on an ``n^3`` grid over the box ``[-1, 1]^3``;
:func:`generated_scenes` draws ``count`` of them from one seed, the kinds in turn.
``tests/test_plan.py`` renders a few at 12x12, ``benchmarks/bench_plan.py`` many more.
"""

from __future__ import annotations

import numpy as np

from ._camera import Camera
from ._lights import AmbientLight, DirectionalLight
from ._scene import Scene
from ._transfer import TransferFunction
from ._volume import Volume
from .acquire.procedural import gaussian_blobs, grid, perlin_fog

__all__ = ["KINDS", "generated_scenes"]


def _camera(rng):
    return Camera.orbit(distance=4.2, azimuth=float(rng.uniform(0, 360)), elevation=float(rng.uniform(-30, 40)), fov=40)


def _blob_volume(rng, n, k=3):
    centers = rng.uniform(-0.5, 0.5, size=(k, 3))
    return gaussian_blobs(shape=(n, n, n), centers=centers.tolist(), sigmas=rng.uniform(0.15, 0.35, k).tolist(),
                          amplitudes=rng.uniform(0.5, 1.0, k).tolist())


def _random_blobs(rng, n=24) -> Scene:
    """Gaussian blobs under the fire transfer function, density 1-8.
"""
    tf = TransferFunction.preset("fire", density=float(rng.uniform(1.0, 8.0)))
    return Scene(_blob_volume(rng, n), tf, _camera(rng), background=(0.02, 0.02, 0.05), name="random_blobs")


def _fog(rng, n=24) -> Scene:
    """Perlin fog with a grey glow (optically thin to thick).
"""
    vol = perlin_fog(shape=(n, n, n), density=1.0, frequency=float(rng.uniform(1.0, 2.5)), octaves=3,
                     seed=int(rng.integers(0, 2**31)))
    hi = float(vol.data.max()) or 1.0
    sigma = float(rng.uniform(0.5, 3.0))
    tf = TransferFunction.from_points([0.0, hi], [0.0, sigma], [[0, 0, 0], [0.6, 0.7, 0.9]], name="fog")
    return Scene(vol, tf, _camera(rng), background=(0.05, 0.05, 0.08), name="fog")


def _sharp_tf(rng, n=24) -> Scene:
    """Blobs under a transfer function with one spike of width 0.04 to 0.1 in value.
"""
    c, w = float(rng.uniform(0.3, 0.7)), float(rng.uniform(0.02, 0.05))
    values = [0.0, c - w, c, c + w, 1.0]
    sigma = [0.0, 0.0, float(rng.uniform(5.0, 20.0)), 0.0, 0.0]
    emission = [[0, 0, 0], [0, 0, 0], [1.0, 0.8, 0.3], [0, 0, 0], [0, 0, 0]]
    tf = TransferFunction.from_points(values, sigma, emission, name="spike")
    return Scene(_blob_volume(rng, n), tf, _camera(rng), name="sharp_tf")


def _thin_shell(rng, n=24) -> Scene:
    """A glowing spherical shell ``exp(-((r - r0) / w)^2)``, ``w`` about one to two voxels.
"""
    pts, _, _ = grid((n, n, n))
    r = np.linalg.norm(pts, axis=-1)
    r0, w = float(rng.uniform(0.4, 0.7)), float(rng.uniform(1.0, 2.0)) * 2.0 / (n - 1)
    vol = Volume(np.exp(-((r - r0) / w) ** 2), spacing=2.0 / (n - 1), origin=(-1.0, -1.0, -1.0), name="shell")
    tf = TransferFunction.from_points([0.0, 1.0], [0.0, float(rng.uniform(2.0, 10.0))], [[0, 0, 0], [0.3, 0.9, 1.0]],
                                      name="shell")
    return Scene(vol, tf, _camera(rng), name="thin_shell")


def _lit_smoke(rng, n=16) -> Scene:
    """Grey scattering blobs (albedo 0.9) under a directional light and a little ambient light.
"""
    tf = TransferFunction.from_points([0.0, 0.05, 1.0], [0.0, 0.0, float(rng.uniform(2.0, 6.0))], [[0, 0, 0]] * 3,
                                      albedo=[[0.9, 0.9, 0.9]] * 3, name="smoke")
    d = rng.normal(size=3)
    lights = (DirectionalLight(direction=(d / np.linalg.norm(d)).tolist(), irradiance=(3.0, 2.6, 2.0)),
              AmbientLight(radiance=(0.05, 0.06, 0.09)))
    return Scene(_blob_volume(rng, n), tf, _camera(rng), background=(0.02, 0.02, 0.03), name="lit_smoke", lights=lights)


#: The kinds, in the order :func:`generated_scenes` cycles through them.
KINDS = {"random_blobs": _random_blobs, "fog": _fog, "sharp_tf": _sharp_tf, "thin_shell": _thin_shell, "lit_smoke": _lit_smoke}


def generated_scenes(count: int, seed: int = 0, n: int = 24, kinds=None) -> list:
    """``count`` seeded scenes, cycling through the kinds (lit ones on a grid of ``max(12, 2 n / 3)``).

    Parameters
    ----------
    count : int
    seed : int
    n : int
        Nodes per axis.
    kinds : sequence of str, optional
        A subset of :data:`KINDS`.

    Returns
    -------
    list of Scene
        Each named ``KIND-INDEX``.
    """
    rng = np.random.default_rng(seed)
    names = list(KINDS if kinds is None else kinds)
    out = []
    for i in range(count):
        kind = names[i % len(names)]
        size = max(12, (2 * n) // 3) if kind == "lit_smoke" else n
        scene = KINDS[kind](rng, size)
        scene.name = f"{kind}-{i}"
        out.append(scene)
    return out
