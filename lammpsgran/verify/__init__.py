"""Proof that the engines agree: LAMMPS against the NumPy reference engine from one state
(:mod:`.crosscheck`), how fast chaos separates two runs (:mod:`.divergence`), the window a
comparison runs over (:mod:`.window`) and everything the comparison page shows
(:mod:`.comparison`; the page is :mod:`lammpsgran.report.comparison_report`)."""
