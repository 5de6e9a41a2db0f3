"""Sweeps and seed ensembles on Dask distributed: one run directory per point.

::

    lammpsgran sweep box --grid contact.mu=0.1,0.3,0.5 --seeds 3 --set run.duration=0.1 --out sw

A sweep is a scene, fixed overrides (``--set``), a grid of keys (their product, or paired with
``--zip``) and a number of packing seeds per point.  Its directory holds::

    sweep.toml        the definition (scene data, set, grid, zip, seeds, engine, np) and the points
    p000_mu=0.1/ ...  one run directory per run (``lammpsgran.run``), named from its point
    results.csv       one row per run; results.parquet too when pyarrow is installed
    results-mean.csv  one row per point: means over the replicas (particles.seed) with their
                      errors (:mod:`lammpsgran.sweep.means`, :func:`read_means`)

Each run is one Dask task calling :func:`lammpsgran.run` in a worker process (in-process LAMMPS,
or ``mpiexec`` with ``np`` ranks), so the GIL never matters and the same code runs on a
``LocalCluster``, an existing scheduler or a dask-jobqueue cluster (SLURM, PBS, LSF).

Faults: a run that fails or goes unstable is a row with its status and message, and the sweep
goes on; a task whose worker dies is rescheduled up to ``retries`` times (the scheduler's
``allowed-failures``; task exceptions use Dask's ``retries=``).  The run directory is the only
state, judged by :func:`lammpsgran.rundir.lifecycle.run_state` as ``resume`` judges it:
re-running the same sweep keeps finished runs untouched (``ok`` with the last segment at the
final step, however many segments it took, or ``unstable``), resumes interrupted or killed
ones from their newest checkpoint (from step 0 when there is none) and runs new, failed and
changed ones (``scene.toml`` not the point's scene) from the start; the table is rebuilt from
the run directories.  The sweep directory must be on a file system every worker sees.

The API: :func:`define` (validate a sweep), :func:`sweep` (run it, blocking, returning the
table) and :class:`SweepExecutor` (submit it to a Dask client you own).

Which file holds what, in import order -- a file imports only files listed before it (the
public names, those the API above needs, are re-exported here; the others are imported from
their file):

- ``errors.py``: ``SweepError``, ``PointError``, ``SweepInterrupted``.
- ``grid.py``: ``--grid`` values (``parse_grid_item``, ``parse_values``, ``toml_value``).
- ``definition.py``: the sweep and its file (``SweepSpec``, ``Point``, ``define``,
  ``load_spec``, ``SWEEP_FILE``, ``SEED_KEY``).
- ``table.py``: the results table (``write_table``, ``read_table``, ``read_means``,
  ``as_table``, ``exit_status``, ``RESULTS_CSV``).
- ``directory.py``: the sweep directory (``run_state`` of each point, ``prepare``, ``Plan``).
- ``task.py``: the Dask task (``run_point``, ``collect_row``).
- ``signals.py``: Ctrl-C and SIGTERM while a sweep runs.
- ``executor.py``: ``SweepExecutor`` and ``SweepJob`` (submit to your client, follow, write).
- ``clusters.py``: ``start_session``, ``jobqueue_cluster``, ``local_workers``, ``CLUSTERS``.
- ``run.py``: ``sweep``, the blocking call the CLI makes.
"""

from .errors import PointError, SweepError, SweepInterrupted  # noqa: F401
from .definition import SEED_KEY, SWEEP_FILE, Point, SweepSpec, define, load_spec  # noqa: F401
from .table import RESULTS_CSV, exit_status, read_means, read_table  # noqa: F401
from .executor import DEFAULT_RETRIES, SweepExecutor  # noqa: F401
from .clusters import CLUSTERS, start_session  # noqa: F401
from .run import sweep  # noqa: F401
