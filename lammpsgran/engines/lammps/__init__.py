"""The LAMMPS engine: the deck (:mod:`.deck`), the runner (:mod:`.runner`) and MPICH's
``libmpi.so.12`` found for the wheel (:mod:`.mpi`)."""
