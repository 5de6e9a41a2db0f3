"""Coarse-grained fields: conservation, the boundary term, the wall and torque balances, and
the kernel-width plateau (lammpsgran.analysis.fields, lammpsgran.analysis.couette)."""

import numpy as np
import pytest

from lammpsgran.analysis import AnalysisInputError, CoarseGrainedFields, CouetteProfiles
from lammpsgran.rundir.synthetic import write_rundir

from ._runs import box_run, couette_analyses, couette_run, radial_chains


R, F = 4e-3, 0.25


def test_a_wall_chain_carries_its_force_through_every_section(tmp_path):
    """wall - 3 disks - wall along x, compressed by F: with the boundary term every vertical
    section between the walls' contact points carries exactly F (int sigma_xx dy = F), and the
    whole tensor integrates to F times the distance between the contact points."""
    x = np.array([[0, 0], [2 * R, 0], [4 * R, 0], [6 * R, 0], [8 * R, 0]], float)
    rows = [[a, a + 1, 2 * R, F, -F, 0.0, 0.0, 0.0] for a in range(1, 5)]
    d = write_rundir(tmp_path / "chain", x, np.full(5, R), rows, thickness=3e-3,
                     types=[2, 1, 1, 1, 2], roles={1: "free", 2: "wall"})
    f = CoarseGrainedFields(d, width=R / 2, spacing=R / 8).run()
    sxx = f.results.contact_stress[0, 0]
    section = sxx.sum(axis=0) * f.grid.h                    # int dy, at each x node
    reach = 3 * f.width + 2 * f.grid.h                      # the kernel's support
    inside = (f.x > R + reach) & (f.x < 7 * R - reach)
    assert inside.sum() > 10
    # exact but for the sampled branches' cloud-in-cell ripple (fields module docstring)
    np.testing.assert_allclose(section[inside], F, rtol=1e-3)
    assert np.abs(f.results.contact_stress[1, 1]).max() < 1e-12 * np.abs(sxx).max()
    I = f.integral("contact_stress")
    assert I[0, 0] == pytest.approx(F * 6 * R, rel=1e-12)        # contact points at R, 7R
    assert f.integral("density") == pytest.approx(3e-3, rel=1e-12)   # 3 free disks of 1 g


def test_radial_chains_give_the_exact_radial_stress_and_wall_traction(tmp_path):
    d, g = radial_chains(tmp_path / "rings")
    c = CouetteProfiles(d, width=2e-3).run()
    n, force = g["n"], g["force"]
    reach = 3 * c.width + 2 * c.grid.h
    inside = (c.r > g["c_in"] + reach) & (c.r < g["c_out"] - reach)
    assert inside.sum() > 20
    # sigma_rr(r) 2 pi r = n F, sigma_thetatheta = 0, the wall traction n F / (2 pi R_c)
    np.testing.assert_allclose(c.results.contact_stress[0, 0][inside] * 2 * np.pi * c.r[inside],
                               n * force, rtol=1e-3)
    res = c.results
    assert np.abs(res.contact_stress[1, 1]).max() < 1e-12 * res.contact_stress[0, 0].max()
    assert res.outer_traction == pytest.approx(n * force / (2 * np.pi * g["c_out"]), rel=1e-12)
    assert res.inner_traction == pytest.approx(n * force / (2 * np.pi * g["c_in"]), rel=1e-12)
    ck = c.checks()
    assert abs(ck["outer_radial_balance"]["rel"]) < 2e-3
    assert abs(ck["inner_radial_balance"]["rel"]) < 2e-3
    assert abs(c.results.wheel_torque) < 1e-14 * n * force * g["c_in"]        # radial forces: none
    assert c.integral("density") == pytest.approx(n * g["m"] * 2e-4, rel=1e-12)


