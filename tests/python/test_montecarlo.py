"""contrail.montecarlo against the CLI's samples.csv and summary.json."""

import json

import numpy as np
import pytest

import contrail
from conftest import read_csv, run_cli

SAMPLES, SEED = 6, 7
OVERRIDES = {"simulation.horizon": 2.0}


@pytest.fixture(scope="module")
def scenario_file(tmp_path_factory):
    p = tmp_path_factory.mktemp("mc") / "short.yaml"
    p.write_text(contrail.load_scenario(None, OVERRIDES).yaml)
    return p


@pytest.fixture(scope="module")
def cli_study(cli, scenario_file, tmp_path_factory):
    out = tmp_path_factory.mktemp("mc") / "cli"
    run_cli(cli, "montecarlo", str(scenario_file), "--samples", str(SAMPLES), "--seed", str(SEED), "--threads", "1",
            "--no-figures", "--out", str(out))
    return out


@pytest.fixture(scope="module")
def py_study(scenario_file):
    return contrail.montecarlo(scenario_file, samples=SAMPLES, seed=SEED, threads=2)


def test_samples_equal_cli_csv(py_study, cli_study):
    header, rows = read_csv(cli_study / "samples.csv")
    assert header == py_study.columns
    assert len(rows) == len(py_study.samples["index"]) == SAMPLES * 2
    for j, col in enumerate(header):
        got = py_study.samples[col]
        want = [r[j] for r in rows]
        if col == "state":
            assert [int(w, 16) for w in want] == [int(g) for g in got]
        elif col in ("controller", "status"):
            assert want == got.tolist()
        elif col == "index":
            assert [int(w) for w in want] == got.tolist()
        else:
            # Shortest round-trip doubles: exact; empty fields are non-finite values.
            w = np.array([float(x) if x != "" else np.nan for x in want])
            g = np.where(np.isfinite(got), got, np.nan)
            assert np.array_equal(w, g, equal_nan=True), col


def test_summary_equals_cli_summary(py_study, cli_study):
    with open(cli_study / "summary.json") as f:
        cli = json.load(f)["controllers"]
    for name, s in py_study.summary.items():
        c = cli[name]
        assert s["samples"] == c["samples"] and s["ok"] == c["ok"]
        assert s["success_rate"] == pytest.approx(c["success_rate"])
        assert s["worst_sample"]["index"] == c["worst_sample"]["index"]
        for col, stats in s["metrics"].items():
            for k, v in stats.items():
                if v is None or c["metrics"][col][k] is None:
                    assert v == c["metrics"][col][k], (name, col, k)
                else:
                    assert v == pytest.approx(c["metrics"][col][k], rel=1e-12, abs=1e-300), (name, col, k)


def test_threads_do_not_change_the_result(scenario_file, py_study):
    one = contrail.montecarlo(scenario_file, samples=SAMPLES, seed=SEED, threads=1)
    for col in py_study.columns:
        a, b = one.samples[col], py_study.samples[col]
        if a.dtype.kind == "f":
            assert np.array_equal(a, b, equal_nan=True), col
        else:
            assert a.tolist() == b.tolist(), col


def test_index_range_is_a_slice_of_the_study(scenario_file, py_study):
    part = contrail.montecarlo(scenario_file, samples=SAMPLES, seed=SEED, first=2, count=2)
    assert part.samples["index"].tolist() == [2, 2, 3, 3]
    full = py_study.samples
    mask = (full["index"] >= 2) & (full["index"] < 4)
    np.testing.assert_array_equal(part.samples["rms_error_1"], full["rms_error_1"][mask])


def test_envelope_and_controller_rows(py_study):
    env = py_study.envelopes["cbr"]
    assert env["lo"].shape == env["hi"].shape == (len(env["t"]), 2)
    assert np.all(env["lo"] <= env["hi"])
    rows = py_study.controller("lbr")
    assert set(rows["controller"].tolist()) == {"lbr"}
    assert py_study.completed == SAMPLES and not py_study.partial


def test_bad_options_raise(scenario_file):
    with pytest.raises(contrail.ScenarioError, match="samples"):
        contrail.montecarlo(scenario_file, samples=0)
    with pytest.raises(contrail.ScenarioError, match="distribution"):
        contrail.montecarlo(scenario_file, samples=2, distribution="cauchy")
    with pytest.raises(contrail.ScenarioError, match="uncertainty"):
        contrail.montecarlo(contrail.load_scenario(None, {"uncertainty": {}}), samples=2)
