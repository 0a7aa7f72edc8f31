"""CF-1.10 metadata of result files: units, bit-field flags, typed parameters.

What other tools need to read a result without this package:

- ``Conventions = "CF-1.10"`` on every dataset (and the root of a DataTree);
- ``units`` that UDUNITS and pint parse: ``"1"`` for a dimensionless quantity (never
  ``"-"``), none on a string coordinate such as ``direction``;
- bit fields (``status``, ``thermal_flags``) as CF flag variables: ``flag_masks``
  (one bit each, of the variable's integer type) with space-separated
  ``flag_meanings`` words, the human table kept in ``flag_descriptions``, and the
  CF standard names ``status_flag`` / ``quality_flag``, which do exist. No other
  result variable has a CF standard name (none is defined for rotor or bearing
  quantities), so none is given;
- the parameters, besides the JSON of ``attrs["parameters"]``, as typed attributes
  ``parameter_<name>`` (a number, or an array for a batch whose members differ)
  with ``parameter_<name>_units``; a parameter varied over a study dim is that dim's
  coordinate and gets no attribute here;
- a one-at-a-time study, a DataTree, says so in its root attrs and how to open it.

The unit of ``Kb``, ``N/m^(10/9)`` (Eq. 2), has a fractional power: pint reads it,
UDUNITS does not (it admits integer powers only).
"""

from __future__ import annotations

import enum
import json

import numpy as np

__all__ = ["CONVENTIONS", "DATATREE_NOTE", "DIMENSIONLESS", "flag_attrs", "parameter_attrs", "with_conventions"]

#: The ``Conventions`` attribute of every result.
CONVENTIONS = "CF-1.10"

#: The CF unit of a dimensionless quantity.
DIMENSIONLESS = "1"

#: Root attribute of a one-at-a-time study's file (an ``xarray.DataTree``).
DATATREE_NOTE = (
    "xarray.DataTree: one group per varied parameter, no data in the root group; "
    'open with xarray.open_datatree(path, engine="h5netcdf") or dualrotor_jax.load(path) '
    "(xarray.open_dataset(path) sees only the empty root)"
)

_PREFIX = "parameter_"


def flag_attrs(flags: type[enum.IntFlag], table: str, standard_name: str) -> dict:
    """CF flag attributes of a bit field whose bits are the members of ``flags``
    (``OK = 0`` is no bit): ``flag_masks`` (int32, the variables' type),
    ``flag_meanings`` (lower-case words), ``flag_descriptions`` (``table``)."""
    bits = [f for f in flags if f.value]
    return {
        "standard_name": standard_name,
        "flag_masks": np.array([int(f) for f in bits], dtype=np.int32),
        "flag_meanings": " ".join(f.name.lower() for f in bits),
        "flag_descriptions": table,
    }


def _typed(value):
    if isinstance(value, bool):  # netCDF has no boolean attribute
        return np.int8(value)
    if isinstance(value, int):
        return np.int64(value)
    if isinstance(value, float):
        return np.float64(value)
    if isinstance(value, list) and value and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in value):
        kind = np.int64 if all(isinstance(v, int) for v in value) else np.float64
        return np.asarray(value, dtype=kind)
    return None


def parameter_attrs(parameters: dict | str) -> dict:
    """``{parameter_<name>: value, parameter_<name>_units: unit}`` of every parameter
    of a result's ``parameters`` JSON (or its dict) that is not varied over a dim."""
    pdict = json.loads(parameters) if isinstance(parameters, str) else parameters
    out = {}
    for name, entry in pdict.items():
        if entry.get("varied"):
            continue
        value = _typed(entry.get("value"))
        if value is None:
            continue
        out[f"{_PREFIX}{name}"] = value
        unit = entry.get("unit", DIMENSIONLESS)
        out[f"{_PREFIX}{name}_units"] = DIMENSIONLESS if unit in ("-", "") else unit
    return out


def _dataset_attrs(attrs: dict) -> dict:
    """``attrs`` with Conventions and the typed parameter attributes (re)written
    from its ``parameters`` JSON (stale ones dropped)."""
    new = {k: v for k, v in attrs.items() if not k.startswith(_PREFIX)}
    new["Conventions"] = CONVENTIONS
    if "parameters" in attrs:
        new.update(parameter_attrs(attrs["parameters"]))
    return new


def with_conventions(result):
    """The CF attributes of a result (Dataset or DataTree) brought up to date with
    its ``parameters`` attr; the data are untouched (a shallow copy for a Dataset, the
    tree's attrs set in place for a DataTree, which is returned)."""
    import xarray as xr

    if isinstance(result, xr.DataTree):
        for node in result.subtree:
            node.attrs = _dataset_attrs(node.attrs)
        result.attrs["dualrotor_layout"] = DATATREE_NOTE
        return result
    if not isinstance(result, xr.Dataset):
        raise TypeError(f"with_conventions: expected an xarray Dataset or DataTree, got {type(result).__name__}.")
    out = result.copy(deep=False)
    out.attrs = _dataset_attrs(result.attrs)
    return out
