"""What a wheel needs besides code: every package, the study files (the project's
``studies/``), ``py.typed``, return annotations on the public face, bare study names
that resolve."""

import inspect
import pathlib
import tomllib

import pytest

import dualrotor_jax as dj
from dualrotor_jax._study.shipped import shipped_studies, shipped_study

ROOT = pathlib.Path(__file__).resolve().parents[1]


def test_shipped_studies_are_the_projects_studies():
    top = sorted(p.stem for p in (ROOT / "studies").glob("*.toml"))
    assert top and shipped_studies() == top
    assert not (ROOT / "dualrotor_jax" / "studies").exists(), "the study files exist once, in studies/"


def test_the_build_lists_every_package_and_ships_the_studies():
    setuptools = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]
    found = {".".join(p.parent.relative_to(ROOT).parts) for p in (ROOT / "dualrotor_jax").rglob("__init__.py")}
    assert set(setuptools["packages"]) == found | {"dualrotor_jax.studies"}
    assert setuptools["package-dir"] == {"dualrotor_jax.studies": "studies"}
    assert setuptools["package-data"]["dualrotor_jax.studies"] == ["*.toml"]


@pytest.mark.parametrize("name", ["paper", "paper.toml", "default"])
def test_a_bare_name_reads_a_shipped_study(name, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # away from the project's studies/
    study = dj.read_study(name)
    assert study.name == name.removesuffix(".toml")
    assert shipped_study(name).is_file()


def test_unknown_names_are_refused_with_the_shipped_ones(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(ValueError, match="no such study file .*shipped studies: default, fig04"):
        dj.read_study("papr")
    assert shipped_study("../studies/paper.toml") is None


def test_package_is_typed_and_its_face_annotated():
    assert (ROOT / "dualrotor_jax" / "py.typed").is_file()
    missing = []
    for name in dir(dj):
        obj = getattr(dj, name)
        if name.startswith("_") or inspect.isclass(obj) or not callable(obj):
            continue
        if inspect.signature(inspect.unwrap(obj)).return_annotation is inspect.Signature.empty:
            missing.append(name)
    assert not missing, f"public functions without a return annotation: {missing}"

