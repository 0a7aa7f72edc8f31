"""A fast start: ``import dualrotor_jax`` loads what a name needs when it is first used,
and the command line refuses bad input before it imports the engine, the datasets or
the plots. Checked in fresh interpreters, by what each one has imported."""

import ast
import json
import pathlib
import subprocess
import sys
import textwrap

import pytest

import dualrotor_jax as dj

ROOT = pathlib.Path(__file__).resolve().parents[1]
#: Imported only by what uses them: plotting, tables and the unit registry.
ON_USE = ("matplotlib", "pandas", "pint")
#: Not needed to parse arguments or to check a study file.
HEAVY = ("xarray", "h5py", "h5netcdf", "diffrax", "matplotlib", "pandas", "distributed", "tqdm")


def _loaded_after(code: str, modules, cwd=None) -> dict:
    """Run ``code`` in a fresh interpreter; which of ``modules`` it left imported, and
    what ``code`` stored in the variable ``rc``."""
    probe = textwrap.dedent(code) + textwrap.dedent(f"""
        import json, sys
        print(json.dumps({{"rc": globals().get("rc"), "loaded": [m for m in {list(modules)!r} if m in sys.modules]}}))
        """)
    run = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, timeout=120, cwd=cwd)
    assert run.returncode == 0, run.stderr[-3000:]
    return json.loads(run.stdout.strip().splitlines()[-1])


def test_import_loads_no_plotting_tables_or_units():
    out = _loaded_after("import dualrotor_jax", ON_USE + ("jax", "xarray"))
    assert out["loaded"] == []


def test_a_public_name_loads_its_module_on_first_use():
    out = _loaded_after("import dualrotor_jax as dj\nassert callable(dj.plot_map)", ("matplotlib", "pint"))
    assert out["loaded"] == ["matplotlib"]


def _type_checking_names() -> set[str]:
    tree = ast.parse((ROOT / "dualrotor_jax" / "__init__.py").read_text())
    block = next(n for n in tree.body if isinstance(n, ast.If) and getattr(n.test, "id", None) == "TYPE_CHECKING")
    return {alias.asname or alias.name for node in block.body for alias in node.names}


def test_every_public_name_resolves_and_is_listed():
    names = set(dj.__all__) - {"__version__"}
    assert names == _type_checking_names(), "the TYPE_CHECKING block and __all__ name different things"
    assert set(dj.__all__) <= set(dir(dj))
    for name in dj.__all__:
        assert getattr(dj, name) is not None
    assert dj.Params.__module__ == "dualrotor_jax._params.groups"
    with pytest.raises(AttributeError, match="no attribute 'no_such_name'"):
        dj.no_such_name  # noqa: B018


@pytest.mark.parametrize("argv, expect_rc", [
    (["run", "bad.toml"], 2),
    (["run", "broken.toml"], 2),
    (["run", "--bogus"], 2),
    (["--help"], 0),
])
def test_the_command_line_refuses_before_loading_the_engine(argv, expect_rc, tmp_path):
    """A refused study file, a bad option and ``--help`` answer before xarray, diffrax
    or matplotlib are imported."""
    (tmp_path / "bad.toml").write_text('[study]\nname = "bad"\n[params]\nbogus = 1\n')
    (tmp_path / "broken.toml").write_text('[study\nname = "broken"\n')
    code = f"""
        from dualrotor_jax._cli import main
        try:
            rc = main({argv!r})
        except SystemExit as exc:
            rc = exc.code
        """
    out = _loaded_after(code, HEAVY, cwd=tmp_path)
    assert out["rc"] == expect_rc
    assert out["loaded"] == []
