"""The study files shipped with the package: the project's top-level ``studies/*.toml``.

The study files exist once, in the project's ``studies/`` folder; a wheel carries them
as ``dualrotor_jax/studies`` (the build configuration maps the folder there), so that
``dualrotor run paper`` or ``read_study("default.toml")`` works from any folder, in an
installed package and in a source checkout alike.
"""

from __future__ import annotations

import pathlib
from importlib import resources

__all__ = ["shipped_studies", "shipped_study"]


def _folder() -> pathlib.Path:
    """The shipped studies: inside an installed package, else the source checkout's
    ``studies/`` beside the package."""
    package = pathlib.Path(str(resources.files("dualrotor_jax")))
    installed = package / "studies"
    return installed if installed.is_dir() else package.parent / "studies"


def shipped_studies() -> list[str]:
    """Names (file stems) of the shipped study files, sorted."""
    folder = _folder()
    return sorted(p.stem for p in folder.glob("*.toml")) if folder.is_dir() else []


def shipped_study(name) -> pathlib.Path | None:
    """The shipped study file a bare name means (``"paper"`` or ``"paper.toml"``),
    or ``None`` where ``name`` is a path or names no shipped study."""
    text = str(name)
    if not text or "/" in text or "\\" in text:
        return None
    stem = text[: -len(".toml")] if text.endswith(".toml") else text
    if stem not in shipped_studies():
        return None
    return _folder() / f"{stem}.toml"
