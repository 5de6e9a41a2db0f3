"""The comparison view: one page with both engines, analytic numbers, stability and trade-off."""

from __future__ import annotations
import pytest

pytestmark = pytest.mark.lammps   # runs real LAMMPS


def test_report_compare_writes_one_page_with_every_section(cli, tmp_path):
    out = tmp_path / "cmp" / "report.html"
    code, stdout, err = cli("report", "--compare", "two-disk", "--out", out, "--cases", "4",
                            "--points", "2", "--set", "run.duration=0.07")
    assert code == 0, err
    page = out.read_text()
    for heading in ("LAMMPS against NumPy", "Analytic", "Stability", "Speed against accuracy"):
        assert f"<h2>{heading}</h2>" in page
    assert "restitution e (exact law)" in page and "seed report" in page
    import re
    # run figures are named RUN-<hash of the run's path>-KIND.png (never shared by two runs)
    runs = {k: re.search(rf'figures/({k}-[0-9a-f]{{8}}-{kind}\.png)', page).group(1)
            for k, kind in (("lammps", "snapshots"), ("numpy", "energy"))}
    for fig in ("report-compare.png", "report-stability.png", "report-tradeoff.png",
                *runs.values()):
        assert (out.parent / "figures" / fig).stat().st_size > 5000, fig
        assert f"figures/{fig}" in page


def test_report_needs_rundirs_or_compare(cli, tmp_path):
    code, _, err = cli("report")
    assert code == 2 and "--compare SCENE" in err
