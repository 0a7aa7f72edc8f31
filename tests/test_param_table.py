"""Parameters a person can read: a parameter set prints its values with units, and
the parameter table lists value, unit, bounds and source of every parameter."""

import numpy as np

import dualrotor_jax as dj


def test_a_parameter_set_prints_its_values_with_units():
    text = repr(dj.default_params(delta0="6 um"))
    assert "f64[]" not in text  # values, not array shapes
    assert "delta0=6 µm" in text and "m1=128.5 kg" in text and "Nb=24" in text and "T_inf=20 °C" in text
    assert repr(dj.default_params().bearing).startswith("BearingParams(")
    batch = dj.stack_params([dj.default_params(e1=f"{e} um") for e in (3, 4)])
    assert "e1=[3 4] µm" in repr(batch.operating)


def test_parameter_table_has_every_parameter_with_value_unit_bound_and_source():
    params = dj.default_params(delta0="6 um", Kb=2e8)
    table = dj.parameter_table(params)
    names = [m.name for m in dj.parameter_metadata()]
    assert list(table.index) == names
    assert {"value", "unit", "low", "high", "source", "symbol"} <= set(table.columns)
    assert table.loc["delta0", "value"] == 6.0 and table.loc["delta0", "unit"] == "µm"
    assert table.loc["delta0", "high"] == 1000.0  # the bound in the same unit: 1 mm
    assert table.loc["Kb", "source"].startswith("given (default 1e+08")
    assert table.loc["m1", "source"].startswith("calibrated")
    for name in names:  # SI value x display factor is the value shown
        si = float(np.asarray(params.get(name)))
        assert np.isclose(table.loc[name, "value"], si * (1e6 if table.loc[name, "unit"] in ("µm", "mm²/s") else 1.0))
    text = dj.format_parameter_table(params).splitlines()
    assert len(text) == 1 + len(names)
    assert text[0].split()[:5] == ["name", "group", "symbol", "value", "unit"]
    row = next(line for line in text if line.startswith("delta0 "))
    assert " 6  µm " in row and "0 to 1000" in row
