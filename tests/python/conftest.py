"""Shared fixtures of the Python tests (run by ctest: tests/CMakeLists.txt sets
PYTHONPATH to the build tree's package and CONTRAIL_CLI to the CLI)."""

import csv
import os
import subprocess

import numpy as np
import pytest

import contrail

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


@pytest.fixture(scope="session")
def cli():
    path = os.environ.get("CONTRAIL_CLI")
    if not path or not os.path.exists(path):
        pytest.fail("CONTRAIL_CLI must name the built contrail CLI (ctest sets it)")
    return path


def run_cli(cli, *args, check=True):
    r = subprocess.run([cli, *args], capture_output=True, text=True)
    if check and r.returncode != 0:
        raise AssertionError(f"contrail {' '.join(args)} failed ({r.returncode}): {r.stderr}")
    return r


def read_csv(path):
    """A CSV as (header, rows of strings)."""
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    return rows[0], rows[1:]


def numbers(rows):
    """Rows of number strings as a float array (empty fields are NaN)."""
    return np.array([[float(x) if x != "" else np.nan for x in r] for r in rows])


@pytest.fixture(scope="session")
def paper():
    return contrail.load_scenario()
