"""Scenes: the schema declared once (:mod:`.schema`: the field table, converters, rules and
the README's schema section), TOML loading, ``--set`` overrides, typed :func:`replace` and
validation (:mod:`.model`), warnings (:mod:`.lint`), and the built-in scenes
(``builtin/*.toml``)."""

from lammpsgran.scene.model import (  # noqa: F401
    HEX_PACKING, SHAPES, SPACINGS, WALL_KINDS, Contact, Domain, Particle, Particles, Run, Scene,
    SceneError, apply_overrides, builtin_names, builtin_text, load_scene, parse_override,
    replace, scene_data, scene_from_dict)
from lammpsgran.scene.lint import scene_warnings  # noqa: F401
from lammpsgran.scene.schema import FIELDS, Field, check_run_length, markdown  # noqa: F401
