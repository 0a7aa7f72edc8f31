"""The study files shipped inside the package (``dualrotor_jax/studies/*.toml``).

A wheel carries the same study files as the project's top-level ``studies/`` folder
(the copies users read and edit; a test keeps both sets identical), so that
``dualrotor run paper`` or ``read_study("default.toml")`` works from any folder.
"""

from __future__ import annotations

import pathlib
from importlib import resources

__all__ = ["shipped_studies", "shipped_study"]


def _folder():
    return resources.files("dualrotor_jax").joinpath("studies")


def shipped_studies() -> list[str]:
    """Names (file stems) of the shipped study files, sorted."""
    return sorted(p.name[: -len(".toml")] for p in _folder().iterdir() if p.name.endswith(".toml"))


def shipped_study(name) -> pathlib.Path | None:
    """The shipped study file a bare name means (``"paper"`` or ``"paper.toml"``),
    or ``None`` where ``name`` is a path or names no shipped study."""
    text = str(name)
    if not text or "/" in text or "\\" in text:
        return None
    stem = text[: -len(".toml")] if text.endswith(".toml") else text
    if stem not in shipped_studies():
        return None
    return pathlib.Path(str(_folder().joinpath(f"{stem}.toml")))