@pytest.mark.lammps
def test_mass_and_the_contact_moment_are_conserved_on_real_runs():
    """Both grids, both engines: int rho = the free disks' mass, int sigma^c = sum f (x) b."""
    c, _ = couette_analyses()
    import lammpsgran
    first = next(lammpsgran.open_run(couette_run()).frames())
    free = first.type <= 2
    m_free = first.mass[free].sum()
    assert c.integral("density") / m_free - 1 == pytest.approx(0, abs=1e-12)
    I, M = c.integral("contact_stress"), c.results.contact_moment
    assert (I[0, 0] + I[1, 1]) / np.trace(M) - 1 == pytest.approx(0, abs=1e-12)   # polar
    b = CoarseGrainedFields(box_run()).run()                                        # NumPy
    np.testing.assert_allclose(b.integral("contact_stress"), b.results.contact_moment,
                               rtol=1e-12, atol=1e-12 * np.abs(b.results.contact_moment).max())
    assert b.results.mean_pressure_contact == pytest.approx(np.trace(b.results.contact_moment)
                                                    / (2 * 0.2 * 0.2), rel=1e-12)


@pytest.mark.lammps
def test_torque_balance_and_the_outer_wall_on_a_sheared_couette():
    """2 pi r^2 tau at R_i + 3w equals the wheel torque within its error bar; the radial
    balance across the outer ring holds to 1%; the plain sigma_rr is a few % off (the
    curvature term, quoted in CouetteProfiles.checks)."""
    c, _ = couette_analyses()
    ck = c.checks()
    t = ck["torque"]
    assert c.results.wheel_torque > 3 * c.results.wheel_torque_err > 0
    assert abs(t["rel"]) < max(3 * t["rel_err"], 0.05)
    assert abs(ck["outer_radial_balance"]["rel"]) < 0.01
    assert abs(ck["inner_radial_balance"]["rel"]) < 0.04
    # sign and size of the plain comparison depend on the layering at the wall (the packing)
    assert abs(ck["outer_radial_stress"]["rel"]) < 0.08
    # the torque profile is flat across the gap in the steady state
    inner = (c.r > c.domain.r_in + 3 * c.width) & (c.r < c.domain.r_out - 3 * c.width)
    tp = c.results.torque_profile[inner]
    assert np.ptp(tp) < 0.1 * np.mean(tp)


@pytest.mark.lammps
def test_the_fields_plateau_in_the_kernel_width():
    """At mid-gap the torque carried (2 pi r^2 tau, smooth across the gap) does not depend on
    w from d/4 to d; the packing fraction over one diameter and the pressure do not once w
    averages over the layering (w >= d/2)."""
    c, _ = couette_analyses()
    d, dom = c.domain.d_mean, c.domain
    mid = 0.5 * (dom.r_in + dom.r_out)
    k = int(np.argmin(np.abs(c.r - mid)))
    win = np.abs(c.r - mid) <= 0.5 * d
    vals = {w: c.at_width(w * d) for w in (0.25, 0.5, 0.75, 1.0)}

    def spread(name, widths, pick):
        v = [pick(vals[w][name]) for w in widths]
        return np.ptp(v) / abs(np.mean(v))

    assert spread("torque_profile", vals, lambda a: a[k]) < 0.02
    assert spread("packing_fraction", vals, lambda a: np.mean(a[win])) < 0.02
    assert spread("pressure", (0.5, 0.75, 1.0), lambda a: a[k]) < 0.05
    with pytest.raises(AnalysisInputError, match="max_width"):
        c.at_width(5 * d)


def test_bad_parameters_name_themselves():
    with pytest.raises(AnalysisInputError, match="geometry = 'spiral'"):
        CoarseGrainedFields(box_run(), geometry="spiral")
    with pytest.raises(AnalysisInputError, match="width = -1"):
        CoarseGrainedFields(box_run(), width=-1)
    with pytest.raises(AnalysisInputError, match="domain.shape"):
        CouetteProfiles(box_run()).run()
