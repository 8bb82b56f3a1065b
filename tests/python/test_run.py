"""contrail.run from Python against the CLI's files: the same trajectory to the last digit."""

import json
import os

import numpy as np
import pytest

import contrail
from conftest import numbers, read_csv, run_cli


@pytest.fixture(scope="module")
def cli_run(cli, tmp_path_factory):
    out = tmp_path_factory.mktemp("cli") / "run"
    run_cli(cli, "run", "--no-figures", "--out", str(out))
    return out


@pytest.fixture(scope="module")
def py_run(paper):
    return contrail.run(paper)


def test_names_and_status(py_run, paper):
    assert list(py_run) == paper.controllers == ["cbr", "lbr"]
    for r in py_run.values():
        assert r.ok and r.status == "ok" and r.t_end == pytest.approx(10.0)


def test_trajectory_equals_cli_csv_to_the_last_digit(py_run, cli_run):
    for name, r in py_run.items():
        header, rows = read_csv(cli_run / name / "trajectory.csv")
        assert header == r.columns
        ref = numbers(rows)
        assert ref.shape == r.data.shape
        # The CLI writes each double in its shortest round-trip form: parsing
        # it back gives the very double, so equality is exact.
        assert np.array_equal(ref, r.data), f"{name}: max diff {np.max(np.abs(ref - r.data))}"


def test_named_arrays_are_views_of_the_columns(py_run):
    r = py_run["cbr"]
    n = r.dof
    assert r.t.shape == (len(r.data),) and r.q.shape == (len(r.data), n)
    np.testing.assert_array_equal(r.e, r.q - r.qr)
    np.testing.assert_array_equal(r.de, r.dq - r.dqr)
    assert not r.data.flags.writeable


def test_metrics_equal_cli_summary(py_run, cli_run):
    for name, r in py_run.items():
        with open(cli_run / name / "summary.json") as f:
            cli = json.load(f)
        assert r.metrics == cli["metrics"]
        assert r.contraction == cli["contraction"]
        assert r.summary["status"] == cli["status"]


def test_controller_subset_and_threads(paper, py_run):
    only = contrail.run(paper, controllers=["lbr"], threads=1)
    assert list(only) == ["lbr"]
    np.testing.assert_array_equal(only["lbr"].data, py_run["lbr"].data)


def test_out_writes_the_cli_folder(paper, cli_run, tmp_path):
    out = tmp_path / "py"
    res = contrail.run(paper, out=out, figures=False)
    for name in res:
        with open(out / name / "trajectory.csv") as a, open(cli_run / name / "trajectory.csv") as b:
            assert a.read() == b.read()
    assert (out / "scenario.yaml").exists()


def test_overrides_change_the_run(paper):
    short = contrail.run(contrail.load_scenario(None, {"simulation.horizon": 1.0}), controllers=["cbr"])
    assert short["cbr"].t_end == pytest.approx(1.0)
    assert short["cbr"].t[-1] == pytest.approx(1.0)


def test_progress_callback_reports_fractions(paper):
    events = []
    contrail.run(contrail.load_scenario(None, {"simulation.horizon": 2.0}), controllers=["cbr"], progress=events.append)
    assert events, "no progress reported"
    assert all(e["study"] == "run" for e in events)
    assert events[-1]["message"].startswith("cbr: ok")


def test_scenario_from_string_and_dict_and_path(paper, tmp_path):
    text = paper.yaml
    a = contrail.load_scenario(text)
    p = tmp_path / "s.yaml"
    p.write_text(text)
    b = contrail.load_scenario(p)
    c = contrail.load_scenario(str(p))
    assert a.name == b.name == c.name == paper.name
    assert b.source == str(p)
    d = contrail.load_scenario(
        {
            "name": "dict",
            "model": {"type": "linear", "dof": 1, "parameters": {"m1": 1.0, "d1": 0.5, "k1": 2.0}},
            "reference": {"type": "sinusoid", "sin": [0.1], "omega": [1.0]},
            "simulation": {"horizon": 1.0},
            "controllers": [{"name": "ct", "type": "computed_torque", "Kp": [[25]], "Kd": [[10]]}],
        }
    )
    assert d.name == "dict" and d.controllers == ["ct"]
    r = contrail.run(d)
    assert r["ct"].ok


def test_numpy_values_in_overrides():
    s = contrail.load_scenario(None, {"controllers.cbr.J": [np.float32(300), np.int64(400)], "simulation.horizon": np.float64(1.5)})
    assert s.horizon == 1.5
    np.testing.assert_array_equal(s.controller("cbr").traits["parameters"]["J"], np.diag([300.0, 400.0]))
    with pytest.raises(contrail.ScenarioError, match="cannot express"):
        contrail.load_scenario(None, {"simulation.horizon": object()})
