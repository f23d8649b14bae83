"""The benchmark command runs and writes its tables and charts (no timing is asserted here)."""

import json

import numpy as np
import pytest

from volkit import bench


@pytest.mark.slow
def test_quick_benchmark_writes_charts_and_json(tmp_path, capsys):
    bench.main(["--quick", "--no-memory", "--out", str(tmp_path)])
    names = {p.name for p in tmp_path.iterdir()}
    assert {"cpu_speed_accuracy.png", "accel_speed_accuracy.png", "lit_speed_accuracy.png", "acquisition_speed_accuracy.png",
            "gridding_speed_accuracy.png", "cpu_bench.json"} <= names
    data = json.loads((tmp_path / "cpu_bench.json").read_text())
    # the naive baseline computes the same image as the reference (it is a speed baseline only)
    assert data["throughput"]["max_abs_diff_vs_naive"] < 1e-12
    # skipping empty space does not change the image at any step
    rows = {(r["method"], r["step"]): r["rmse"] for r in data["acceleration"]}
    for h in (0.02, 0.01, 0.005):
        assert abs(rows[("skip_empty", h)] - rows[("front_to_back", h)]) < 1e-12
    # more spokes, fewer streaks (tests/test_acquire.py shows why)
    radial = [r["rmse"] for r in data["acquisition"] if r["method"].startswith("radial")]
    assert len(radial) >= 3 and radial == sorted(radial, reverse=True)
    assert "M samples/s" in capsys.readouterr().out


@pytest.mark.slow
@pytest.mark.gpu
def test_gpu_benchmark_smoke_run_writes_time_and_error(tmp_path, gpu_context):
    """benchmarks/bench_gpu.py end to end on a tiny volume (no VTK): every row has a time and an error."""
    import importlib.util
    import json
    from pathlib import Path

    path = Path(__file__).resolve().parents[1] / "benchmarks" / "bench_gpu.py"
    spec = importlib.util.spec_from_file_location("bench_gpu", path)
    bench = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench)
    assert bench.main(["--out", str(tmp_path), "--sizes", "24", "--image", "48", "--repeats", "1", "--no-vtk"]) == 0
    data = json.loads((tmp_path / "bench_gpu.json").read_text())
    rows = {r["renderer"]: r for r in data["rows"]}
    assert set(rows) == {"volkit exact", "volkit hw filter", "minimal shader"}
    # the exact path is the CPU reference to float32 rounding (test_gpu.py's parity bound), the bare shader is not exact
    assert rows["volkit exact"]["rmse"] < 1e-5 and rows["minimal shader"]["rmse"] > rows["volkit exact"]["rmse"]
    assert all(r["seconds"] > 0 and r["samples"] > 0 for r in rows.values())
    assert (tmp_path / "bench_gpu.png").stat().st_size > 0


@pytest.mark.gpu
def test_path_tracing_benchmark_smoke_run(tmp_path, gpu_context):
    """benchmarks/bench_path.py end to end at a tiny size: the three engines, finite errors, ratios, a chart."""
    import importlib.util
    from pathlib import Path

    path = Path(__file__).resolve().parents[1] / "benchmarks" / "bench_path.py"
    spec = importlib.util.spec_from_file_location("bench_path", path)
    bench = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench)
    assert bench.main(["--quick", "--out", str(tmp_path)]) == 0
    data = json.loads((tmp_path / "bench_path.json").read_text())
    assert len({r["engine"] for r in data["rows"]}) == 3 and len(data["rows"]) == 6 and len(data["medians"]) == 6
    assert all(r["seconds"] > 0 and r["cpu_seconds"] >= 0 and np.isfinite(r["rel_rmse"]) for r in data["rows"])
    assert data["cpu_numpy_over_gpu_local"] > 0 and data["cpu_gpu_global_over_local"] > 0
    assert (tmp_path / "path_speed_accuracy.png").stat().st_size > 0


def test_residual_tracking_benchmark_smoke_run(tmp_path):
    """benchmarks/bench_residual.py end to end at a tiny size (numpy only): both scenes and levels, positive ratios."""
    import importlib.util
    from pathlib import Path

    path = Path(__file__).resolve().parents[1] / "benchmarks" / "bench_residual.py"
    spec = importlib.util.spec_from_file_location("bench_residual", path)
    bench = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench)
    bench.main(["--quick", "--no-gpu", "--repeats", "1", "--out", str(tmp_path)])
    data = json.loads((tmp_path / "bench_residual.json").read_text())
    assert [(r["scene"], r["level"]) for r in data["results"]] == [
        (s, lv) for s in ("thick smoke", "smoke_lit") for lv in ("shadow rays", "path_trace cpu")]
    for r in data["results"]:
        assert all(np.isfinite(r[k]) and r[k] > 0 for k in ("variance_ratio", "cost_ratio", "time_to_equal_variance_ratio"))
    # the shadow rays' field evaluations: residual tracking's rate sigma_max - sigma_c never exceeds the majorant
    shadow = data["results"][0]["medians"]
    assert shadow["residual"]["evals_per_ray"] < shadow["ratio"]["evals_per_ray"]
