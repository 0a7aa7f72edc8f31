"""What a wheel needs besides code: the study files (the same as the project's),
``py.typed``, return annotations on the public face, bare study names that resolve."""

import inspect
import pathlib

import pytest

import dualrotor_jax as dj
from dualrotor_jax._study.shipped import shipped_studies, shipped_study

ROOT = pathlib.Path(__file__).resolve().parents[1]


def test_shipped_studies_are_the_projects_studies():
    top = {p.name: p.read_bytes() for p in (ROOT / "studies").glob("*.toml")}
    shipped = {p.name: p.read_bytes() for p in (ROOT / "dualrotor_jax" / "studies").glob("*.toml")}
    assert top and shipped == top, "copy studies/*.toml into dualrotor_jax/studies/"
    assert shipped_studies() == sorted(name[:-5] for name in top)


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


def test_the_model_specification_ships_with_the_package():
    """Results cite docs/model.md; a wheel carries the same text as dualrotor_jax/model.md."""
    assert (ROOT / "dualrotor_jax" / "model.md").read_bytes() == (ROOT / "docs" / "model.md").read_bytes()
    from importlib import resources

    assert resources.files("dualrotor_jax").joinpath("model.md").is_file()
