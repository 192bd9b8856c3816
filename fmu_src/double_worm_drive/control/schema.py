"""The settings' schema: every field of a settings dataclass carries its unit and meaning.

``setting(default, unit, doc)`` is a :func:`dataclasses.field` whose metadata hold the unit and
the one-line meaning; reports (JSON units), the controller FMU's parameters and their
modelDescription read them from there, so that each setting is described once.  Standard library.
"""
from __future__ import annotations

from dataclasses import field, fields


def setting(default=None, unit: str = "1", doc: str = "", *, factory=None):
    """A dataclass field with its ``unit`` (SI, ``"1"`` for a pure number) and meaning ``doc``."""
    metadata = {"unit": unit, "doc": doc}
    if factory is not None:
        return field(default_factory=factory, metadata=metadata)
    return field(default=default, metadata=metadata)


def units(cls) -> dict:
    """Unit of every field of the settings dataclass ``cls``, by name."""
    return {f.name: f.metadata["unit"] for f in fields(cls)}


def meanings(cls) -> dict:
    """Meaning of every field of the settings dataclass ``cls``, by name."""
    return {f.name: f.metadata["doc"] for f in fields(cls)}
