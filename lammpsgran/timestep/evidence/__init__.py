"""The runs that give the timestep rules (:mod:`lammpsgran.timestep`) their evidence: where
each integrator goes unstable (:mod:`.stability`), the flow dt's error budget over a dt
ladder (:mod:`.converge`), and speed against accuracy (:mod:`.tradeoff`, and for a flow's
averaged observables :mod:`.tradeoff_flow`).  They run engines, so they sit above them; the
rules themselves sit below (a plan's dt)."""
