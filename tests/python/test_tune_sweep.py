"""Gain tuning (contrail.tune) and sweeps (contrail.sweep) from Python: the same results as the CLI."""

import json
import os

import pytest

import contrail

from conftest import run_cli

QUICK = {"simulation.horizon": 2, "metrics.t_a": 1}


@pytest.fixture(scope="module")
def tuned():
    s = contrail.load_scenario(None, QUICK)
    return contrail.tune(s, controller="cbr", samples=3, input_limit=30000, evaluations=10, threads=2)


def test_tune_returns_tune_json_and_the_tuned_scenario(tuned):
    assert tuned["controller"] == "cbr" and tuned["samples"] == 3
    assert tuned["feasible"] is True
    assert tuned["evaluations"] == len(tuned["history"]) <= 10
    assert tuned["best"]["objective"] <= tuned["initial"]["objective"]
    assert set(tuned["gains"]) == {"J[1]", "J[2]", "P[1]", "P[2]", "eps", "geodesic.steps"}
    s = tuned["tuned_scenario"]
    assert isinstance(s, contrail.Scenario)
    # The tuned scenario evaluates to the reported objective on the same plants.
    again = contrail.tune(s, controller="cbr", samples=3, input_limit=30000, evaluations=1)
    assert again["initial"]["objective"] == pytest.approx(tuned["best"]["objective"], rel=1e-12)


def test_python_and_cli_agree(tuned, cli, tmp_path):
    run_cli(cli, "tune", "--set", "simulation.horizon=2", "--set", "metrics.t_a=1", "--controller", "cbr",
            "--samples", "3", "--input-limit", "30000", "--evaluations", "10", "--out", str(tmp_path / "t"), "-q")
    with open(tmp_path / "t" / "tune.json") as f:
        j = json.load(f)
    assert j["gains"] == tuned["gains"]
    assert j["best"]["objective"] == tuned["best"]["objective"]


def test_out_writes_the_folder_and_bad_options_raise(tmp_path):
    s = contrail.load_scenario(None, QUICK)
    r = contrail.tune(s, controller="lbr", samples=2, evaluations=3, gains=["lambda"],
                      bounds={"lambda": (0.5, 5.0)}, out=tmp_path / "lbr", figures=False)
    assert list(r["gains"]) == ["lambda"]
    assert 0.5 <= r["gains"]["lambda"] <= 5.0
    for f in ("tuned.yaml", "tune.json", "history.csv"):
        assert os.path.exists(tmp_path / "lbr" / f)
    with pytest.raises(contrail.Error, match="no tunable gain 'J'"):
        contrail.tune(s, controller="lbr", samples=2, evaluations=2, gains=["J"])
    with pytest.raises(contrail.Error, match="--input-limit: expected 2 values"):
        contrail.tune(s, controller="cbr", samples=2, evaluations=2, input_limit=[1, 2, 3])


def test_sweep_from_python_equals_the_cli(cli, tmp_path):
    s = contrail.load_scenario(None, {"simulation.horizon": 1, "metrics.t_a": 0.5})
    r = contrail.sweep(s, grid={"controllers.cbr.eps": [2, 8], "controllers.cbr.J": [100, [400, 300]]},
                       samples=2, out=tmp_path / "py", threads=2)
    assert r["summary"]["points"] == 4 and len(r["rows"]) == 8
    assert r["rows"][2]["controllers.cbr.J"] == "[400, 300]"
    assert r["rows"][0]["ok"] == 2.0 and r["rows"][0]["status"] == "ok"
    run_cli(cli, "sweep", "--set", "simulation.horizon=1", "--set", "metrics.t_a=0.5",
            "--grid", "controllers.cbr.eps=[2, 8]", "--grid", "controllers.cbr.J=[100, [400, 300]]",
            "--samples", "2", "--out", str(tmp_path / "cli"), "-q")
    with open(tmp_path / "py" / "sweep.csv") as a, open(tmp_path / "cli" / "sweep.csv") as b:
        assert a.read() == b.read()
