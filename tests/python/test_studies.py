"""contrail.certify and contrail.rate against the CLI's certificate.json and rate.json."""

import json
import math

import pytest

import contrail
from conftest import run_cli

SHORT = {"simulation.horizon": 2.0}


def strip_timing(x):
    """The document without wall times and figure notes (they differ run to run)."""
    if isinstance(x, dict):
        return {k: strip_timing(v) for k, v in x.items() if "wall_time" not in k and not k.endswith("time_s") and k not in ("figure_notes", "figures")}
    if isinstance(x, list):
        return [strip_timing(v) for v in x]
    return x


@pytest.fixture(scope="module")
def short_file(tmp_path_factory):
    p = tmp_path_factory.mktemp("studies") / "short.yaml"
    p.write_text(contrail.load_scenario(None, SHORT).yaml)
    return p


def test_certify_equals_the_cli_certificate(cli, short_file, tmp_path):
    run_cli(cli, "certify", str(short_file), "--out", str(tmp_path / "cli"))
    with open(tmp_path / "cli" / "certificate.json") as f:
        want = json.load(f)
    got = contrail.certify(short_file)
    assert strip_timing(got) == strip_timing(want)
    cbr = next(c for c in got["controllers"] if c["controller"] == "cbr")
    assert cbr["paper_condition"] is not None


def test_certify_with_out_writes_the_folder(short_file, tmp_path):
    got = contrail.certify(short_file, out=tmp_path / "py", samples=8)
    with open(tmp_path / "py" / "certificate.json") as f:
        assert strip_timing(json.load(f)) == strip_timing(got)


def test_rate_equals_the_cli(cli, short_file, tmp_path):
    args = dict(min_rate=50, max_rate=20000, relative_tol=0.1)
    run_cli(cli, "rate", str(short_file), "--min-rate", "50", "--max-rate", "20000", "--rel-tol", "0.1", "--out",
            str(tmp_path / "cli"))
    with open(tmp_path / "cli" / "rate.json") as f:
        want = {r["controller"]: r for r in json.load(f)["rates"]}
    got = contrail.rate(short_file, **args)
    assert set(got) == set(want) == {"cbr", "lbr"}
    for name, r in got.items():
        w = want[name]
        assert r["found"] == w["found"]
        assert r["rate"] == w["min_rate_hz"]
        failing = w["fastest_failing_rate_hz"]
        assert (math.isnan(r["failing_rate"]) and failing is None) or r["failing_rate"] == failing
        assert r["evaluations"] == w["evaluations"]
        assert r["tolerance"] == w["tolerance"]
    # CBR needs a fast loop (its gain is high), LBR tolerates the slowest rate searched.
    assert got["cbr"]["rate"] > 200 and got["lbr"]["rate"] == 50
