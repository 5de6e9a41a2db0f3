#!/bin/sh
# Regenerate the Couette study kept here: the page (report.html), its figures with a CSV
# beside each (figures/), table.csv (one row per run), transition.csv, phi-c-vs-mu.csv,
# rate-exponents.csv, study.json's summary and sessions.json (the study's wall time):
#
#     sh reference/couette-study/regenerate.sh                  # from the repository root
#     sh reference/couette-study/regenerate.sh --finished-only  # a stopped study, as it stands
#     sh reference/couette-study/regenerate.sh --report-only    # the page again from study.json
#
# It runs `lammpsgran study couette` with the design below (75 runs, ~1.5 h on 2 shared
# cores; the command's defaults ask for 181 runs and slow wheels down to 0.03 rad/s, tens of
# hours: the page's "design" row says what was left out) on a Dask LocalCluster of 2 worker processes into $OUT (default
# couette-study-run), real LAMMPS with the gran/ciamarra plugin, then copies the outputs
# here. Re-running resumes: finished runs and their analyses are kept, interrupted runs
# continue from their checkpoints (Ctrl-C or SIGTERM stop it cleanly). The run directories
# and study.json (every run's profiles and series) stay in $OUT.
set -e
OUT=${OUT:-couette-study-run}
HERE=$(dirname "$0")
.venv/bin/lammpsgran study couette --out "$OUT" --workers 2 \
    --fractions 0.8,0.81,0.815,0.82,0.825,0.8275 \
    --omegas 1,3,10 --rate-fractions 0.82,0.825,0.8275 \
    --slow-omegas none \
    --mus "0.1=0.81,0.82,0.825,0.8275;0.5=0.8,0.81,0.815,0.82;1=0.8,0.805,0.81,0.815,0.82" \
    --experiment-fractions none --seeds 3 --turns 3 --extend ${EXTEND:-1} \
    --note "${NOTE:-sized to finish in about 1.5 h on 2 cores shared with other work (a run costs 100 ns per atom-step alone, 2-3 times that shared; dt is set by the contacts, not the wheel, so a run of 3 turns costs in proportion to 1/Omega): 3 replicas and 3 turns a run as the issue asks, runs not steady on all three series continued once by 3 turns, but no slow wheel below 1 rad/s (3 turns at 0.3, 0.1 and 0.03 rad/s are 3.3, 11 and 33 million steps, 0.3-2 worker-hours a run: the 0.3 rad/s series was planned and given up for the continuations, which the steadiness on pressure and coordination needed), 4-5 fractions per friction, mu = 0.8 and the experiment cell left out}" "$@"
mkdir -p "$HERE/figures"
rm -f "$HERE"/figures/*.png "$HERE"/figures/*.csv
cp "$OUT"/figures/*.png "$OUT"/figures/*.csv "$HERE/"figures/
cp "$OUT/report.html" "$OUT/sessions.json" "$HERE/"
for f in table transition phi-c-vs-mu rate-exponents; do cp "$OUT/figures/$f.csv" "$HERE/$f.csv"; done
