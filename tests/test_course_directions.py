"""Both directions: every exercise test passes on solutions/ and fails on the untouched exercises/.

The first direction is the default test run (``tests/exercises`` use
``solutions/``); this module runs the exercise tests (public and hidden) in
a subprocess with ``--impl exercises`` and checks that every single one fails
with the stub's NotImplementedError message for its own exercise.
"""

import re
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from volkit.course.generate import exercise_files

ROOT = Path(__file__).resolve().parents[1]


def _run(tmp_path, impl):
    xml = tmp_path / f"{impl}.xml"
    dirs = [str(ROOT / "tests" / d) for d in ("exercises", "hidden") if (ROOT / "tests" / d).is_dir()]
    proc = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "-p", "no:xdist", f"--impl={impl}",
                           f"--junitxml={xml}", "-o", "junit_family=xunit2", *dirs],
                          cwd=ROOT, capture_output=True, text=True, timeout=300)
    cases = ET.parse(xml).getroot().iter("testcase")
    return proc, list(cases)


@pytest.mark.slow  # every exercise's public and hidden tests in a subprocess: ~14 s of CPU
def test_every_exercise_test_fails_on_the_stubs(tmp_path):
    proc, cases = _run(tmp_path, "exercises")
    assert cases, proc.stdout[-2000:]
    seen = set()
    for case in cases:
        name = f"{case.get('classname')}::{case.get('name')}"
        m = re.search(r"test_ex(\d\d)_", case.get("classname"))
        assert m, f"{name}: exercise tests are named test_exNN_<topic>.py"
        failure = case.find("failure")
        if failure is None:
            failure = case.find("error")
        skipped = case.find("skipped")
        assert skipped is None, f"{name} was skipped on the stubs: {skipped.get('message')}"
        assert failure is not None, f"{name} passed on the untouched exercises/: it does not test the student's code"
        text = (failure.get("message") or "") + (failure.text or "")
        assert "NotImplementedError" in text and f"Exercise {m.group(1)}" in text, (
            f"{name} failed, but not with the stub's message:\n{text[-1500:]}")
        seen.add(m.group(1))
    expected = {p.name[2:4] for p in exercise_files(ROOT / "exercises")}
    assert expected <= seen, f"exercises without a test: {sorted(expected - seen)}"
