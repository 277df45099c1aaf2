"""Scenes: a TOML file describing a draw, rendered through vs -> rasteriser -> ps on the
interpreter (``pipeline``) and on GL (``gl_pipeline``), compared (``agreement``)."""
from .config import Scene, load_scene, parse_scene

__all__ = ["Scene", "load_scene", "parse_scene"]
