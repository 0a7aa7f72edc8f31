"""One study definition: built once from a file or from Python arguments, carried
whole into the run, and recorded so that the result re-creates its own study."""

import json

import numpy as np
import pytest
import xarray as xr

import dualrotor_jax as dj
from dualrotor_jax._study.study_file import parse_study

SPEEDS = np.array([640.0, 680.0, 720.0])
CHEAP = dj.SweepConfig(settle_time=0.1, record_revolutions=5)

FILE = {
    "study": {"name": "record", "mode": "product", "chunk_size": 3},
    "grid": {"e1": ["3 um", "4 um"], "nu": ["5 cSt", "8 cSt"]},
    "speeds": {"values": SPEEDS.tolist()},
    "params": {"Kb": "1.2e8 N/m^(10/9)", "lambda": 1.25, "delta0": "8 um"},
    "solver": {"settle_time": "0.1 s", "record_revolutions": 5},
    "plot": {"vars": ["T_r"]},
}


@pytest.fixture(scope="module")
def study():
    return parse_study(FILE, "record.toml")


@pytest.fixture(scope="module")
def result(study):
    return dj.run_study(study)


def test_file_and_python_arguments_build_the_same_definition(study):
    """The [params] overrides (by symbol, with units) become the base set, and the
    same study defined from Python has the same record and digest."""
    assert float(study.base.bearing.Kb) == 1.2e8 and float(study.base.operating.lam) == 1.25
    assert study.overrides == {"Kb": 1.2e8, "lam": 1.25, "delta0": 8e-6}
    python = dj.define_study(
        {"e1": [3e-6, 4e-6], "nu": [5e-6, 8e-6]}, SPEEDS,
        params=dj.default_params(Kb=1.2e8, lam=1.25, delta0=8e-6), config=CHEAP, chunk_size=3,
        name="record", plot_vars=["T_r"],
    )
    assert python.overrides == study.overrides  # recorded as what differs from the defaults
    assert python.digest() == study.digest()


def test_the_record_re_creates_the_study(study, result):
    """attrs['study'] holds everything to re-run it, [params] overrides included:
    the re-created study has the same digest and gives the same result bitwise."""
    record = json.loads(result.attrs["study"])
    assert record["params"] == {"Kb": 1.2e8, "lam": 1.25, "delta0": 8e-6}
    again = dj.StudyDefinition.from_record(result.attrs["study"])
    assert again.digest() == study.digest() == result.attrs["study_digest"]
    assert again.base == study.base and again.config == study.config and again.grid == study.grid
    rerun = dj.run_study(again)
    for name in result.data_vars:
        np.testing.assert_array_equal(rerun[name].values, result[name].values, err_msg=name)


def test_the_base_parameters_are_those_of_the_overrides(result):
    """The result's dynamics are those of the overridden base (lam = 1.25 moves the
    HP speed): the recorded parameters say so and the speed ratio shows in Q_v."""
    params = json.loads(result.attrs["parameters"])
    assert params["lam"]["value"] == 1.25 and params["Kb"]["value"] == 1.2e8
    alone = dj.sweep(dj.default_params(Kb=1.2e8, lam=1.25, delta0=8e-6, e1=4e-6, nu="8 cSt"), SPEEDS, config=CHEAP)
    np.testing.assert_array_equal(alone.heat_viscous.values, result.heat_viscous.sel(e1=4e-6, nu=8e-6).values)


def test_replace_validates_again(study):
    smaller = study.replace(chunk_size=1, speeds=[650.0, 700.0])
    assert smaller.chunk_size == 1 and smaller.speeds.tolist() == [650.0, 700.0]
    assert smaller.overrides == study.overrides
    with pytest.raises(ValueError, match="strictly increasing"):
        study.replace(speeds=[700.0, 650.0])
    with pytest.raises(ValueError, match="chunk_size"):
        study.replace(chunk_size=0)


def test_run_study_takes_a_definition_whole(study):
    with pytest.raises(TypeError, match="come from the study definition"):
        dj.run_study(study, SPEEDS)


def test_one_at_a_time_record(tmp_path):
    tree = dj.run_study({"e2": [2e-6, 4e-6], "T_inf": [20.0, 40.0]}, SPEEDS[:2], mode="one-at-a-time",
                        config=CHEAP, params=dj.default_params(delta0="8 um"))
    assert isinstance(tree, xr.DataTree)
    root = json.loads(tree.attrs["study"])
    assert root["grid"] == {"e2": [2e-6, 4e-6], "T_inf": [20.0, 40.0]} and root["params"] == {"delta0": 8e-6}
    child = json.loads(tree["e2"].attrs["study"])
    assert child["grid"] == {"e2": [2e-6, 4e-6]} and child["params"] == {"delta0": 8e-6}
    assert dj.StudyDefinition.from_record(root).digest() == tree.attrs["study_digest"]


def test_plot_vars_take_paper_symbols_and_order_variables():
    """[plot] vars reads names as `dualrotor plot --var` does: paper symbols (F_b) and the
    order-tracking variables are plottable; an unknown name is refused with a hint."""
    from dualrotor_jax._study.definition import check_plot_vars

    assert check_plot_vars(["F_b", "order_amplitude_lp", "T_r"]) == ("F_b", "order_amplitude_lp", "T_r")
    with pytest.raises(dj.InputError, match="Did you mean"):
        check_plot_vars(["order_amplitude_l"])
