"""pytest plugin of the grader's test runner (``-p volkit.course._pytest_report``).

It writes one JSON line per collected test (with its points) before any test
runs, then one per result, to ``$VOLKIT_GRADE_RESULTS``. Each line carries an
HMAC-SHA256 with a key the grader hands over through a pipe
(``$VOLKIT_GRADE_KEY_FD``) that is read and closed at start-up, before any
student code runs; the worker processes that run student code never receive
it, so a submission cannot forge results the grader will accept.
"""

from __future__ import annotations

import hashlib
import hmac
import json
import os

import pytest

_KEY = None
_OUT = None


def _read_key():
    global _KEY
    fd = os.environ.pop("VOLKIT_GRADE_KEY_FD", None)
    if fd is None:
        return
    with os.fdopen(int(fd), "rb") as f:
        _KEY = f.read(256).strip()
    try:  # not dumpable: a process of the same user id cannot read this one's memory (/proc/PID/mem, ptrace)
        import ctypes

        ctypes.CDLL(None).prctl(4, 0, 0, 0, 0)  # PR_SET_DUMPABLE
    except (OSError, AttributeError):  # pragma: no cover - not Linux
        pass


_read_key()


def sign(key: bytes, payload: str) -> str:
    return hmac.new(key, payload.encode(), hashlib.sha256).hexdigest()


def _emit(record: dict):
    if _OUT is None or _KEY is None:
        return
    payload = json.dumps(record, sort_keys=True)
    _OUT.write(json.dumps({"payload": payload, "mac": sign(_KEY, payload)}) + "\n")
    _OUT.flush()


def pytest_configure(config):
    global _OUT
    path = os.environ.pop("VOLKIT_GRADE_RESULTS", None)
    if path:
        _OUT = open(path, "a", encoding="utf-8")


def _points(item) -> float:
    m = item.get_closest_marker("points")
    return float(m.args[0]) if m and m.args else 1.0


def pytest_collection_finish(session):
    _emit({"kind": "collected", "tests": [{"nodeid": it.nodeid, "points": _points(it)} for it in session.items]})


def pytest_sessionfinish(session):
    """How the workers that ran student code were confined (Landlock), for the grader's report."""
    import sys

    sandbox = sys.modules.get("volkit.course.sandbox")
    if sandbox is not None and sandbox.CONFINEMENTS:
        _emit({"kind": "confinement", "workers": [[name, info] for name, info in sandbox.CONFINEMENTS]})


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item, call):
    outcome = yield
    report = outcome.get_result()
    if report.when == "call" or (report.when == "setup" and not report.passed):
        message = ""
        if call.excinfo is not None:
            exc = call.excinfo.value
            message = f"{type(exc).__name__}: {exc}" if not isinstance(exc, AssertionError) or type(exc) is not AssertionError else str(exc)
            if report.when == "setup":
                message = f"(setup) {message}"
        status = "passed" if report.passed else ("skipped" if report.skipped else "failed")
        _emit({"kind": "result", "nodeid": item.nodeid, "status": status, "message": message[:20000],
               "duration": float(report.duration)})
