"""Parameter sets: defaults and their provenance, names, units, validation."""

import json
import pathlib
import re

import pytest

import dualrotor_jax as dj
from dualrotor_jax._params.spec import PARAMETER_SPEC

ROOT = pathlib.Path(__file__).resolve().parents[1]


def _parameter_entries():
    """``(group, name, entry)`` of every parameter of the bundled specification."""
    for group, entries in PARAMETER_SPEC.items():
        if group == "sweep" or group.startswith("_"):
            continue
        for name, entry in entries.items():
            if not name.startswith("_"):
                yield group, name, entry


def test_defaults_match_bundled_spec():
    p = dj.default_params()
    for _, name, entry in _parameter_entries():
        assert float(p.get(name)) == pytest.approx(entry["value"], rel=0, abs=0), name


def _specification() -> pathlib.Path | None:
    """The model specification's ``shared/model/parameters.json``: in the checkout, or
    beside it or a folder above it (where CI and the project's worktrees have it)."""
    for folder in (ROOT, *ROOT.parents):
        path = folder / "shared" / "model" / "parameters.json"
        if path.is_file():
            return path
    return None


def test_bundled_spec_is_the_projects():
    """The package ships its own copy; it must equal the model specification's, up to
    its citations, which point at the project's own docs/model.md (a wheel has no
    shared/model/MODEL.md)."""
    shared = _specification()
    if shared is None:  # CI has shared/ beside the clone; a bare clone elsewhere may not
        pytest.skip("no shared/model/parameters.json in or above the checkout")
    assert json.loads(shared.read_text().replace("MODEL.md", "docs/model.md")) == PARAMETER_SPEC


def test_bundled_spec_entries_are_complete_and_cite_the_shipped_model():
    """Every default has a value, unit, symbol, description and source; a source that
    cites a section of docs/model.md names one the model document has."""
    headings = set(re.findall(r"^## (\d+)\.", (ROOT / "docs" / "model.md").read_text(), re.M))
    for group, name, entry in _parameter_entries():
        assert {"value", "unit", "symbol", "source", "description"} <= set(entry), (group, name)
        for section in re.findall(r"docs/model\.md section (\d+)", entry["source"]):
            assert section in headings, (name, entry["source"])


def test_calibrated_values_are_labelled():
    table = {m.name: m for m in dj.parameter_metadata()}
    for name in ("m1", "m2", "k1", "k3", "c2", "l4", "Jp2"):
        assert table[name].calibrated
        assert "calibrated" in dj.RotorParams.__doc__
    for name in ("Kb", "Nb", "delta0", "lam", "e1"):
        assert not table[name].calibrated


@pytest.mark.parametrize(
    "alias,name,value",
    [("lam", "lam", 1.1), ("lambda", "lam", 1.15), ("delta0", "delta0", 5e-6),
     ("delta_0", "delta0", 3e-6), ("Kb", "Kb", 2e8), ("K_b", "Kb", 1.5e8), ("Nb", "Nb", 16),
     ("m1", "m1", 100.0), ("m_1", "m1", 101.0), ("k3", "k3", 1e7), ("c2", "c2", 1000.0),
     ("l4", "l4", 0.3), ("g", "g", 0.0), ("nu", "nu", 8e-6), ("T_inf", "T_inf", 30.0),
     ("e1", "e1", 4e-6), ("e2", "e2", 5e-6)],
)
def test_override_by_name_or_symbol(alias, name, value):
    p = dj.default_params(**{alias: value})
    assert float(p.get(name)) == value


@pytest.mark.parametrize(
    "name,text,si",
    [("delta0", "5 um", 5e-6), ("nu", "8 cSt", 8e-6), ("nu", "5 mm^2/s", 5e-6),
     ("T_inf", "30 degC", 30.0), ("Kb", "1e8 N/m^(10/9)", 1e8), ("e1", "3 µm", 3e-6)],
)
def test_unit_strings(name, text, si):
    assert float(dj.default_params(**{name: text}).get(name)) == pytest.approx(si, rel=1e-12)


def test_wrong_dimension_is_refused():
    with pytest.raises(ValueError, match="delta0"):
        dj.default_params(delta0="5 kg")


def test_unknown_name_suggests():
    with pytest.raises(ValueError, match="Did you mean 'delta0'"):
        dj.default_params(delta=1e-6)


@pytest.mark.parametrize(
    "overrides,field",
    [
        ({"m1": -1.0}, "m1"), ({"m2": 0.0}, "m2"), ({"Jd1": 0.0}, "Jd1"), ({"Jp2": -2.0}, "Jp2"),
        ({"k1": 0.0}, "k1"), ({"k3": -5.0}, "k3"), ({"c1": 0.0}, "c1"), ({"c3": -1.0}, "c3"),
        ({"Kb": -1.0}, "Kb"), ({"Nb": 2}, "Nb"), ({"delta0": -1e-6}, "delta0"),
        ({"lam": 0.9}, "lam"), ({"lam": -1.0}, "lam"), ({"m1": float("nan")}, "m1"),
        ({"e1": float("inf")}, "e1"), ({"e2": -1e-6}, "e2"), ({"g": -9.81}, "g"),
        ({"nu": 0.0}, "nu"), ({"T_inf": -300.0}, "T_inf"),
    ],
)
def test_validation_names_field_value_and_range(overrides, field):
    with pytest.raises(ValueError) as info:
        dj.default_params(**overrides)
    msg = str(info.value)
    assert field in msg
    assert "must" in msg


def test_nb_must_be_integer():
    with pytest.raises(ValueError, match="integer"):
        dj.default_params(Nb=12.5)
    assert int(dj.default_params(Nb=12.0).bearing.Nb) == 12


def test_kb_zero_allowed_and_lambda_opt_in():
    assert float(dj.default_params(Kb=0.0).bearing.Kb) == 0.0
    p = dj.default_params(lam=0.5, allow_any_lam=True)
    assert float(p.operating.lam) == 0.5


def test_params_are_immutable_and_stackable():
    p = dj.default_params()
    with pytest.raises(Exception):
        p.rotor.m1 = 3.0
    batch = dj.stack_params([p, p.replace(Nb=16, lam=1.1)])
    assert batch.batch_shape == (2,)
    assert batch.bearing.Nb.tolist() == [24, 16]
    back = dj.unstack_params(batch)
    assert float(back[1].operating.lam) == 1.1
