"""The dualrotor command line end to end on a tiny study, and its error lines."""

import json

import numpy as np
import pytest

import dualrotor_jax as dj
from dualrotor_jax._cli.main import main

TINY = """
[study]
name = "tiny"
[grid]
e1 = ["3 um", "4 um"]
delta0 = ["8 um", "10 um"]
[speeds]
values = [400, 450, 500]
[solver]
settle_time = "0.1 s"
record_revolutions = 5
[plot]
vars = ["dynamic_load", "T_r"]
"""


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory):
    d = tmp_path_factory.mktemp("cli")
    study = d / "tiny.toml"
    study.write_text(TINY)
    out = d / "tiny.h5"
    rc = main(["run", str(study), "-o", str(out), "--plot", str(d / "figs"), "--no-progress"])
    return d, study, out, rc


def test_run_writes_file_and_figures(tiny_run, capsys):
    d, study, out, rc = tiny_run
    assert rc == 0 and out.is_file()
    ds = dj.load(out)
    assert ds.T_r.dims == ("e1", "delta0", "direction", "speed")
    assert sorted(p.name for p in (d / "figs").iterdir()) == ["tiny_T_r.png", "tiny_dynamic_load.png"]
    assert json.loads(ds.attrs["study"])["name"] == "tiny" and len(ds.attrs["study_digest"]) == 16


def test_result_equals_the_python_api(tiny_run):
    _, _, out, _ = tiny_run
    ds = dj.load(out)
    api = dj.run_study({"e1": [3e-6, 4e-6], "delta0": [8e-6, 1e-5]}, [400.0, 450.0, 500.0],
                       config=dj.SweepConfig(settle_time=0.1, record_revolutions=5))
    np.testing.assert_array_equal(ds.dynamic_load.values, api.dynamic_load.values)


def test_info_and_plot(tiny_run, capsys, tmp_path):
    _, _, out, _ = tiny_run
    assert main(["info", str(out)]) == 0
    text = capsys.readouterr().out
    assert "delta0" in text and "status: all points ok" in text and "4 dynamic member(s)" in text
    assert main(["plot", str(out), "--var", "heat_total", "-o", str(tmp_path)]) == 0
    assert (tmp_path / "tiny_heat_total.png").is_file()
    assert main(["plot", str(out), "--var", "nonsense", "-o", str(tmp_path)]) == 2
    assert "no variable 'nonsense'" in capsys.readouterr().err


def test_existing_output_needs_force(tiny_run, capsys):
    _, study, out, _ = tiny_run
    before = out.read_bytes()
    assert main(["run", str(study), "-o", str(out), "--no-progress"]) == 2
    assert "--force" in capsys.readouterr().err
    assert out.read_bytes() == before


def test_bad_thread_count_is_refused(tiny_run, tmp_path, capsys):
    _, study, _, _ = tiny_run
    assert main(["run", str(study), "-o", str(tmp_path / "t.h5"), "--threads", "0", "--no-progress"]) == 2
    assert "--threads 0" in capsys.readouterr().err
    assert not (tmp_path / "t.h5").exists()


BAD = {
    "unknown parameter": ('[grid]\ndelta = ["3 um"]\n', "Did you mean 'delta0'"),
    "bad unit": ('[grid]\ndelta0 = ["3 kg"]\n', "cannot be converted"),
    "unreadable unit": ('[grid]\ndelta0 = ["3 furlongs per fortnight squared"]\n', "delta0"),
    "empty grid": ("[grid]\ndelta0 = []\n", "empty"),
    "non-monotonic speeds": ("[speeds]\nvalues = [400, 500, 450]\n", "strictly increasing"),
    "negative step": ('[speeds]\nstart = "400 rad/s"\nstop = "500 rad/s"\nstep = "-10 rad/s"\n', "step"),
    "unknown section": ("[grids]\ndelta0 = [1e-5]\n", "Did you mean 'grid'"),
    "unknown solver key": ("[solver]\nsettle = 0.3\n", "Did you mean 'settle_time'"),
    "bad mode": ('[study]\nmode = "prodcut"\n', "Did you mean 'product'"),
    "bad parameter value": ("[params]\nNb = 2\n", "Nb"),
    "duplicate values": ("[grid]\nKb = [1e8, 1e8]\n", "duplicate"),
    "not toml": ("[grid\n", "not valid TOML"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_study_files_give_one_error_line_before_compiling(case, tmp_path, capsys, compiled_programs):
    text, match = BAD[case]
    path = tmp_path / "bad.toml"
    path.write_text(text)
    assert main(["run", str(path), "-o", str(tmp_path / "x.h5"), "--no-progress"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("dualrotor: error:") and len(err.splitlines()) == 1
    assert match in err
    assert not len(compiled_programs)
    assert not (tmp_path / "x.h5").exists()


# -- the command as a user types it (a subprocess) ----------------------------------------
def _dualrotor(*args, env=None):
    import os
    import subprocess
    import sys

    full = {**os.environ, **(env or {})}
    return subprocess.run([sys.executable, "-m", "dualrotor_jax", *args], capture_output=True, text=True,
                          env=full, timeout=300)


@pytest.mark.parametrize("options", [("-q", "--no-cache"), ("-vv", "--debug")])
@pytest.mark.parametrize("where", ["before", "after"])
def test_global_options_either_side_of_the_subcommand(where, options, tmp_path):
    missing = str(tmp_path / "missing.toml")
    args = [*options, "run", missing] if where == "before" else ["run", missing, *options]
    done = _dualrotor(*args)
    assert done.returncode == 2, (args, done.stderr)
    last = done.stderr.strip().splitlines()[-1]
    assert last.startswith("dualrotor: error:") and "missing.toml" in last, (args, done.stderr)
    assert ("Traceback" in done.stderr) == ("--debug" in options)  # --debug shows the refusal's traceback


def test_quiet_and_verbose_exclude_each_other_across_the_subcommand(tmp_path):
    done = _dualrotor("-q", "run", str(tmp_path / "x.toml"), "-v")
    assert done.returncode == 2 and "not allowed with" in done.stderr


def test_help_names_the_cache_of_this_environment(tmp_path):
    cache = tmp_path / "xdg"
    text = _dualrotor("run", "--help", env={"XDG_CACHE_HOME": str(cache), "COLUMNS": "1000"}).stdout
    assert f"({cache / 'dualrotor-jax' / 'jax'};" in text
    assert "~/.cache" not in text


def test_params_lists_every_parameter_with_value_unit_bound_and_source(tmp_path):
    out = tmp_path / "params.csv"
    done = _dualrotor("params", "--param", 'delta0="6 um"', "--csv", str(out), "-q")
    assert done.returncode == 0, done.stderr
    lines = done.stdout.splitlines()
    assert lines[0].split()[:5] == ["name", "group", "symbol", "value", "unit"]
    delta0 = next(line for line in lines if line.startswith("delta0 "))
    assert " 6  µm " in delta0 and "0 to 1000" in delta0 and "given" in delta0
    import pandas as pd

    table = pd.read_csv(out).set_index("name")  # the file keeps SI
    assert table.loc["delta0", "value"] == 6e-6 and table.loc["delta0", "unit"] == "m"
    assert len(table) == len(dj.parameter_metadata())
