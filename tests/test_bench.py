"""The benchmark command runs and writes its tables and charts (no timing is asserted here)."""

import json

from volkit import bench


def test_quick_benchmark_writes_charts_and_json(tmp_path, capsys):
    bench.main(["--quick", "--no-memory", "--out", str(tmp_path)])
    names = {p.name for p in tmp_path.iterdir()}
    assert {"cpu_speed_accuracy.png", "accel_speed_accuracy.png", "lit_speed_accuracy.png", "cpu_bench.json"} <= names
    data = json.loads((tmp_path / "cpu_bench.json").read_text())
    # the naive baseline computes the same image as the reference (it is a speed baseline only)
    assert data["throughput"]["max_abs_diff_vs_naive"] < 1e-12
    # skipping empty space does not change the image at any step
    rows = {(r["method"], r["step"]): r["rmse"] for r in data["acceleration"]}
    for h in (0.02, 0.01, 0.005):
        assert abs(rows[("skip_empty", h)] - rows[("front_to_back", h)]) < 1e-12
    assert "M samples/s" in capsys.readouterr().out
