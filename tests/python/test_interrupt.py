"""Long calls release the GIL and stop cleanly on Ctrl-C (KeyboardInterrupt,
no half-written output folder)."""

import json
import os
import signal
import subprocess
import sys
import threading
import time

import pytest

import contrail

CHILD = r"""
import sys, time, contrail
kind, out = sys.argv[1], sys.argv[2]
print("started", flush=True)
t = time.monotonic()
try:
    if kind == "montecarlo":
        contrail.montecarlo(None, samples=100000, threads=2)
    else:
        contrail.run(contrail.load_scenario(None, {"simulation.horizon": 100000, "simulation.output_dt": 1.0}), out=out)
    print("finished")
except KeyboardInterrupt:
    print(f"interrupted after {time.monotonic() - t:.2f} s", flush=True)
"""


def interrupt(kind, tmp_path):
    out = tmp_path / "out"
    p = subprocess.Popen(
        [sys.executable, "-c", CHILD, kind, str(out)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )
    assert p.stdout.readline().strip() == "started"
    time.sleep(1.5)
    sent = time.monotonic()
    p.send_signal(signal.SIGINT)
    stdout, stderr = p.communicate(timeout=60)
    stopped = time.monotonic() - sent
    assert p.returncode == 0, stderr
    assert stdout.startswith("interrupted after"), stdout + stderr
    assert stopped < 10.0, f"took {stopped:.1f} s to stop"
    return out


def test_ctrl_c_stops_a_monte_carlo_study(tmp_path):
    interrupt("montecarlo", tmp_path)


def test_ctrl_c_stops_a_run_and_leaves_only_whole_files(tmp_path):
    """As the CLI does: the folder is committed whole, each run marked interrupted."""
    out = interrupt("run", tmp_path)
    assert not [p for p in os.listdir(tmp_path) if p.startswith(".")], os.listdir(tmp_path)
    for name in ("cbr", "lbr"):
        with open(out / name / "summary.json") as f:
            summary = json.load(f)
        assert summary["status"] == "interrupted"
        with open(out / name / "trajectory.csv") as f:
            text = f.read()
        assert text.endswith("\n")
        last = text.splitlines()[-1].split(",")
        assert float(last[0]) == pytest.approx(summary["t_end"], abs=1.0)


def test_the_gil_is_released_during_a_run():
    """Another Python thread keeps running while contrail.run works."""
    ticks = []
    stop = threading.Event()

    def ticker():
        while not stop.is_set():
            ticks.append(time.monotonic())
            time.sleep(0.005)

    th = threading.Thread(target=ticker)
    th.start()
    try:
        t0 = time.monotonic()
        contrail.run(contrail.load_scenario(None, {"simulation.horizon": 400}))
        t1 = time.monotonic()
    finally:
        stop.set()
        th.join()
    during = [t for t in ticks if t0 < t < t1]
    # With the GIL held the ticker could not run at all during the call.
    assert t1 - t0 > 0.05
    assert len(during) >= 0.3 * (t1 - t0) / 0.005, (len(during), t1 - t0)
