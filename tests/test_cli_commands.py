"""The command line as a user meets it: help for every command and option, one marcher set, checks before renders,
"wrote" lines, a lesson's own printed tables."""

import numpy as np
import pytest

from volkit import cli, registry
from volkit.cli import build_parser, main


def _commands():
    return build_parser()._subparsers._group_actions[0].choices


def test_every_command_has_a_description_and_every_option_a_help():
    missing = []
    for name, parser in _commands().items():
        if not (parser.description or "").strip():
            missing.append(f"{name}: no description")
        for action in parser._actions:
            if action.dest != "help" and not (action.help or "").strip():
                missing.append(f"{name} {'/'.join(action.option_strings) or action.dest}: no help")
    assert not missing, missing


def test_render_and_explore_take_the_same_marchers_from_the_registry():
    marchers = {name: next(a.choices for a in p._actions if a.dest == "march")
                for name, p in _commands().items() if name in ("render", "trace", "explore")}
    assert marchers["render"] == marchers["explore"] == marchers["trace"]
    # Every registry marcher a name alone builds (plain, or with a preset), plus auto; nothing typed twice.
    assert set(marchers["render"]) == {"auto"} | {e.name for e in registry.entries("march") if not e.factory or e.preset}
    from volkit.gpu.explore import Explorer

    for name in marchers["explore"]:  # and the explorer runs each (test_explore.test_cli_snapshot starts one
        if name != "auto":            # without a button of its own)
            Explorer._check_march(name, "trilinear")


def test_a_marcher_with_parameters_renders_from_its_name(tmp_path, capsys):
    out = tmp_path / "a.npy"
    assert main(["render", "blobs", "--size", "8x8", "--march", "adaptive", "--out", str(out), "--quiet"]) == 0
    assert "wrote" in capsys.readouterr().out
    radiance = np.load(out)
    assert radiance.shape == (8, 8, 3) and np.isfinite(radiance).all()


@pytest.mark.parametrize("argv, message", [
    (["render", "blobs", "--out", "a.txt"], "unknown format .txt; use .png, .npy or .npz"),
    (["trace", "blobs", "--out", "ray.txt"], "unknown format .txt; use .png, .pdf or .svg"),
    (["trace", "blobs", "--size", "16x16", "--pixel", "40,3", "--out", "ray.png"], "--pixel 40,3 is outside the 16x16 image"),
])
def test_output_format_and_pixel_are_refused_before_rendering(tmp_path, monkeypatch, capsys, argv, message):
    def no_render(*a, **k):
        raise AssertionError("rendered before the arguments were checked")

    monkeypatch.setattr(cli, "render", no_render)
    monkeypatch.chdir(tmp_path)
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1, err
    assert not list(tmp_path.iterdir())  # nothing written


def test_lesson_shows_its_printed_tables_and_animation_wrote_lines(tmp_path, monkeypatch, capsys):
    from volkit.course import lessons

    table = "| step | error |\n| 0.5 | 1.2e-3 |"
    monkeypatch.setattr(lessons, "run_lesson", lambda p, **kw: {"lesson": p.stem, "returncode": 0, "seconds": 0.1,
                                                                "figures": [], "stdout": table + "\n", "stderr": ""})
    monkeypatch.setattr(lessons, "ray_animation", lambda *a, out=None, **k: out)
    movie = tmp_path / "ray.mp4"
    assert main(["lesson", "5", "--out", str(tmp_path), "--animation", str(movie)]) == 0
    out = capsys.readouterr().out
    assert table in out and f"wrote {movie}" in out
    assert main(["lesson", "animate", "--animation", str(movie)]) == 0
    assert f"wrote {movie}" in capsys.readouterr().out
