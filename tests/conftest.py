"""Shared test configuration: which exercise implementation is under test.

``pytest --impl solutions|exercises|PATH`` (or ``VOLKIT_IMPL``) picks the
folder the ``load_impl`` fixture loads exercise modules from; the default
run tests ``solutions/``. ``--sandbox`` (used by ``volkit grade``) runs the
implementation in a separate resource-limited process. Exercise tests carry
``@pytest.mark.points(n)``.
"""

from __future__ import annotations

import os

import pytest


def pytest_addoption(parser):
    group = parser.getgroup("volkit course")
    group.addoption("--impl", default=None,
                    help="exercise implementation under test: solutions (default), exercises, or a folder path; env VOLKIT_IMPL")
    group.addoption("--sandbox", action="store_true", default=os.environ.get("VOLKIT_SANDBOX") == "1",
                    help="run the implementation in a separate process with time and memory limits (env VOLKIT_SANDBOX=1)")
    group.addoption("--time-limit", type=float, default=float(os.environ.get("VOLKIT_TIME_LIMIT", "30")),
                    help="sandbox: seconds of wall time per call into the implementation")
    group.addoption("--memory-limit", type=int, default=int(os.environ.get("VOLKIT_MEMORY_LIMIT", str(2048))),
                    help="sandbox: address-space limit of the worker process in MiB")


def pytest_configure(config):
    config.addinivalue_line("markers", "points(n): points this test is worth in the autograder (default 1)")


@pytest.hookimpl(trylast=True)
def pytest_collection_modifyitems(config, items):
    """Under pytest-xdist (``make test``: ``-n 2 --maxschedchunk 1``) the tests marked ``slow`` start first.

    The workers take one test at a time in this order, so the long ones (a whole grading, a lesson run) are spread
    over both workers at the start and the short ones fill in at the end; in file order a long test coming up late
    kept one worker busy alone for minutes. A plain run (and the grader's, which runs without xdist) keeps the
    file order. The sort is stable: slow tests keep their relative order, and so do the others.
    """
    if hasattr(config, "workerinput"):
        items.sort(key=lambda item: item.get_closest_marker("slow") is None)


@pytest.fixture(scope="session")
def _sandbox_pool(request):
    if not request.config.getoption("--sandbox"):
        yield None
        return
    from volkit.course.sandbox import SandboxPool

    pool = SandboxPool(time_limit=request.config.getoption("--time-limit"),
                       memory_mb=request.config.getoption("--memory-limit"))
    yield pool
    pool.close()


@pytest.fixture
def load_impl(request, _sandbox_pool):
    """``load_impl("ex01_trilinear")`` -> the implementation under test (attribute access gives its functions)."""
    from volkit.course.impl import load

    impl = request.config.getoption("--impl")

    def _load(name: str):
        return load(name, impl, sandbox=_sandbox_pool)

    return _load


@pytest.fixture(scope="session")
def gpu_context():
    """An OpenGL context for the GPU tests: they must run in CI (llvmpipe), so a missing context fails them.

    On a machine known to have no EGL driver, leave them out explicitly: ``pytest -m "not gpu"``.
    """
    from volkit import gpu

    ok, reason = gpu.available()
    if not ok:
        pytest.fail(f"no OpenGL context, and the GPU tests must run: {reason}. "
                    'Install Mesa (libegl1, libgl1-mesa-dri), or deselect them knowingly with pytest -m "not gpu"')
    return reason
