"""The examples run: the notebook executed with nbconvert (as a user would in
Jupyter) and its plain-script twin, both writing only to a temporary folder."""

import os
import subprocess
import sys

from conftest import REPO

EXAMPLES = os.path.join(REPO, "examples", "python")


def test_notebook_executes(tmp_path):
    out = tmp_path / "executed.ipynb"
    r = subprocess.run(
        [sys.executable, "-m", "nbconvert", "--to", "notebook", "--execute", "--ExecutePreprocessor.timeout=300",
         "--output", str(out), os.path.join(EXAMPLES, "paper.ipynb")],
        capture_output=True, text=True, cwd=tmp_path, timeout=600,
    )
    assert r.returncode == 0, r.stderr[-4000:]
    import nbformat

    nb = nbformat.read(str(out), as_version=4)
    outputs = [o for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", [])]
    assert not [o for o in outputs if o.get("output_type") == "error"]
    images = [o for o in outputs if "image/png" in o.get("data", {})]
    assert len(images) >= 4, f"expected Figs. 3-5 and a histogram, got {len(images)} images"


def test_script_writes_the_figures(tmp_path):
    r = subprocess.run([sys.executable, os.path.join(EXAMPLES, "paper.py"), "--out", str(tmp_path)],
                       capture_output=True, text=True, cwd=tmp_path, timeout=600)
    assert r.returncode == 0, r.stderr[-4000:]
    pngs = sorted(p.name for p in tmp_path.glob("*.png"))
    assert len(pngs) >= 4, pngs
    assert all((tmp_path / p).stat().st_size > 10000 for p in pngs)
