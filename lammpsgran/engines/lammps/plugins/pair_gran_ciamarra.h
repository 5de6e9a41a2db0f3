/* -*- c++ -*- ----------------------------------------------------------
   gran/ciamarra: the contact law of Ciamarra, Coniglio & Nicodemi,
   PRL 92, 194301 (2004) (lammpsgran's seed report, eq. 11-12), as a
   LAMMPS pair style, and gran/hooke/typed: LAMMPS's gran/hooke (damping
   in both phases) with per-type-pair coefficients.  Written for
   lammpsgran; builds as a plugin
   ("plugin load") or inside a LAMMPS source tree (copy this file and
   pair_gran_ciamarra.cpp into src/GRANULAR/).
------------------------------------------------------------------------- */

#ifdef PAIR_CLASS
// clang-format off
PairStyle(gran/ciamarra,PairGranCiamarra);
PairStyle(gran/hooke/typed,PairGranHookeTyped);
// clang-format on
#else

#ifndef LMP_PAIR_GRAN_CIAMARRA_H
#define LMP_PAIR_GRAN_CIAMARRA_H

#include "pair.h"

namespace LAMMPS_NS {

class PairGranCiamarra : public Pair {
 public:
  PairGranCiamarra(class LAMMPS *);
  ~PairGranCiamarra() override;

  void compute(int, int) override;
  void settings(int, char **) override;
  void coeff(int, char **) override;
  void init_style() override;
  double init_one(int, int) override;
  void write_restart(FILE *) override;
  void read_restart(FILE *) override;
  void write_restart_settings(FILE *) override;
  void read_restart_settings(FILE *) override;
  double single(int, int, int, int, double, double, double, double &) override;

 protected:
  double kn;          // normal spring [force/distance]
  double gamman;      // normal damping rate [1/time], loading only
  double gammat;      // tangential (shear) damping rate [1/time]
  double xmu;         // Coulomb friction coefficient
  int freeze_group_bit;    // atoms of fix freeze: infinitely massive

  // per type pair (pair_coeff I J kn gamma_n gamma_t mu; the global values otherwise)
  double **kn_ij, **gamman_ij, **gammat_ij, **xmu_ij;
  int **own_ij;       // 1 where pair_coeff gave the pair its own coefficients
  int any_own;        // some pair has its own: look them up (else the globals, no lookup)

  double *onerad_dynamic, *onerad_frozen;    // per type, this rank
  double *maxrad_dynamic, *maxrad_frozen;    // per type, all ranks

  int loading_only;   // 1: the dashpot acts while the disks approach only (ciamarra)

  void allocate();
};

// gran/hooke's law (the dashpot in both phases) with per-type-pair coefficients
class PairGranHookeTyped : public PairGranCiamarra {
 public:
  PairGranHookeTyped(class LAMMPS *);
};

}    // namespace LAMMPS_NS

#endif
#endif
