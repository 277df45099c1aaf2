"""Specialisation passes: leave out what a scene does not need (see ``specialize``).

Each pass returns a new program (tree); ``specialize`` composes them and validates the result.
"""
from .specialize import SpecializeResult, Stats, specialize

__all__ = ["SpecializeResult", "Stats", "specialize"]
