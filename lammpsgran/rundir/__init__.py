"""The run directory: its format and writers (:mod:`.format`) and the one reader
(:class:`~lammpsgran.rundir.reader.Run`).  ``read_manifest`` is the lifecycle's: a killed
run reads as ``incomplete``, as ``open_run`` shows it."""

from lammpsgran.rundir.format import (  # noqa: F401
    ATOM_COLUMNS, CONTACT_COLUMNS, CONTACTS, MANIFEST, SCENE, THERMO, THERMO_COLUMNS, TRAJ,
    ContactFrame, DumpWriter, Frame, ThermoWriter, iter_contacts, iter_frames, read_thermo,
    write_manifest)
from lammpsgran.rundir.lifecycle import read_manifest  # noqa: F401
