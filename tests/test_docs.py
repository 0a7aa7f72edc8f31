"""The documentation site builds with ``mkdocs build --strict``, and the strict build
refuses a broken link and an unresolved API reference (what a reader would meet as a
dead link)."""

import os
import pathlib
import shutil
import subprocess
import sys

ROOT = pathlib.Path(__file__).resolve().parents[1]


def _build(config_dir: pathlib.Path, site: pathlib.Path) -> subprocess.CompletedProcess:
    env = {**os.environ, "NO_MKDOCS_2_WARNING": "1"}
    return subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "-d", str(site)],
                          cwd=config_dir, env=env, capture_output=True, text=True, timeout=600)


def test_site_builds_strict(tmp_path):
    result = _build(ROOT, tmp_path / "site")
    assert result.returncode == 0, result.stdout + result.stderr
    site = tmp_path / "site"
    api = (site / "api" / "index.html").read_text()
    assert "dualrotor_jax.sweep" in api and "Run-up over" in api  # generated from the docstrings
    notebook = (site / "examples" / "slicing_a_study" / "index.html").read_text()
    assert "jp-OutputArea" in notebook  # rendered with its outputs, not executed
    performance = (site / "performance" / "index.html").read_text()
    assert "Machine:" in performance and "ci.json" in performance


def test_strict_build_refuses_broken_links_and_references(tmp_path):
    # a copy of the site's sources with one dead link and one reference to no object
    for name in ("dualrotor_jax", "examples", "benchmarks"):
        (tmp_path / name).symlink_to(ROOT / name)
    shutil.copy(ROOT / "mkdocs.yml", tmp_path / "mkdocs.yml")
    shutil.copytree(ROOT / "docs", tmp_path / "docs", ignore=shutil.ignore_patterns("figures"))
    (tmp_path / "docs" / "figures").symlink_to(ROOT / "docs" / "figures")
    page = tmp_path / "docs" / "glossary.md"
    page.write_text(page.read_text() + "\n[dead](no-such-page.md) and [`gone`][dualrotor_jax.no_such_name]\n")
    result = _build(tmp_path, tmp_path / "site")
    out = result.stdout + result.stderr
    assert result.returncode != 0
    assert "no-such-page.md" in out and "dualrotor_jax.no_such_name" in out
