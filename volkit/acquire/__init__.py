"""Acquisition stage: where volume data comes from (slides 9, 14, 16).

Procedural volumes live in :mod:`volkit.acquire.procedural`; every generator
returns a :class:`volkit.Volume`, takes a ``seed`` where it is random and
documents its units.
"""

from .procedural import GENERATORS, constant, exponential_fog, gaussian_blobs, generate, linear_ramp, marschner_lobb

__all__ = ["GENERATORS", "generate", "constant", "linear_ramp", "gaussian_blobs", "exponential_fog", "marschner_lobb"]
