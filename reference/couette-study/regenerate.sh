#!/bin/sh
# Regenerate the Couette study's reference figures (PNG) and their data (CSV):
#
#     sh reference/couette-study/regenerate.sh        # from the repository root, after `make demo`
#
# Provenance: `lammpsgran study couette` with its defaults -- the built-in couette cell
# (annulus 0.05-0.15 m, 917-1016 free disks), packing fractions 0.74:0.82:9, wheel speeds 1 and
# 2 rad/s, 5 s of shear each from a settled start, real LAMMPS (the `lammps` wheel), the runs
# spread over a Dask LocalCluster of 2 worker processes through lammpsgran.studies.sweep. The
# run directories, study.json and report.html stay in the scratch directory; only the figures,
# their CSVs and table.csv are kept here.
set -e
OUT=${OUT:-couette-study-run}
.venv/bin/lammpsgran study couette --out "$OUT" --workers 2
cp "$OUT"/figures/*.png "$OUT"/figures/*.csv "$(dirname "$0")/"
