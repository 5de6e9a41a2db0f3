"""The scene schema, declared once: one :class:`Field` per key, the small converters that check
values, the rules across keys, and the README's schema section rendered from them.

Everything about a key lives in its entry of :data:`FIELDS`: section, name, converter (type and
allowed range), default, unit, when it applies, and what it means.  :mod:`lammpsgran.scene.model`
builds the Scene dataclasses, validates input, fills defaults and writes ``scene.toml`` back
from this table; :func:`markdown` renders it for the schema page (``tests/scene/test_schema.py``
checks that docs/reference/scene-schema.md holds exactly that rendering).  Regenerate the
block (the docs site's schema page, once the README's) with::

    python -m lammpsgran.scene --write docs/reference/scene-schema.md

Adding a key is one entry in :data:`FIELDS` (and, if it depends on other keys, one
:class:`Rule`); the dataclass attribute, its default, its check, its error message, its
``scene.toml`` line and its README row follow from the entry.

Converters follow HOOMD-blue's ``typeconverter`` (``positive_real``, ``OnlyFrom``): each checks
one value and raises :class:`SceneError` naming the key, the value and what is allowed.  Every
number has a finite, physical range, so that no value that passes can overflow what is derived
from it (masses, energies, step counts, disk counts: issue 9, "validation that cannot be
escaped").

Which file holds what, in import order: a file imports only files listed before it (the
schema's own names -- limits, the field language, the table, the rules -- are re-exported
here: ``lammpsgran.scene.schema.FIELDS``; the converters are :mod:`lammpsgran.converters`',
the README block's writers :mod:`.readme`'s and the command :mod:`.cli`'s):

- :class:`SceneError`, the one input error of a scene, and the converters that check one
  value (``Real``, ``Integer``, ``OneOf``, ``Registered``, ``Either``, ``Text``, ``ListOf``,
  ``Columns``, ``Table``, ..., ``Invalid``, ``fmt``, ``Derived``) live below the scene
  (:mod:`lammpsgran.errors`, :mod:`lammpsgran.converters`): a contact law declares its
  parameters with them (:mod:`lammpsgran.laws.params`), and the keys of ``[contact]``,
  ``[contact.material]`` and ``[walls.contact]`` are those declarations.
- ``limits.py``: every number's range (``MIN_*``/``MAX_*``) and the allowed names
  (``SHAPES``, ``WALL_KINDS``, ``SPACINGS``, ``DT_RULES``), ``HEX_PACKING``.
- ``dsl.py``: what the schema is declared in: ``Field``, ``Section``, ``When``, ``Derived``,
  ``REQUIRED``, ``Exclusive``, ``Rule``; ``lookup_attr``.
- ``table.py``: the field table (``SECTIONS``, ``FIELDS``, ``EXCLUSIVE``), the sub-table
  converters ``Table`` and ``TableList``, and the lookups over it (``fields_of``,
  ``field_of``, ``allowed_keys``, ``unknown_key``, ...).
- ``rules.py``: the rules across keys (``RULES``, ``rules_of``) and the counts they check
  (``disk_count``, ``wall_disk_count``, ``check_run_length``).
- ``readme.py``: the README's schema block (``markdown``, ``readme_block``,
  ``write_readme``).
- ``cli.py``: ``main``, the ``python -m lammpsgran.scene`` command that prints, writes or
  checks that block.
"""

from .limits import (DT_RULES, HEX_PACKING, MAX_DENSITY, MAX_DIAMETER, MAX_DISKS,  # noqa: F401
                     MAX_DT, MAX_DURATION, MAX_GRAVITY, MAX_LENGTH, MAX_SEED, MAX_SPECIES,
                     MAX_SPEED, MAX_SPIN, MAX_STEPS, MAX_WALL_DISKS, MAX_WHEEL_OMEGA,
                     MIN_ACCURACY, MIN_DENSITY, MIN_DT, MIN_LENGTH, SHAPES, SPACINGS,
                     WALL_KINDS)
from .dsl import REQUIRED, Derived, Exclusive, Field, Rule, Section, When, lookup_attr  # noqa: F401
from .table import (BUILD_ORDER, EXCLUSIVE, FIELDS, SECTIONS, Table, TableList,  # noqa: F401
                    all_fields, allowed_keys, exclusive_of, field_of, fields_of, known_key,
                    law_fields, section_of, top_sections, unknown_key)
from .rules import RULES, check_run_length, disk_count, rules_of, wall_disk_count  # noqa: F401
