"""Fuzz the boundaries: generated bad scene files and student stages through ``volkit render``.

Every case is bad by construction (one key given a value outside its contract, an unknown key, a missing
table, a stage that breaks one rule of its signature), so every run must end the same way: exit status 2,
exactly one line on stderr, no traceback, and no output file (not even a hidden temporary one). The cases
are drawn with a fixed seed, so a failure reproduces; the case's description is in the assertion message.
"""

from __future__ import annotations

import math
import random

import numpy as np
import pytest

from volkit import cli
from volkit import reconstruct as R

BASE = {
    "name": "fuzz",
    "background": [0.0, 0.0, 0.0],
    "volume": {"generator": "gaussian_blobs", "shape": [8, 8, 8]},
    "transfer": {"preset": "ramp", "density": 2.0},
    "camera": {"eye": [0.0, 0.0, 4.0], "target": [0.0, 0.0, 0.0], "up": [0.0, 1.0, 0.0], "fov": 40.0},
    "render": {"width": 8, "height": 8},
}

# Values outside each key's contract (type, length, range, or an unknown name).
BAD = {
    ("background",): ["x", [1.0, 2.0], [-1.0, 0.0, 0.0], [math.nan, 0.0, 0.0], True],
    ("volume", "shape"): [[8, 8], [1, 8, 8], [8.5, 8, 8], "big", [0, 8, 8], [-4, 8, 8], [True, 8, 8]],
    ("volume", "generator"): ["nope", 3, ["gaussian_blobs"]],
    ("volume", "params"): [{"nosuch": 1.0}, "params"],
    ("transfer", "preset"): ["nope", 1, {"a": 1}],
    ("transfer", "density"): ["x", -1.0, math.nan, math.inf, [1.0]],
    ("transfer", "albedo"): ["x", -0.5, [0.5, 0.5]],
    ("transfer", "domain"): [[1.0], [1.0, "a"], "all"],
    ("camera", "eye"): ["far", [0.0, 0.0], [1e308, -1e308, 0.0], [0.0, 0.0, 0.0], [math.nan, 0.0, 4.0]],
    ("camera", "up"): [[0.0, 0.0, 0.0], [0.0, 0.0, 1.0], "up"],
    ("camera", "fov"): [0.0, -5.0, 180.0, 500.0, "wide", math.nan],
    ("camera", "projection"): ["fisheye", 1],
    ("camera", "orbit"): [{"distance": "far"}, {"distance": -1.0}, {"radius": 3.0}, 4.0],
    ("render", "width"): [0, -3, 48.5, "big", True],
    ("render", "height"): [0, 1.5, "tall"],
    ("render", "step"): [0, -0.1, "fine", 1e-20, math.inf],
    ("render", "threshold"): [-0.5, 1.0, 2, "low"],
    ("render", "reconstruct"): ["nope", 1],
    ("render", "classify"): ["nope", 1],
    ("render", "march"): ["nope", 1],
    ("render", "post"): ["nope", 1],
    ("render", "seed"): [-1, 1.5, "s"],
    ("render", "pixel"): [[1], [1.5, 2], "centre"],
    ("phase_g",): [1.5, "g"],
}


def _toml_value(v):
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float)):
        if isinstance(v, float) and math.isnan(v):
            return "nan"
        if isinstance(v, float) and math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, str):
        return '"' + v.replace('"', '\\"') + '"'
    if isinstance(v, list):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{k} = {_toml_value(x)}" for k, x in v.items()) + "}"
    raise TypeError(v)


def to_toml(doc) -> str:
    lines = [f"{k} = {_toml_value(v)}" for k, v in doc.items() if not isinstance(v, (dict, list)) or k == "background"]
    for key, table in doc.items():
        if key == "lights":
            for light in table:
                lines.append("[[lights]]")
                lines += [f"{k} = {_toml_value(v)}" for k, v in light.items()]
        elif isinstance(table, dict):
            lines.append(f"[{key}]")
            lines += [f"{k} = {_toml_value(v)}" for k, v in table.items()]
    return "\n".join(lines) + "\n"


