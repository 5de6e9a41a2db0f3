"""The run directory: its format and writers (:mod:`.format`), its typed manifest
(:mod:`.manifest`) and the one reader (:class:`~lammpsgran.rundir.reader.Run`).
``read_manifest`` is the lifecycle's: a killed run reads as ``incomplete``, as ``open_run``
shows it."""
from lammpsgran.rundir.format import (  # noqa: F401
    ATOM_COLUMNS, CONTACT_COLUMNS, CONTACTS, SCENE, THERMO, THERMO_COLUMNS, TRAJ,
    ContactFrame, DumpWriter, Frame, ThermoWriter, iter_contacts, iter_frames, read_thermo)
from lammpsgran.rundir.manifest import MANIFEST, Manifest, write_manifest  # noqa: F401
from lammpsgran.rundir.lifecycle import read_manifest  # noqa: F401
