"""The README's Python snippets run as written (in order, one namespace, as a reader pastes them)."""

import re
from pathlib import Path

import numpy as np

README = Path(__file__).resolve().parents[1] / "README.md"


def python_blocks(text):
    return re.findall(r"^```python\n(.*?)^```", text, flags=re.S | re.M)


def test_readme_python_snippets_run():
    blocks = python_blocks(README.read_text())
    assert len(blocks) >= 2  # the first render and the swap-a-stage example
    namespace = {"np": np}
    for i, block in enumerate(blocks):
        code = compile(block, f"README.md python block {i + 1}", "exec")
        exec(code, namespace)  # each block carries its own asserts (the traced pixel, the swapped stage)
    assert "mine" in namespace and namespace["mine"].radiance.shape == (64, 64, 3)
