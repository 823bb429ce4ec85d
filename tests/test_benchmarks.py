"""The benchmark suite runs end to end (its --quick smoke mode) and reports every part.

This checks behaviour, not speed: the figures themselves are only read by people.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
import pytest

pytestmark = pytest.mark.bench  # a smoke test of the benchmark suite, not a correctness test

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    pytest.importorskip("pyinstrument", reason="the benchmark extra is not installed")
    pytest.importorskip("mitsuba", reason="the benchmark's peer, Mitsuba 3, is not installed")
    out = tmp_path_factory.mktemp("bench") / "bench.json"
    run = subprocess.run(
        [sys.executable, "-m", "benchmarks", "--quick", "--json", str(out)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=900,
    )
    assert run.returncode == 0, run.stderr[-2000:]
    return json.loads(out.read_text()), run.stdout


def test_every_part_is_reported(report):
    res, text = report
    assert {
        "limit",
        "ours_l16",
        "ours_l1",
        "split",
        "mitsuba_scalar_rgb",
        "mitsuba_llvm_ad_rgb",
        "quality",
        "scaling",
        "targets",
    } <= set(res)
    for k in ("intersect_1t_Mrays_s", "occluded_2t_Mrays_s"):
        assert res["limit"][k] > 0
    for k in ("ours_l16", "ours_l1"):
        assert res[k]["rays"] > 0 and 0 < res[k]["embree_share"] <= res[k]["ray_query_share"] < 1
    assert res["ours_l16"]["rays"] > res["ours_l1"]["rays"]  # 16 shadow rays per vertex instead of 1
    assert "TARGET" in text and "written" in text


def test_time_split_covers_the_profile(report):
    split = report[0]["split"]
    shares = [split[f"{k}_share"] for k in ("intersection", "sampling", "shading", "bookkeeping")]
    assert abs(sum(shares) - 1) < 1e-9 and all(s > 0 for s in shares)
    assert 0 < split["embree_share"] < split["intersection_share"]


def test_peers_run_or_say_why_not(report):
    res = report[0]
    assert res["mitsuba_scalar_rgb"]["seconds"] > 0
    llvm = res["mitsuba_llvm_ad_rgb"]
    assert llvm.get("seconds", 0) > 0 or "libLLVM" in llvm.get("error", "") or "exit" in llvm.get("error", "")


def test_quality_and_scaling_figures(report):
    q, sc = report[0]["quality"], report[0]["scaling"]
    names = ("ours sobol", "ours independent", "ours sobol (NumPy)", "ours independent (NumPy)")
    for who in (*names, "scalar_rgb independent", "scalar_rgb ldsampler"):
        pts = q["curves"][who]
        assert pts[-1]["rmse"] < pts[0]["rmse"], who  # more samples, less error
        assert q["time_to_target"][who]["seconds"] > 0
    assert q["ratios"]["scalar_rgb independent"] > 0 and q["best_scalar_rgb"]["ratio"] > 0
    # the NumPy build renders the same images (the same MSE), every point the fastest of 3 renders
    for sampler in ("sobol", "independent"):
        fast, slow = q["curves"][f"ours {sampler}"], q["curves"][f"ours {sampler} (NumPy)"]
        assert [p["mse"] for p in fast] == [p["mse"] for p in slow], sampler
        assert all(p["renders"] == 3 for p in fast + slow)
    assert "equal quality at 48x36" in report[1] and "ours sobol (NumPy)" in report[1]
    for part in ("resolution", "spp", "threads", "triangles"):
        assert sc[part] and all(p["seconds"] > 0 and p["peak_MiB"] > 0 for p in sc[part]), part
    assert sc["triangles"][-1]["triangles"] > sc["triangles"][0]["triangles"]
    assert {t["target"].split(" ")[0] for t in report[0]["targets"]} >= {"seed", "time", "1", "-t"}
    # the -t 8 point ran, but on no more threads than the cores
    t8 = next(p for p in sc["threads"] if p["threads"] == 8)
    assert t8["threads_used"] == sc["cores"] and sc["t8_over_tcores"] > 0


def run_quick(module: str, tmp_path):
    """Run a benchmark module's --quick mode; its completed process and its JSON."""
    out = tmp_path / "out.json"
    run = subprocess.run(
        [sys.executable, "-m", module, "--quick", "--json", str(out)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert run.returncode == 0, run.stderr[-2000:]
    return run, json.loads(out.read_text())


def test_check_calibration_runs_every_part(tmp_path):
    run, res = run_quick("benchmarks.check_calibration", tmp_path)
    assert {"false_alarms", "power_small", "timing"} <= set(res)
    assert res["false_alarms"]["checks"] == 2 * res["false_alarms"]["images"] > 0
    assert res["timing"]["differs_cached_verdict"] == "differs"
    assert "false alarms:" in run.stdout and "power" in run.stdout and "time at" in run.stdout


def test_check_catalogue_reports_a_rate_per_mistake(tmp_path):
    run, rows = run_quick("benchmarks.check_catalogue", tmp_path)
    assert [r["mistake"] for r in rows] == ["fov-without-tangent", "no-cosine-direct"]
    for r in rows:
        assert r["named"] + r["other"] + r["none"] + r["missed"] == 1
        assert 0 <= r["named_low"] <= r["named_high"] <= 1
    assert "named" in run.stdout and "2 mistakes x 1 students" in run.stdout


def test_false_alarm_benchmark_counts_independent_trials(tmp_path):
    run, res = run_quick("benchmarks.check_false_alarms", tmp_path)
    assert res["trials"] == len(res["rows"]) == 4 and res["design_rate"] == 1e-3
    assert 0 <= res["rate_low_95"] <= res["rate"] <= res["rate_high_95"] <= 1
    assert {r["trial"] for r in res["rows"]} == {0, 1, 2, 3}
    assert "independent trials" in run.stdout


def test_denoise_benchmark_reports_equal_time_rmse(tmp_path):
    pytest.importorskip("pyoidn", reason="the 'denoise' extra (pyoidn) is not installed")
    run, res = run_quick("benchmarks.denoise", tmp_path)
    assert len(res["equal_time"]) == 2 and "480x360" in res["oidn_seconds"]
    for r in res["equal_time"]:
        assert r["raw_spp_equal_time"] >= r["denoised_spp"] and r["rmse_denoised"] > 0 and r["rmse_raw"] > 0
    assert "OIDN time" in run.stdout


def test_sampler_benchmark_reports_both_samplers_per_scene(tmp_path):
    run, res = run_quick("benchmarks.samplers", tmp_path)
    measured = {k: r for k, r in res.items() if "rows" in r}
    assert len(measured) >= 4  # the two project scenes (the bunny needs ../shared) x two settings
    for r in measured.values():
        for row in r["rows"]:
            assert row["independent"]["seconds"] > 0 and row["sobol"]["seconds"] > 0
            assert np.isfinite(row["independent"]["mse"]) and "equal_time_ratio" in row
    assert "equal-time gain" in run.stdout


def test_replicate_benchmark_reports_rmse_and_se_ratios(tmp_path):
    run, res = run_quick("benchmarks.replicates", tmp_path)
    for row in res["rows"]:
        assert {"sobol", "sobol replicates", "independent", "replicate_rmse_cost"} <= set(row)
        assert row["sobol"]["rmse"] > 0 and "stderr_ratio" not in row["sobol"]
        assert np.isfinite(row["sobol replicates"]["stderr_ratio"])
        assert np.isfinite(row["independent"]["stderr_ratio"])


def test_adaptive_benchmark_reports_bias_and_cost_for_both_samplers(tmp_path):
    run, res = run_quick("benchmarks.adaptive", tmp_path)
    for sampler in ("sobol", "independent"):
        r = res[sampler]
        assert r["bias_rel_se"] > 0 and 0 < r["spp_mean"] <= res["spp"] and r["seconds"] > 0
        assert np.isfinite(r["bias_rel"]) and r["rmse"] >= 0


def test_split_runs_benchmark_reports_both_splits_for_both_samplers(tmp_path):
    run, res = run_quick("benchmarks.split_runs", tmp_path)
    for sampler in ("sobol", "independent"):
        r = res[sampler]
        assert r["parts_bit_identical"] and r["parts_over_one"] == 1.0  # the parts are the one render
        assert np.isfinite(r["seeds_over_one"]) and r["part_pass_bytes_per_pixel"] == 40.0


def test_side_by_side_benchmark_times_every_build_on_the_same_image(tmp_path):
    """The side-by-side run (a baseline checkout, this one with and without the kernels) times
    each build on both settings and finds the same image bits; here the baseline is this
    checkout itself."""
    out = tmp_path / "out.json"
    run = subprocess.run(
        [
            sys.executable,
            "-m",
            "benchmarks.side_by_side",
            "--quick",
            "--base",
            os.path.join(ROOT, "src"),
            "--json",
            str(out),
        ],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert run.returncode == 0, run.stderr[-2000:]
    res = json.loads(out.read_text())
    assert set(res["settings"]) == {"seed command", "240x180 equal quality"}
    for name, r in res["settings"].items():
        assert set(r["best"]) == {"base", "kernels", "numpy"}, name
        assert all(b["seconds"] > 0 and b["us_per_sample"] > 0 for b in r["best"].values()), name
        assert r["same_image"], name
