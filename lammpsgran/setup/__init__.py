"""From a validated scene to the initial arrays: ghost-disk walls, packings, the System."""
