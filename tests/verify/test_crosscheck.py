"""LAMMPS (the real deck, the `lammps` wheel) versus the NumPy reference engine.

Both engines start from one Plan (the same System, law, dt), so any difference is a difference
in the physics they apply.  Tolerance: positions agree to 1e-9 of a diameter for at least 1000
steps (the issue's requirement); velocities, spins, forces, per-contact forces and energies to
1e-7 relative.  In one- to three-disk systems the two engines do the same floating-point
operations on the same numbers and agree bit for bit, or to a few ulps, for the whole run.

How far agreement holds in the many-disk runs, and why.  Every collision between disks
amplifies a small difference in their positions (a dispersing, chaotic dynamics): two runs that
differ by one rounding error -- the engines sum the contact forces on a disk in different
orders -- separate like exp(lambda t).  Measured (granular laws at dt = t_c/50): the 30-disk
box stays within 2e-14 of a diameter over the 2000 steps tested and the 100-disk Couette cell
within 2e-13; run to 10,000 steps the Cundall-Strack box reaches 2e-10 (growing x10 per ~1000
steps by then) and the Couette cell 1e-11 (hooke), so 1e-9 would go at ~11,000 steps for the
box.  The Lennard-Jones gas is the most
chaotic (every pair within the cutoff interacts all the time): at its natural dt (T/50) the
120-disk gas keeps 1e-9 for ~475 steps, so the LJ many-disk tests run at dt/4 (1000 steps,
the same physical time over which they agree).  That this is chaos and not a physics difference
is tested directly: the NumPy engine against *itself*, with every free disk nudged by one ulp,
separates at the same rate (``test_divergence_is_chaos_not_physics``).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from lammpsgran.rundir import format as rd
from lammpsgran.engines.orchestrator import execute
from lammpsgran.verify import crosscheck
from lammpsgran.verify.crosscheck import divergence, like_for_like
from lammpsgran.scene.model import load_scene

pytestmark = pytest.mark.lammps   # runs real LAMMPS

TOL = 1e-9                     # of a diameter (issue 3)
HOOKE = {"model": "hooke", "kn": 3200.0, "gamma_n": 1000.0, "gamma_t": 500.0, "mu": 0.28}
HISTORY = {"model": "cundall-strack", "kn": 3200.0, "kt": 900.0, "gamma_n": 1000.0,
           "gamma_t": 500.0, "mu": 0.28}
CIAMARRA = {"model": "ciamarra", "kn": 3200.0, "gamma_n": 10000.0, "gamma_t": 8000.0,
            "mu": 0.28}
LJ = {"model": "lennard-jones", "epsilon": 1e-4, "cutoff": 0.02}
#: photoelastic polyurethane, a lively restitution (the slip history is exercised)
HERTZ = {"model": "hertz-mindlin", "mu": 0.28,
         "material": {"youngs_modulus": 4.0e6, "poisson_ratio": 0.5, "restitution": 0.7}}
LAWS = {"hooke": HOOKE, "cundall-strack": HISTORY, "ciamarra": CIAMARRA, "lennard-jones": LJ,
        "hertz-mindlin": HERTZ}
#: the contact laws (the ones [walls.contact] applies to)
TOUCHING = [n for n in LAWS if n != "lennard-jones"]


def _open(particles, contact, steps, *, dump_every=50, gravity=(0.0, 0.0), width=0.1):
    return {"name": "t", "domain": {"shape": "open", "width": width, "height": width},
            "walls": {"kind": "none"},
            "particles": {"diameters": [0.01], "list": particles},
            "contact": dict(contact),
            "run": {"dt": "auto", "steps": steps, "dump_every": dump_every,
                    "gravity": list(gravity)}}


def two_disk(contact, oblique=False, steps=2000):
    """Head-on (or oblique, spinning) collision of unequal disks, touching within ~100 steps."""
    b = 0.004 if oblique else 0.0
    spin = {"omega": 40.0} if oblique else {}
    p = [{"x": 0.045, "y": 0.05, "vx": 0.2, **spin},
         {"x": 0.0555, "y": 0.05 + b, "vx": -0.2, "diameter": 0.0105,
          **({"omega": -70.0} if oblique else {})}]
    return _open(p, contact, steps)


def three_disk(contact, steps=2000):
    """Three disks thrown together, spinning: a cluster of simultaneous contacts."""
    p = [{"x": 0.045, "y": 0.045, "vx": 0.1, "vy": 0.05, "omega": 20.0},
         {"x": 0.0556, "y": 0.045, "vx": -0.1, "diameter": 0.0096, "omega": -10.0},
         {"x": 0.0503, "y": 0.0541, "vy": -0.1, "diameter": 0.0104, "omega": 5.0}]
    return _open(p, contact, steps)


def bounce(contact, steps=3000):
    """One disk dropped from just above the floor of a ghost-disk box: it bounces."""
    return {"name": "t", "domain": {"shape": "box", "width": 0.05, "height": 0.05},
            "walls": {"kind": "ghost", "spacing": "tangent"},
            "particles": {"diameters": [0.01], "list": [{"x": 0.0213, "y": 0.0058,
                                                          "vy": -0.3, "omega": 3.0}]},
            "contact": dict(contact),
            "run": {"dt": "auto", "steps": steps, "dump_every": 50, "gravity": [0.0, -9.81]}}


def box30(contact, steps=2000):
    return {"name": "t", "domain": {"shape": "box", "width": 0.07, "height": 0.07},
            "walls": {"kind": "ghost", "spacing": "tangent"},
            "particles": {"count": 30, "diameters": [0.0074, 0.0089], "fractions": [0.5, 0.5],
                          "speed": 0.3, "seed": 5},
            "contact": dict(contact),
            "run": {"dt": "auto", "steps": steps, "dump_every": 50, "gravity": [0.0, -9.81]}}


def annulus100(contact, steps=2000):
    return {"name": "t", "domain": {"shape": "annulus", "inner_radius": 0.04,
                                    "outer_radius": 0.07},
            "walls": {"kind": "ghost", "spacing": "tangent", "diameter": 0.008,
                      "inner_omega": 3.0},
            "particles": {"count": 100, "diameters": [0.0074, 0.0089],
                          "fractions": [0.6, 0.4], "speed": 0.2, "seed": 3},
            "contact": dict(contact),
            "run": {"dt": "auto", "steps": steps, "dump_every": 50}}


def fixed_dt(data, fraction=50):
    """dt = t_c / 50 (LJ: T / 50 of the oscillation about the potential minimum) for the
    stiffest pair (Hertz: at the scene's impact speed), set explicitly so these tests do
    not depend on the "auto" rule."""
    from lammpsgran.engines.lammps.deck import resolve_plugin
    from lammpsgran.plan import make_plan
    plan = make_plan(load_scene(data))
    resolve_plugin(plan)
    pair = plan.stiffest
    # a law LAMMPS runs as a fallback mapping (no plugin) honours the shorter of its contacts
    dt = min(plan.law.time_unit(pair), like_for_like(plan)[0].time_unit(pair)) / fraction
    data["run"]["dt"] = dt
    return data


def lj_quarter_dt(data):
    """Lennard-Jones gases are the most chaotic runs here: at the scene's auto dt (T/50) a
    rounding difference grows ~x4 every 50 steps and 1e-9 of a diameter is lost after ~500
    steps (see test_divergence_is_chaos_not_physics).  The 1000-step agreement test of a
    many-disk LJ gas therefore runs at dt/4, so its 1000 steps span the physical time over
    which the engines are known to agree to 1e-9."""
    if data["contact"]["model"] == "lennard-jones":
        data["run"]["dt"] /= 4
        data["run"]["steps"] = 1000   # measured at dt/4: 1e-9 d is lost at ~1650 steps (box)
        #                               and ~1300 (annulus); 5e-10 d at 1200 (annulus)
    return data


def run_both(data, tmp_path):
    """Run one scene in both engines (NumPy runs the deck's law: ciamarra -> its hooke)."""
    if data["run"].get("dt", "auto") == "auto":
        fixed_dt(data)
    both = crosscheck.run_both(load_scene(data), tmp_path)
    assert both.lammps_manifest.status == "ok", both.lammps_manifest.message
    assert both.numpy_manifest.status == "ok", both.numpy_manifest.message
    return both.plan, both.lammps_dir, both.numpy_dir, both.diameter


def check_agreement(plan, ldir, ndir, d, min_contacts=1):
    div = divergence(ldir, ndir, d)
    assert len(div.steps) == plan.steps // plan.dump_every + 1
    assert plan.steps >= 1000
    worst = float(div.position.max())
    assert worst < TOL, f"positions differ by {worst:.3e} d (agree until {div.agree_until()})"
    # velocities, spins and forces of free disks agree to rounding as well (1e-7 relative:
    # far above rounding, far below any physics difference).
    free = plan.system.free
    for fa, fb in zip(rd.iter_frames(ldir), rd.iter_frames(ndir)):
        for a, b in ((fa.v[free], fb.v[free]), (fa.omega[free], fb.omega[free]),
                     (fa.f, fb.f)):
            scale = max(float(np.abs(a).max()), 1e-300)
            assert float(np.abs(a - b).max()) <= 1e-7 * scale, fa.step
    # contacts.dump: same contacts, same forces (through single() at dump time)
    n_rows = 0
    for ca, cb in zip(rd.iter_contacts(ldir), rd.iter_contacts(ndir)):
        assert np.array_equal(ca.id1, cb.id1) and np.array_equal(ca.id2, cb.id2), ca.step
        n_rows += len(ca.id1)
        if len(ca.id1):
            scale = float(np.abs(ca.fn).max())
            assert np.abs(ca.fn - cb.fn).max() <= 1e-7 * scale
            assert np.abs(ca.fn_vec - cb.fn_vec).max() <= 1e-7 * scale
            assert np.abs(ca.ft_vec - cb.ft_vec).max() <= 1e-7 * scale
    assert n_rows >= min_contacts, "the run never touched: the test would prove nothing"
    ta, tb = rd.read_thermo(ldir), rd.read_thermo(ndir)
    for k in ("ke_trans", "ke_rot", "pe"):
        scale = max(float(np.abs(ta[k]).max()), 1e-300)
        assert np.abs(ta[k] - tb[k]).max() <= 1e-7 * scale, k
    return div


SMALL = [("two-disk head-on", lambda c: two_disk(c)),
         ("two-disk oblique spin", lambda c: two_disk(c, oblique=True)),
         ("three-disk", three_disk),
         ("bounce", bounce)]


@pytest.mark.parametrize("law", list(LAWS))
@pytest.mark.parametrize("case", [c[0] for c in SMALL])
def test_small_systems_agree(case, law, tmp_path):
    make = dict(SMALL)[case]
    plan, ldir, ndir, d = run_both(make(LAWS[law]), tmp_path)
    check_agreement(plan, ldir, ndir, d)


@pytest.mark.parametrize("law", list(LAWS))
def test_box_30_disks_agree(law, tmp_path):
    plan, ldir, ndir, d = run_both(lj_quarter_dt(fixed_dt(box30(LAWS[law]))), tmp_path)
    assert int(plan.system.free.sum()) == 30
    div = check_agreement(plan, ldir, ndir, d, min_contacts=20)
    print(f"box30 {law}: max position difference {div.position.max():.2e} d over "
          f"{plan.steps} steps")


@pytest.mark.parametrize("law", list(LAWS))
def test_annulus_100_disks_with_wheel_agree(law, tmp_path):
    plan, ldir, ndir, d = run_both(lj_quarter_dt(fixed_dt(annulus100(LAWS[law]))), tmp_path)
    assert int(plan.system.free.sum()) == 100
    assert plan.system.wheel_omega == 3.0
    div = check_agreement(plan, ldir, ndir, d, min_contacts=50)
    print(f"annulus100 {law}: max position difference {div.position.max():.2e} d over "
          f"{plan.steps} steps")
    # the wheel really turned (fix move rotate): its disks moved by omega * t * R
    last_l = list(rd.iter_frames(ldir))[-1]
    first = next(rd.iter_frames(ldir))
    wheel = plan.system.role == 2
    moved = np.hypot(*(last_l.x[wheel] - first.x[wheel]).T)
    assert moved.min() > 0.5 * 3.0 * plan.steps * plan.dt * 0.03


@pytest.mark.parametrize("law", TOUCHING)
@pytest.mark.parametrize("scene", ["box30", "annulus100"])
def test_walls_with_their_own_contact_agree(scene, law, tmp_path):
    """[walls.contact] on both engines, every contact law: the wall pairs take their own
    friction (and stiffness), the grains keep theirs, and LAMMPS (per-type-pair coefficients:
    gran/hooke/typed, gran/ciamarra, pair granular) and the NumPy engine (the neighbour
    list's wall pairs under the walls' law) agree as closely as without it."""
    make = {"box30": box30, "annulus100": annulus100}[scene]
    data = make(LAWS[law])
    own = {"mu": 1.0}
    if "kn" in LAWS[law]:
        own["kn"] = 6400.0            # a stiffer wall too: the walls' law binds dt
    data["walls"]["contact"] = own
    plan, ldir, ndir, d = run_both(fixed_dt(data), tmp_path)
    assert plan.wall_law is not None and plan.wall_law.mu == 1.0
    assert plan.law.mu == LAWS[law]["mu"]
    deck = (ldir / "in.lammps").read_text()
    assert deck.count("pair_coeff") >= 2, deck
    check_agreement(plan, ldir, ndir, d, min_contacts=20)


def test_cundall_strack_slides_and_agrees(tmp_path):
    """The Coulomb rescale of the history (|F_t| = mu |F_n|) is exercised and agrees.  The
    disks start at 1 m/s and every 10th step is dumped, so that sliding contacts are seen
    whatever the random packing (6-26 sliding samples for seeds 5-8, measured)."""
    data = box30(HISTORY, steps=2000)
    data["particles"]["speed"] = 1.0
    data["run"]["dump_every"] = 10
    plan, ldir, ndir, d = run_both(data, tmp_path)
    check_agreement(plan, ldir, ndir, d, min_contacts=20)
    sliding = 0
    for c in rd.iter_contacts(ldir):
        ft = np.hypot(*c.ft_vec.T)
        sliding += int(np.sum(np.isclose(ft, 0.28 * np.abs(c.fn), rtol=1e-9) & (ft > 0)))
    assert sliding > 0, "no contact reached the Coulomb limit: the rescale was not tested"


def test_divergence_is_chaos_not_physics(tmp_path):
    """The LJ gas loses 1e-9 agreement; LAMMPS-vs-NumPy separates no faster than the NumPy
    engine separates from itself after a one-ulp nudge -- rounding, amplified by chaos."""
    data = {"name": "t", "domain": {"shape": "box", "width": 0.15, "height": 0.15},
            "walls": {"kind": "ghost", "spacing": "tangent"},
            "particles": {"count": 120, "diameters": [0.008], "speed": 0.2, "seed": 11},
            "contact": dict(LJ), "run": {"dt": "auto", "steps": 1500, "dump_every": 25}}
    plan, ldir, ndir, d = run_both(data, tmp_path)
    nudged = plan.system.copy()
    free = nudged.free
    sign = np.random.default_rng(0).choice([-np.inf, np.inf], size=(int(free.sum()), 2))
    nudged.x[free] = np.nextafter(nudged.x[free], sign)
    pdir = tmp_path / "perturbed"
    execute(dataclasses.replace(plan, law=like_for_like(plan)[0], system=nudged), pdir,
            engine="numpy")
    eng = divergence(ldir, ndir, d)
    base = divergence(ndir, pdir, d)
    a_eng, a_base = eng.agree_until(), base.agree_until()
    print(f"LJ gas: LAMMPS vs NumPy within 1e-9 d until step {a_eng}; "
          f"NumPy vs NumPy+1ulp until step {a_base}")
    assert a_eng is not None and a_eng >= 300
    # both separate exponentially at the same rate: compare where both are well above
    # rounding and below saturation
    sel = (eng.position > 1e-12) & (eng.position < 1e-4) & (base.position > 1e-12) & \
          (base.position < 1e-4)
    assert sel.sum() >= 10
    steps = np.asarray(eng.steps)[sel]
    # the growth rates [decades per step] agree to 10% (measured: 0.0124 and 0.0124, 0.5%
    # apart): the engines' difference grows as a rounding error does, at the flow's rate
    rate_eng = np.polyfit(steps, np.log10(eng.position[sel]), 1)[0]
    rate_base = np.polyfit(steps, np.log10(base.position[sel]), 1)[0]
    assert rate_base > 0.002 and abs(rate_eng / rate_base - 1) < 0.1, (rate_eng, rate_base)
    # and its level is that of a one-ulp nudge, within a factor of 30 all along (measured:
    # 0.07-0.28 of it); a physics difference would start decades above rounding
    ratio = np.log10(eng.position[sel] / base.position[sel])
    assert np.all(np.abs(ratio) < 1.5), ratio


def test_disk_touching_the_wheel_at_step_0(tmp_path):
    """A disk touching the turning wheel at step 0: the step-0 forces (LAMMPS's setup, before
    fix move first moves the wheel) must see the wheel's velocity, so the deck sets it."""
    data = {"name": "t", "domain": {"shape": "annulus", "inner_radius": 0.04,
                                    "outer_radius": 0.09},
            "walls": {"kind": "ghost", "spacing": "tangent", "diameter": 0.008,
                      "inner_omega": 3.0},
            "particles": {"diameters": [0.008],
                          "list": [{"x": 0.0440, "y": 0.0, "vx": -0.05}]},
            "contact": dict(HOOKE), "run": {"dt": "auto", "steps": 1000, "dump_every": 50}}
    plan, ldir, ndir, d = run_both(data, tmp_path)
    check_agreement(plan, ldir, ndir, d)
