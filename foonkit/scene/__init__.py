"""Scenes: loading and validating scene files (see ``foonkit.schema.scene``)."""

from .load import load_scene, read_scene
from .validate import validate_scene_data

__all__ = ["load_scene", "read_scene", "validate_scene_data"]
