"""The example notebook runs top to bottom, and is stored as it renders: inline
figures (no backend forced), committed with its outputs."""

import json
import os
import pathlib

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"


@pytest.mark.slow  # runs the notebook's study in a kernel: 75 s on 2 cores (the suite's budget)
@pytest.mark.parametrize("name", ["slicing_a_study.ipynb"])
def test_notebook_executes(name, monkeypatch):
    import nbformat
    from nbclient import NotebookClient

    # the kernel imports this checkout's package, as examples/regenerate.py does
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join([str(ROOT), *filter(None, [os.environ.get("PYTHONPATH")])]))
    nb = nbformat.read(EXAMPLES / name, as_version=4)
    NotebookClient(nb, timeout=900, kernel_name="python3", resources={"metadata": {"path": str(EXAMPLES)}}).execute()
    outputs = [o for cell in nb.cells if cell.cell_type == "code" for o in cell.get("outputs", [])]
    assert not [o for o in outputs if o.get("output_type") == "error"]
    assert sum("image/png" in o.get("data", {}) for o in outputs) >= 4  # the gallery rendered inline
    streams = "".join(o.get("text", "") for o in outputs if o.get("output_type") == "stream")
    assert "compile: done in" in streams and "dynamics: 100%" in streams and "IProgress" not in streams


@pytest.mark.parametrize("name", ["slicing_a_study.ipynb"])
def test_notebook_is_committed_with_its_outputs(name):
    nb = json.loads((EXAMPLES / name).read_text())
    code = [c for c in nb["cells"] if c["cell_type"] == "code"]
    source = "".join("".join(c["source"]) for c in code)
    assert "%matplotlib inline" in source and "matplotlib.use" not in source
    assert all(c.get("outputs") for c in code), "regenerate with: python examples/regenerate.py"
    assert sum("image/png" in o.get("data", {}) for c in code for o in c["outputs"]) >= 4
