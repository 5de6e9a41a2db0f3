#!/bin/sh
# Regenerate the Couette study kept here: the page (report.html), its figures with a CSV
# beside each (figures/), table.csv (one row per run), transition.csv, phi-c-vs-mu.csv,
# rate-exponents.csv, study.json's summary and sessions.json (the study's wall time):
#
#     sh reference/couette-study/regenerate.sh                  # from the repository root
#     sh reference/couette-study/regenerate.sh --finished-only  # a stopped study, as it stands
#     sh reference/couette-study/regenerate.sh --report-only    # the page again from study.json
#
# It runs `lammpsgran study couette` with the design below (94 runs: 3.2 h of wall time on 2
# cores over the 13 sessions that made it, 5.2 worker-hours; the command's defaults ask for
# 181 runs, tens of hours: the page's "design" row says what was left out) on a Dask LocalCluster of 2 worker
# processes into $OUT (default couette-study-run), real LAMMPS with the gran/ciamarra plugin,
# then copies the outputs here. Re-running resumes: finished runs and their analyses are
# kept, interrupted runs continue from their checkpoints (Ctrl-C or SIGTERM stop it cleanly).
# The run directories and study.json (every run's profiles and series) stay in $OUT.
set -e
OUT=${OUT:-couette-study-run}
HERE=$(dirname "$0")
.venv/bin/lammpsgran study couette --out "$OUT" --workers 2 \
    --fractions 0.8,0.81,0.815,0.82,0.825,0.8275 \
    --omegas 1,3,10 --rate-fractions 0.82,0.825,0.8275 \
    --slow-omegas 0.3,0.1,0.03 --slow-fractions "0.3=0.825,0.8275;0.1=0.8275;0.03=0.8275" \
    --mus "0.1=0.81,0.82,0.825,0.8275;0.5=0.8,0.81,0.815,0.82;1=0.8,0.805,0.81,0.815,0.82" \
    --group-seeds "friction_mu0.1_omega3=5;rate_mu0.28_omega0.03=2" --experiment-fractions none --seeds 3 --turns 3 --extend ${EXTEND:-2} \
    --note "${NOTE:-sized to finish in about 3 h on 2 cores (a run costs 50-100 ns per atom-step; dt is set by the contacts, not the wheel, so 3 turns at Omega cost about 60 s / Omega): 3 replicas and 3 turns a run as the issue asks, 5 replicas at mu = 0.1 (its transition sits at the densest fraction the cell packs to: with 3, 0.8275 lay above the level by less than t(2) standard errors), 2 at 0.03 rad/s (33 million steps, 33 min a run); slow wheels at the densest fractions only (0.3 rad/s at 0.825 and 0.8275, 0.1 and 0.03 at 0.8275); runs not steady continued up to twice by 3 turns, the cheapest first, until the session's deadline stopped the continuation of the 0.03 rad/s run (used as it stands); 4-5 fractions per friction; mu = 0.8 and the experiment cell left out; mu = 0.1 at 0.829 was tried and is out of the packing's reach for 2 of 3 packings}" "$@"
mkdir -p "$HERE/figures"
rm -f "$HERE"/figures/*.png "$HERE"/figures/*.csv
cp "$OUT"/figures/*.png "$OUT"/figures/*.csv "$HERE/"figures/
cp "$OUT/report.html" "$OUT/sessions.json" "$HERE/"
for f in table transition phi-c-vs-mu rate-exponents; do cp "$OUT/figures/$f.csv" "$HERE/$f.csv"; done
