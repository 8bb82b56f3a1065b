"""The documented install: pip install --no-build-isolation ./python, without a
package index, here from the already built extension (CONTRAIL_BUILD_DIR)."""

import os
import subprocess
import sys

import pytest

from conftest import REPO


def test_pip_install_from_the_source_tree(tmp_path):
    build = os.environ.get("CONTRAIL_BUILD_DIR")
    if not build:
        pytest.fail("CONTRAIL_BUILD_DIR must name the CMake build folder (ctest sets it)")
    target = tmp_path / "site"
    env = dict(os.environ, CONTRAIL_BUILD_DIR=build, PIP_NO_INDEX="1")
    env.pop("PYTHONPATH", None)
    r = subprocess.run(
        [sys.executable, "-m", "pip", "install", "--no-build-isolation", "--no-deps", "--no-index", "--target",
         str(target), os.path.join(REPO, "python")],
        capture_output=True, text=True, env=env, timeout=300,
    )
    assert r.returncode == 0, r.stdout + r.stderr
    env["PYTHONPATH"] = str(target)
    code = "import contrail; r = contrail.run(controllers=['cbr']); print(contrail.__file__, r['cbr'].status)"
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    path, status = r.stdout.split()
    assert path.startswith(str(target)) and status == "ok"
    for f in ("py.typed", "_contrail.pyi"):
        assert (target / "contrail" / f).exists()
    # The URDF parser module travels in the package, and a URDF robot loads it
    # from there (not from the build tree).
    assert (target / "contrail" / "libcontrail_urdf_parser.so").exists()
    code = ("import contrail; s = contrail.load_scenario(%r); print(s.model.dof)"
            % os.path.join(REPO, "examples", "iiwa14_payload.yaml"))
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                       env=dict(env, LD_DEBUG="files"), cwd=tmp_path)
    assert r.returncode == 0, r.stderr[-2000:]
    assert r.stdout.split()[-1] == "7"
    loaded = [line for line in r.stderr.splitlines() if "libcontrail_urdf_parser.so" in line and "dynamically loaded" in line]
    assert loaded and str(target / "contrail" / "libcontrail_urdf_parser.so") in loaded[0], loaded
