"""The example notebook runs top to bottom, is stored as it renders (inline figures, no
backend forced), and its committed outputs are those of the current code: executed
afresh, every text output (results, tables, reprs) equals the committed one."""

import difflib
import json
import os
import pathlib

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"


def text_outputs(nb) -> list[str]:
    """Every code cell's ``text/plain`` results, in order (progress streams and their
    timings left out): what a reader reads as the notebook's answers."""
    out = []
    for i, cell in enumerate(c for c in nb["cells"] if c["cell_type"] == "code"):
        for o in cell.get("outputs", []):
            if o.get("output_type") in ("execute_result", "display_data") and "text/plain" in o.get("data", {}):
                text = o["data"]["text/plain"]
                out.append(f"[code cell {i}]\n" + ("".join(text) if isinstance(text, list) else text))
    return out


@pytest.mark.slow  # runs the notebook in a kernel: a few minutes on 2 cores, most of it compiling
@pytest.mark.parametrize("name", ["slicing_a_study.ipynb"])
def test_notebook_executes_and_reproduces_its_committed_outputs(name, monkeypatch):
    import nbformat
    from nbclient import NotebookClient

    # the kernel imports this checkout's package, as examples/regenerate.py does
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join([str(ROOT), *filter(None, [os.environ.get("PYTHONPATH")])]))
    committed = json.loads((EXAMPLES / name).read_text())
    nb = nbformat.read(EXAMPLES / name, as_version=4)
    NotebookClient(nb, timeout=900, kernel_name="python3", resources={"metadata": {"path": str(EXAMPLES)}}).execute()
    outputs = [o for cell in nb.cells if cell.cell_type == "code" for o in cell.get("outputs", [])]
    assert not [o for o in outputs if o.get("output_type") == "error"]
    assert sum("image/png" in o.get("data", {}) for o in outputs) >= 4  # the gallery rendered inline
    streams = "".join(o.get("text", "") for o in outputs if o.get("output_type") == "stream")
    assert "compile: done in" in streams and "dynamics: 100%" in streams and "IProgress" not in streams
    fresh, stored = text_outputs(json.loads(nbformat.writes(nb))), text_outputs(committed)
    diff = "\n".join(difflib.unified_diff("\n".join(stored).splitlines(), "\n".join(fresh).splitlines(),
                                          "committed", "executed", lineterm=""))
    assert fresh == stored, f"regenerate with: python examples/regenerate.py\n{diff}"


@pytest.mark.parametrize("name", ["slicing_a_study.ipynb"])
def test_notebook_is_committed_with_its_outputs(name):
    nb = json.loads((EXAMPLES / name).read_text())
    code = [c for c in nb["cells"] if c["cell_type"] == "code"]
    source = "".join("".join(c["source"]) for c in code)
    assert "%matplotlib inline" in source and "matplotlib.use" not in source
    assert all(c.get("outputs") for c in code), "regenerate with: python examples/regenerate.py"
    assert sum("image/png" in o.get("data", {}) for c in code for o in c["outputs"]) >= 4
    assert len(text_outputs(nb)) >= 10  # the results a reader reads are stored as text
