"""Scenes: the schema, TOML loading, ``--set`` overrides and validation (:mod:`.model`),
and the built-in scenes (``builtin/*.toml``)."""

from lammpsgran.scene.model import (  # noqa: F401
    HEX_PACKING, SHAPES, SPACINGS, WALL_KINDS, Contact, Domain, Particle, Particles, Run, Scene,
    SceneError, apply_overrides, builtin_names, builtin_text, load_scene, parse_override,
    scene_data, scene_from_dict)
