"""MkDocs hooks: the pages generated at build time.

- ``api.md``: one mkdocstrings entry per public name of ``dualrotor_jax`` (read from
  its ``__init__.py``), grouped by the package room it is defined in, so that a new
  public name appears without editing the page;
- ``performance.md``: the tables of ``benchmarks/results/*.json``
  (``docs/gen_performance.py``);
- ``examples/*.ipynb``: the example notebooks, rendered with their committed outputs;
- ``findings.md``: a placeholder saying how to generate the page, where
  ``docs/findings.md`` (written by ``studies/paper_findings.py``) does not exist.
"""

from __future__ import annotations

import ast
import importlib.util
import pathlib
import tempfile

from mkdocs.plugins import event_priority
from mkdocs.structure.files import File

ROOT = pathlib.Path(__file__).resolve().parents[1]

ROOMS = {
    "_params": "Parameters and units",
    "_physics": "Physics: Eqs. (1)-(2)",
    "_engine": "Engine: solver settings, status, compilation cache",
    "_results": "Results and files",
    "_thermal": "Thermal model: Eqs. (4)-(15)",
    "_analysis": "Analyses: jumps, Campbell, operating points",
    "_study": "Sweeps and studies",
    "_plot": "Figures",
}


def public_names() -> dict[str, list[str]]:
    """The public names re-exported by ``dualrotor_jax/__init__.py`` (its imports for type
    checkers: the same names its module ``__getattr__`` loads on first use), by room."""
    tree = ast.parse((ROOT / "dualrotor_jax" / "__init__.py").read_text())
    rooms: dict[str, list[str]] = {}
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.level == 1 and node.module:
            room = node.module.split(".")[0]
            for alias in node.names:
                name = alias.asname or alias.name
                if room in ROOMS and not name.startswith("_") and name not in rooms.get(room, []):
                    rooms.setdefault(room, []).append(name)
    return {room: rooms[room] for room in ROOMS if room in rooms}


def api_page() -> str:
    lines = [
        "# API reference",
        "",
        "Every public name of `dualrotor_jax` (`import dualrotor_jax as dj`), generated from "
        "the docstrings. Units are SI unless a docstring says otherwise; speeds in rad/s.",
        "",
    ]
    for room, names in public_names().items():
        lines += [f"## {ROOMS[room]}", ""]
        lines += [f"::: dualrotor_jax.{name}\n" for name in names]
    return "\n".join(lines) + "\n"


FINDINGS_PLACEHOLDER = """# The paper's findings

This page is generated from a run of the paper's study by `studies/paper_findings.py`,
which writes it as `docs/findings.md`; `python studies/paper_findings.py --help` says how.
It has not been generated in this checkout.
"""


def _performance_page() -> str:
    spec = importlib.util.spec_from_file_location("gen_performance", ROOT / "docs" / "gen_performance.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.render()


@event_priority(100)  # before mkdocs-jupyter turns notebooks into pages
def on_files(files, config):
    generated = {"api.md": api_page(), "performance.md": _performance_page()}
    if not (ROOT / "docs" / "findings.md").exists():
        generated["findings.md"] = FINDINGS_PLACEHOLDER
    # written to files (not passed as content): mkdocs-jupyter re-creates the File objects
    # from their source paths
    folder = pathlib.Path(tempfile.mkdtemp(prefix="dualrotor-docs-"))
    for uri, content in generated.items():
        (folder / uri).write_text(content)
        files.append(File.generated(config, uri, abs_src_path=str(folder / uri)))
    for notebook in sorted((ROOT / "examples").glob("*.ipynb")):
        # a plain File rooted at the repository (mkdocs-jupyter wraps it; it cannot wrap a
        # generated one), so the page is examples/NAME.ipynb as in the repository
        files.append(File(f"examples/{notebook.name}", str(ROOT), config["site_dir"], config["use_directory_urls"]))
    return files