def bad_scene(rng: random.Random):
    """A scene document with exactly one defect, and a description of it."""
    doc = {k: (dict(v) if isinstance(v, dict) else v) for k, v in BASE.items()}
    kind = rng.choice(["value"] * 6 + ["unknown", "missing", "lights", "syntax"])
    if kind == "value":
        path = rng.choice(sorted(BAD))
        value = rng.choice(BAD[path])
        if path == ("camera", "orbit"):
            doc["camera"].pop("eye")
        target = doc
        for part in path[:-1]:
            target = target[part]
        target[path[-1]] = value
        return to_toml(doc), f"{'.'.join(path)} = {value!r}"
    if kind == "unknown":
        table = rng.choice(["volume", "transfer", "camera", "render", None])
        (doc if table is None else doc[table])["colour"] = 1
        return to_toml(doc), f"unknown key in {table or 'top level'}"
    if kind == "missing":
        table = rng.choice(["volume", "transfer", "camera"])
        doc.pop(table)
        return to_toml(doc), f"missing [{table}]"
    if kind == "lights":  # lights without an albedo would be ignored: refused
        doc["lights"] = [{"type": "point", "position": [0.0, 0.0, 3.0], "intensity": [1.0, 1.0, 1.0]}]
        return to_toml(doc), "[[lights]] without albedo"
    text = to_toml(doc)
    cut = rng.randrange(len(text))
    return text[:cut] + "\n= nonsense\n" + text[cut:], "a TOML syntax error"


def _wrong_shape(volume, points):
    return R.trilinear(volume, points)[..., None]


def _nan_values(volume, points):
    v = R.trilinear(volume, points)
    return np.where(np.arange(v.size) % 3 == 1, np.nan, v)


def _raises(exc):
    def stage(volume, points):
        raise exc("a bug in the student's stage")

    return stage


def _classify(sigma=None, emission=None, out=None):
    def stage(volume, transfer, points, reconstruct):
        v = reconstruct(volume, points)
        s, e = transfer(v)
        if out is not None:
            return out(v, s, e)
        return v, (s if sigma is None else sigma(s)), (e if emission is None else emission(e))

    return stage


def _march_none(field, origins, directions, t_enter, t_exit, step, background, *, threshold=0.0, jitter=None,
                record=False):
    return None


STAGES = [
    ("reconstruct", lambda points: points[..., 0], "wrong signature"),
    ("reconstruct", _wrong_shape, "output shape (N, 1)"),
    ("reconstruct", _nan_values, "NaN values"),
    ("reconstruct", _raises(ZeroDivisionError), "raises ZeroDivisionError"),
    ("reconstruct", _raises(KeyError), "raises KeyError"),
    ("classify", _classify(sigma=lambda s: s - 1.0), "negative sigma_t"),
    ("classify", _classify(out=lambda v, s, e: (v, s)), "a 2-tuple"),
    ("classify", _classify(emission=lambda e: e[:, :2]), "emission (N, 2)"),
    ("classify", _classify(sigma=lambda s: np.full_like(s, np.inf)), "infinite sigma_t"),
    ("classify", lambda volume, transfer, points: None, "wrong signature"),
    ("march", _march_none, "returns None"),
    ("march", lambda field, origins: None, "wrong signature"),
]


def _run(argv, tmp_path, capsys):
    out = tmp_path / "out"
    out.mkdir(exist_ok=True)
    rc = cli.main(argv + ["--out", str(out / "image.png"), "--size", "8x8", "--quiet"])
    err = capsys.readouterr().err
    return rc, err, sorted(p.name for p in out.iterdir())


def _check(rc, err, left, what):
    assert rc == 2, f"{what}: exit status {rc}, stderr {err!r}"
    assert err.endswith("\n") and err.count("\n") == 1 and err.startswith("volkit: error: "), f"{what}: {err!r}"
    assert "Traceback" not in err and "unexpected error" not in err, f"{what}: {err!r}"  # anticipated, by name
    assert left == [], f"{what}: left {left}"


def test_generated_bad_scene_files_end_in_one_line_and_no_file(tmp_path, capsys):
    rng = random.Random(20261217)
    for i in range(60):
        text, what = bad_scene(rng)
        path = tmp_path / f"scene{i}.toml"
        path.write_text(text)
        _check(*_run(["render", str(path)], tmp_path, capsys), f"case {i} ({what})")


@pytest.mark.parametrize("kind, stage, what", STAGES, ids=[f"{k}-{w}" for k, _, w in STAGES])
def test_bad_student_stages_end_in_one_line_and_no_file(tmp_path, capsys, monkeypatch, kind, stage, what):
    plain = cli._stage_kwargs

    def with_stage(args, scene):  # as if the command line took the student's function for this stage
        kw = plain(args, scene)
        kw[kind] = stage
        return kw

    monkeypatch.setattr(cli, "_stage_kwargs", with_stage)
    _check(*_run(["render", "blobs"], tmp_path, capsys), f"{kind}: {what}")
