"""Result files follow CF-1.10, checked by tools that know nothing of this package:
``pint`` reads every ``units`` attribute, ``cf_xarray`` decodes the bit fields, and the
parameters are typed attributes besides the JSON."""

import json

import numpy as np
import pint
import pytest
import xarray as xr

import dualrotor_jax as dj
from dualrotor_jax._cli.main import main

SPEEDS = np.array([400.0, 450.0, 500.0])  # the speeds of the suite's other small studies: their programs
CHEAP = dj.SweepConfig(settle_time=0.1, record_revolutions=5)

#: A plain registry: the package's own (with cSt) is not what another tool has.
UREG = pint.UnitRegistry()


@pytest.fixture(scope="module")
def sweep():
    return dj.sweep(dj.default_params(), SPEEDS, config=CHEAP)


@pytest.fixture(scope="module")
def study():
    # a dimensionless dynamic axis (lam) and a thermal-only axis (nu)
    return dj.run_study({"lam": [1.2, 1.25], "nu": ["5 cSt", "8 cSt"]}, SPEEDS, config=CHEAP)


@pytest.fixture(scope="module")
def tree(tmp_path_factory):
    tree = dj.run_study({"Nb": [12, 24], "T_inf": [20.0, 30.0]}, SPEEDS, config=CHEAP, mode="one-at-a-time")
    path = dj.save(tree, tmp_path_factory.mktemp("cf") / "oat.h5")
    return tree, path


def _datasets(result):
    if isinstance(result, xr.DataTree):
        return [node.to_dataset(inherit=False) for node in result.subtree]
    return [result]


def _units_attrs(result):
    """Every (where, units) of a result: variables, coordinates and the
    ``parameter_*_units`` attributes."""
    out = []
    for ds in _datasets(result):
        for name, var in ds.variables.items():
            if "units" in var.attrs:
                out.append((name, var.attrs["units"]))
        out += [(k, v) for k, v in ds.attrs.items() if k.startswith("parameter_") and k.endswith("_units")]
    return out


def _check_units(result):
    found = _units_attrs(result)
    assert len(found) > 20
    for where, units in found:
        assert units != "-", where
        UREG.parse_units(units)  # raises on anything pint cannot read
    for ds in _datasets(result):
        for name, var in ds.variables.items():
            if var.dtype.kind in "US":  # a string coordinate has no units (CF)
                assert "units" not in var.attrs, name


def test_pint_parses_every_unit_of_a_sweep_and_a_study(sweep, study):
    _check_units(sweep)
    _check_units(study)
    assert UREG.parse_units(study.lam.attrs["units"]).dimensionless
    assert UREG.parse_units(study.stressed_rollers.attrs["units"]).dimensionless
    assert UREG.Quantity(1, study.nu.attrs["units"]).to("mm^2/s").magnitude == pytest.approx(1e6)


def test_pint_parses_every_unit_of_a_saved_and_loaded_file(tree, study, tmp_path):
    _, path = tree
    _check_units(dj.load(path))
    _check_units(dj.load(dj.save(study, tmp_path / "study.h5")))


def test_conventions_everywhere(sweep, study, tree):
    for result in (sweep, study, tree[0], dj.load(tree[1])):
        for ds in _datasets(result):
            assert ds.attrs["Conventions"] == "CF-1.10"


def _decoded_against_enum(da, flags):
    """cf_xarray's decoding of a flag variable against the package's enum bits."""
    import cf_xarray  # noqa: F401  (registers the .cf accessor)

    decoded = da.cf.flags
    names = da.attrs["flag_meanings"].split()
    assert names == [f.name.lower() for f in flags if f.value]
    for name in names:
        expected = (da.values & int(flags[name.upper()])) != 0
        np.testing.assert_array_equal(decoded[name].values, expected)


def test_cf_xarray_decodes_status_and_thermal_flags(study):
    ds = study.copy(deep=True)
    # every combination of bits somewhere, to see each word decoded from its own bit
    codes = np.arange(ds.status.size).reshape(ds.status.shape) % 32
    ds["status"] = ds.status.copy(data=codes.astype(np.int32))
    _decoded_against_enum(ds.status, dj.Status)
    bits = np.arange(ds.thermal_flags.size).reshape(ds.thermal_flags.shape) % 256
    ds["thermal_flags"] = ds.thermal_flags.copy(data=bits.astype(np.int32))
    _decoded_against_enum(ds.thermal_flags, dj.ThermalFlag)
    assert study.status.attrs["standard_name"] == "status_flag"
    assert study.thermal_flags.attrs["standard_name"] == "quality_flag"
    assert study.status.attrs["flag_masks"].dtype == study.status.dtype
    assert "NO_EQUILIBRIUM" in study.status.attrs["flag_descriptions"]


def test_parameters_are_typed_attributes_too(sweep, study):
    pdict = json.loads(sweep.attrs["parameters"])
    for name, entry in pdict.items():
        value = sweep.attrs[f"parameter_{name}"]
        assert np.asarray(value) == np.asarray(entry["value"]), name
        assert isinstance(value, np.generic)  # a number, not a string
    assert sweep.attrs["parameter_delta0"] == 1e-5 and sweep.attrs["parameter_delta0_units"] == "m"
    assert sweep.attrs["parameter_Nb_units"] == "1"
    # a varied parameter is a coordinate, not an attribute; the rest are the base's
    assert "parameter_lam" not in study.attrs and "parameter_nu" not in study.attrs
    assert study.attrs["parameter_delta0"] == 1e-5


def test_a_datatree_file_says_how_to_open_it(tree, capsys):
    _, path = tree
    with xr.open_dataset(path, engine="h5netcdf") as root:  # what a user tries first
        assert not root.data_vars
        assert "open_datatree" in root.attrs["dualrotor_layout"]
    assert main(["info", str(path)]) == 0
    assert 'xr.open_datatree(path, engine="h5netcdf")' in capsys.readouterr().out
