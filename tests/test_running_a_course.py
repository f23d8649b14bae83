"""docs/running_a_course.md: every command on the page is real.

Each ``volkit`` line of its shell blocks parses with the real command line, each ``make`` target and
``python benchmarks/...`` script exists, and the release steps run as written (in a folder of their own, as an
instructor runs them from the course folder). The grading commands are parsed here and exercised by
tests/test_course_batch.py and tests/test_course_grade.py (a real grading costs seconds per student).
"""

import re
import shlex
import zipfile
from pathlib import Path

import pytest

from volkit.cli import build_parser, main

ROOT = Path(__file__).resolve().parents[1]
PAGE = ROOT / "docs" / "running_a_course.md"


def commands():
    blocks = re.findall(r"^```sh\n(.*?)^```", PAGE.read_text(), flags=re.S | re.M)
    return [shlex.split(line, comments=True) for block in blocks for line in block.splitlines() if line.strip()]


def test_the_readme_links_the_page():
    assert "(docs/running_a_course.md)" in (ROOT / "README.md").read_text()


def test_every_command_on_the_page_exists():
    cmds = commands()
    volkit = [c for c in cmds if c[0] == "volkit"]
    assert len(volkit) >= 8  # release, autograder, batch, publish, checks: the page is not empty
    parser = build_parser()
    for c in volkit:
        try:
            args = parser.parse_args(c[1:])
        except SystemExit:
            pytest.fail(f"not a valid command: {shlex.join(c)}")
        assert callable(args.func), c
    makefile = (ROOT / "Makefile").read_text()
    for c in cmds:
        if c[0] == "make":
            assert all(re.search(rf"^{re.escape(t)}:", makefile, re.M) for t in c[1:]), c
        elif c[0] == "python":
            assert (ROOT / c[1]).is_file(), c
        else:
            assert c[0] in ("volkit", "."), f"a command the test does not know: {shlex.join(c)}"
    assert any(c[:3] == ["volkit", "grade", "--batch"] for c in volkit) and any("--publish" in c for c in volkit)


@pytest.mark.slow  # builds the student pack and the autograder zip
def test_the_release_steps_run_as_written(tmp_path, monkeypatch, capsys):
    work = tmp_path / "course"
    work.mkdir()
    ran = 0
    for c in commands():
        # exercises --check reads solutions/ and exercises/ in the course folder; release finds the course from the
        # library's location, so it runs from a folder of its own: ../student-pack and ../autograder.zip land in tmp
        if c[:3] == ["volkit", "exercises", "--check"]:
            monkeypatch.chdir(ROOT)
        elif c[:2] == ["volkit", "release"]:
            monkeypatch.chdir(work)
        else:
            continue
        assert main(c[1:]) == 0, shlex.join(c)
        ran += 1
    assert ran == 3, ran
    assert (tmp_path / "student-pack" / "STUDENT.md").is_file()
    assert not (tmp_path / "student-pack" / "solutions").exists()
    names = zipfile.ZipFile(tmp_path / "autograder.zip").namelist()
    assert {"setup.sh", "run_autograder"} <= set(names) and any(n.startswith("tests/hidden/") for n in names)
