"""Bad inputs raise contrail.ScenarioError with the CLI's located message; nothing
crashes the interpreter (each case also runs in a child interpreter)."""

import subprocess
import sys

import pytest

import contrail
from conftest import run_cli

BAD = [
    # (overrides or text, fragment of the message)
    ({"model.parameters.M": -1.0}, "model.parameters.M: must be > 0"),
    ({"model.R": [[1, 0], [2, 0]]}, "model.R"),
    ({"simulation.horizon": "abc"}, "simulation.horizon"),
    ({"controllers.cbr.J": [[1, 2], [3]]}, "controllers.cbr.J"),
    ({"no_such_section.x": 1}, "no_such_section"),
]


@pytest.mark.parametrize("overrides,fragment", BAD)
def test_bad_overrides_raise_scenario_error(overrides, fragment):
    with pytest.raises(contrail.ScenarioError, match=fragment.replace(".", r"\.")):
        contrail.load_scenario(None, overrides)


def test_message_is_the_clis(cli, tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text(contrail.default_scenario_yaml().replace("M: 10", "M: -10", 1))
    r = run_cli(cli, "run", str(bad), "--out", str(tmp_path / "out"), check=False)
    assert r.returncode == 2
    with pytest.raises(contrail.ScenarioError) as exc:
        contrail.load_scenario(bad)
    assert str(exc.value) in r.stderr
    assert str(exc.value).startswith(f"{bad}:")
    assert not (tmp_path / "out").exists()


def test_malformed_yaml_text_and_missing_file(tmp_path):
    with pytest.raises(contrail.ScenarioError, match=r"<string>:\d+:\d+"):
        contrail.load_scenario("model: [unclosed\nname: x\n")
    with pytest.raises(contrail.ScenarioError, match="cannot open"):
        contrail.load_scenario(tmp_path / "missing.yaml")
    with pytest.raises(contrail.ScenarioError, match="expected None, a path"):
        contrail.load_scenario(42)


def test_scenario_error_is_a_value_error_and_a_contrail_error():
    assert issubclass(contrail.ScenarioError, ValueError)
    assert issubclass(contrail.ScenarioError, contrail.Error)
    assert issubclass(contrail.NumericalError, contrail.Error)


CHILD = r"""
import contrail, numpy as np
cases = [
    lambda: contrail.load_scenario(None, {"model.parameters.m": 0}),
    lambda: contrail.load_scenario("{{{"),
    lambda: contrail.run(None, controllers=["nope"]),
    lambda: contrail.montecarlo(None, samples=-3),
    lambda: contrail.load_scenario().model.N(np.zeros((2, 7))),
    lambda: contrail.load_scenario().controller("cbr").compute(0, [1], [1], [1], [1], [1]),
    lambda: contrail.rate(None, min_rate=10, max_rate=1),
    lambda: contrail.certify(None, samples=-1),
]
for c in cases:
    try:
        c()
        print("no error")
    except contrail.Error as e:
        print(type(e).__name__)
"""


def test_bad_calls_never_crash_the_interpreter():
    r = subprocess.run([sys.executable, "-c", CHILD], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    lines = r.stdout.split()
    assert lines == ["ScenarioError"] * 8, r.stdout + r.stderr
