"""Names that moved to a new home (issue 18, item 13: modules that mixed concerns, split) are
still importable from where they were, and are the same objects as in their new home: code,
notebooks and other branches that import the old dotted path keep working."""

from __future__ import annotations

import importlib

import pytest

#: (old module, new module, names)
MOVED = [
    # the G^2 stencil moved below analysis, beside the images (the inversion uses it)
    ("lammpsgran.analysis.gsquared", "lammpsgran.elastic.photoelastic", ("gsquared_image",)),
    ("lammpsgran.studies.stability", "lammpsgran.analysis.stability",
     ("CLASSES", "ENERGY_GROWTH", "classify", "energy_series", "escapes", "peak_forces")),
    # lammpsgran/scene/schema.py became a package: every name is still lammpsgran.scene.schema.X
    ("lammpsgran.scene.schema", "lammpsgran.scene.schema.error", ("SceneError",)),
    ("lammpsgran.scene.schema", "lammpsgran.scene.schema.limits",
     ("DT_RULES", "HEX_PACKING", "MAX_DISKS", "MAX_STEPS", "MAX_WALL_DISKS", "SHAPES",
      "SPACINGS", "WALL_KINDS")),
    ("lammpsgran.scene.schema", "lammpsgran.scene.schema.converters",
     ("Converter", "Invalid", "Real", "Integer", "OneOf", "Registered", "Either", "Text",
      "ListOf", "Columns", "fmt", "positive_real", "nonnegative_int", "scene_error")),
    ("lammpsgran.scene.schema", "lammpsgran.scene.schema.dsl",
     ("Field", "Section", "When", "Derived", "REQUIRED", "Exclusive", "Rule", "lookup_attr")),
    ("lammpsgran.scene.schema", "lammpsgran.scene.schema.table",
     ("SECTIONS", "FIELDS", "EXCLUSIVE", "Table", "TableList", "fields_of", "field_of",
      "section_of", "allowed_keys", "unknown_key", "known_key", "BUILD_ORDER")),
    ("lammpsgran.scene.schema", "lammpsgran.scene.schema.rules",
     ("RULES", "rules_of", "disk_count", "wall_disk_count", "check_run_length")),
    ("lammpsgran.scene.schema", "lammpsgran.scene.schema.readme",
     ("BEGIN", "END", "markdown", "readme_block", "write_readme")),
    ("lammpsgran.scene.schema", "lammpsgran.scene.schema.cli", ("main",)),
    # lammpsgran/studies/sweep.py became a package: every name is still lammpsgran.studies.sweep.X
    ("lammpsgran.studies.sweep", "lammpsgran.studies.sweep.errors",
     ("SweepError", "PointError", "SweepInterrupted")),
    ("lammpsgran.studies.sweep", "lammpsgran.studies.sweep.grid",
     ("parse_grid_item", "parse_values", "toml_value")),
    ("lammpsgran.studies.sweep", "lammpsgran.studies.sweep.definition",
     ("SWEEP_FILE", "SEED_KEY", "FORMAT", "Point", "SweepSpec", "define", "load_spec")),
    ("lammpsgran.studies.sweep", "lammpsgran.studies.sweep.table",
     ("RESULTS_CSV", "RESULTS_PARQUET", "MANIFEST_COLUMNS", "EXIT_OK", "EXIT_FAILED",
      "EXIT_UNSTABLE", "parse_cell", "write_table", "read_table", "read_means", "as_table",
      "exit_status")),
    ("lammpsgran.studies.sweep", "lammpsgran.studies.sweep.directory",
     ("CHANGED", "run_state", "Plan", "prepare")),
    ("lammpsgran.studies.sweep", "lammpsgran.studies.sweep.task", ("collect_row", "run_point")),
    ("lammpsgran.studies.sweep", "lammpsgran.studies.sweep.executor",
     ("DEFAULT_RETRIES", "SweepExecutor", "SweepJob")),
    ("lammpsgran.studies.sweep", "lammpsgran.studies.sweep.clusters",
     ("CLUSTERS", "local_workers", "jobqueue_cluster", "start_session")),
    ("lammpsgran.studies.sweep", "lammpsgran.studies.sweep.run", ("sweep",)),
]


@pytest.mark.parametrize("old, new, names", MOVED, ids=[m[1] for m in MOVED])
def test_a_moved_name_is_the_same_object_at_its_old_path(old, new, names):
    before, home = importlib.import_module(old), importlib.import_module(new)
    for name in names:
        assert getattr(before, name) is getattr(home, name), f"{old}.{name}"
