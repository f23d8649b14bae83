"""The course sub-commands of the volkit CLI."""

import json
import shutil
from pathlib import Path

from volkit.cli import main

ROOT = Path(__file__).resolve().parents[1]


def test_exercises_check(tmp_path, capsys):
    assert main(["exercises", "--check", "--src", str(ROOT / "solutions"), "--dst", str(ROOT / "exercises")]) == 0
    stale = tmp_path / "ex"
    shutil.copytree(ROOT / "exercises", stale)
    next(stale.glob("ex01_*.py")).write_text("# edited by hand\n")
    assert main(["exercises", "--check", "--src", str(ROOT / "solutions"), "--dst", str(stale)]) == 1
    assert "stale" in capsys.readouterr().err
    assert main(["exercises", "--src", str(ROOT / "solutions"), "--dst", str(stale)]) == 0
    assert main(["exercises", "--check", "--src", str(ROOT / "solutions"), "--dst", str(stale)]) == 0


def test_grade_command_writes_gradescope_results(tmp_path, capsys):
    results = tmp_path / "autograder" / "results.json"
    code = main(["grade", str(ROOT / "solutions"), "--exercise", "3", "--out", str(tmp_path / "g"), "--results", str(results),
                 "--quiet", "--time-limit", "10"])
    assert code == 0
    out = capsys.readouterr().out
    assert "Exercise 03" in out and "Total:" in out
    data = json.loads(results.read_text())
    assert data["score"] == data["max_score"] > 0


def test_grade_a_missing_folder_is_a_clear_error(tmp_path, capsys):
    assert main(["grade", str(tmp_path / "nope")]) == 2
    assert "is not a folder" in capsys.readouterr().err


def test_lesson_unknown(capsys):
    assert main(["lesson", "99"]) == 2
    assert "no lesson" in capsys.readouterr().err
