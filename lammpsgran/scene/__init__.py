"""Scenes: the schema declared once (:mod:`.schema`: the field table, rules and the README's
schema section), TOML loading, ``--set`` overrides, typed :func:`replace` and validation
(:mod:`.model`, which also holds the section classes ``Domain``, ``Particles`` ...), warnings
(:mod:`.lint`), and the built-in scenes (``builtin/*.toml``)."""

from lammpsgran.scene.model import (  # noqa: F401
    Scene, SceneError, apply_overrides, builtin_names, builtin_text, load_scene,
    parse_override, replace, scene_data, scene_from_dict)
from lammpsgran.scene.lint import scene_warnings  # noqa: F401
