"""Elastic disks: plane-stress Airy/Michell solutions, packings, photoelastic images, force law.

Independent of LAMMPS.  Heavy modules (matplotlib, scipy) are imported inside the functions
that need them, so ``import lammpsgran.elastic`` is cheap.

Modules: :mod:`.disk` (one disk: ``Load``, ``solve_disk``), :mod:`.closed_forms` (Frocht,
Hondros), :mod:`.assembly` (touching disks, the seed's three-disk example), :mod:`.packing`
(every disk of a run frame), :mod:`.photoelastic` (polariscope images), :mod:`.figures`
(stress maps), :mod:`.forcelaw` (Hertz line contact, Hooke constants from materials),
:mod:`.commands` (CLI subcommands).
"""

from lammpsgran.elastic.assembly import Assembly, solve_assembly, three_disks  # noqa: F401
from .disk import (DiskSolution, Load, solve_disk, solve_disk_displacement,  # noqa: F401
                   solve_disk_traction)
from lammpsgran.elastic.errors import ElasticInputError  # noqa: F401
from lammpsgran.elastic.forcelaw import disk_approach, hertz_line_approach, hooke_from_material  # noqa: F401
from lammpsgran.elastic.run_stress import contact_loads, read_frame, solve_packing  # noqa: F401
from lammpsgran.elastic.photoelastic import intensity, render, render_rundir, save_png  # noqa: F401

__all__ = ["Load", "solve_disk", "solve_disk_traction", "solve_disk_displacement",
           "DiskSolution", "ElasticInputError", "solve_assembly", "three_disks", "Assembly",
           "read_frame", "contact_loads", "solve_packing", "intensity", "render",
           "render_rundir", "save_png", "hooke_from_material", "hertz_line_approach",
           "disk_approach"]
