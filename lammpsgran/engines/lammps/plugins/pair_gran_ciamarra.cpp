/* ----------------------------------------------------------------------
   gran/ciamarra: the contact law of Ciamarra, Coniglio & Nicodemi,
   PRL 92, 194301 (2004) (lammpsgran's seed report, eq. 11-12).

   For two spheres i, j in contact (overlap delta = ri + rj - r > 0):

     F_n = kn delta + meff gamma_n |v_n|   while they approach (v_n < 0)
     F_n = kn delta                        while they separate
     F_t = -min(meff gamma_t |v_t|, mu |F_n|) v_t / |v_t|

   with v_n the relative normal velocity, v_t the relative velocity of
   the two surfaces at the contact point (translation and rotation), and
   meff = mi mj / (mi + mj), or the other atom's mass when one belongs to
   the group of fix freeze (as the stock gran styles treat frozen atoms).
   The normal damping acts only on loading, so F_n is never attractive
   and the restitution and contact time are those of lammpsgran's
   laws.collision.ciamarra_collision.  No history is kept: the shear
   force is viscous, capped by Coulomb.  The torque on each atom uses
   its full radius as lever arm.  No energy is tallied (as gran/hooke).

   gran/hooke/typed is the same code with the normal dashpot in both
   phases: LAMMPS's gran/hooke (kn NULL gamma_n gamma_t mu 1), the same
   doubles, with per-type-pair coefficients (a wall's own grip).

   pair_style gran/ciamarra kn gamma_n gamma_t mu
   pair_style gran/hooke/typed kn gamma_n gamma_t mu
   pair_coeff * *
   pair_coeff I J kn gamma_n gamma_t mu     (optional: a type pair's own
                                             coefficients, e.g. a wall's grip)

   Restart files keep the global and the per-type-pair coefficients; a
   file written before per-type-pair coefficients existed reads the same.

   Written for lammpsgran, which compiles it as a plugin against the
   headers of the LAMMPS it runs (lammpsgran plugin build).
------------------------------------------------------------------------- */

#include "pair_gran_ciamarra.h"

#include "atom.h"
#include "comm.h"
#include "error.h"
#include "fix.h"
#include "force.h"
#include "memory.h"
#include "modify.h"
#include "neigh_list.h"
#include "neighbor.h"
#include "utils.h"

#include <cmath>
#include <cstring>

using namespace LAMMPS_NS;

namespace {

// The law on one pair in contact: del = xi - xj, vr = vi - vj,
// wsum = radi*omega_i + radj*omega_j.  Returns ccel = F_n / r (positive:
// repulsive; the normal force on i is del*ccel) and the tangential force
// on i in fs[3]; rinv = 1/r for the caller's torque.  The operations are
// those, in that order, of lammpsgran's NumPy engine (laws.contact), so
// that both engines give the same doubles.
inline double ciamarra_law(int loading_only, double kn, double gamman, double gammat, double xmu,
                           double delx, double dely, double delz, double rsq,
                           double radsum, const double *vr, const double *wsum,
                           double meff, double *fs, double &rinv)
{
  const double r = sqrt(rsq);
  rinv = 1.0 / r;
  const double rsqinv = 1.0 / rsq;

  // normal component of the relative velocity; vnnr < 0 while approaching

  const double vnnr = vr[0] * delx + vr[1] * dely + vr[2] * delz;
  const double vnscale = vnnr * rsqinv;
  const double vt1 = vr[0] - delx * vnscale;
  const double vt2 = vr[1] - dely * vnscale;
  const double vt3 = vr[2] - delz * vnscale;

  // Hooke spring + dashpot on the approach only (the Heaviside of the law),
  // or in both phases (gran/hooke)

  double ccel = kn * (radsum - r) * rinv;
  if (vnnr < 0.0 || !loading_only) ccel -= meff * gamman * vnnr * rsqinv;

  // relative surface velocity at the contact point

  const double wr1 = wsum[0] * rinv;
  const double wr2 = wsum[1] * rinv;
  const double wr3 = wsum[2] * rinv;
  const double vtr1 = vt1 - (delz * wr2 - dely * wr3);
  const double vtr2 = vt2 - (delx * wr3 - delz * wr1);
  const double vtr3 = vt3 - (dely * wr1 - delx * wr2);
  const double vrel = sqrt(vtr1 * vtr1 + vtr2 * vtr2 + vtr3 * vtr3);

  // viscous shear capped by Coulomb: |F_t| = min(meff gamma_t vrel, mu |F_n|)

  double ft = 0.0;
  if (vrel != 0.0) {
    const double fn = fabs(ccel * r) * xmu;
    ft = fn / vrel;
    const double visc = meff * gammat;
    if (visc < ft) ft = visc;
  }
  fs[0] = -ft * vtr1;
  fs[1] = -ft * vtr2;
  fs[2] = -ft * vtr3;
  return ccel;
}

}    // namespace

/* ---------------------------------------------------------------------- */

PairGranCiamarra::PairGranCiamarra(LAMMPS *lmp) : Pair(lmp)
{
  single_enable = 1;
  no_virial_fdotr_compute = 1;
  centroidstressflag = CENTROID_NOTAVAIL;
  finitecutflag = 1;

  // single() extras for compute pair/local p1..p4: the tangential force on
  // i (x, y, z) and its magnitude, as the gran/hooke styles report them

  single_extra = 4;
  svector = new double[single_extra];

  kn = gamman = gammat = xmu = 0.0;
  freeze_group_bit = 0;
  onerad_dynamic = onerad_frozen = maxrad_dynamic = maxrad_frozen = nullptr;
  kn_ij = gamman_ij = gammat_ij = xmu_ij = nullptr;
  own_ij = nullptr;
  any_own = 0;
  loading_only = 1;
}

PairGranHookeTyped::PairGranHookeTyped(LAMMPS *lmp) : PairGranCiamarra(lmp)
{
  loading_only = 0;
}

/* ---------------------------------------------------------------------- */

PairGranCiamarra::~PairGranCiamarra()
{
  delete[] svector;
  if (allocated) {
    memory->destroy(setflag);
    memory->destroy(cutsq);
    memory->destroy(kn_ij);
    memory->destroy(gamman_ij);
    memory->destroy(gammat_ij);
    memory->destroy(xmu_ij);
    memory->destroy(own_ij);
    delete[] onerad_dynamic;
    delete[] onerad_frozen;
    delete[] maxrad_dynamic;
    delete[] maxrad_frozen;
  }
}

/* ---------------------------------------------------------------------- */

void PairGranCiamarra::compute(int eflag, int vflag)
{
  ev_init(eflag, vflag);

  double **x = atom->x;
  double **v = atom->v;
  double **f = atom->f;
  double **omega = atom->omega;
  double **torque = atom->torque;
  double *radius = atom->radius;
  double *rmass = atom->rmass;
  int *mask = atom->mask;
  int *type = atom->type;
  const int nlocal = atom->nlocal;
  const int newton_pair = force->newton_pair;

  const int inum = list->inum;
  int *ilist = list->ilist;
  int *numneigh = list->numneigh;
  int **firstneigh = list->firstneigh;

  double vr[3], wsum[3], fs[3];

  for (int ii = 0; ii < inum; ii++) {
    const int i = ilist[ii];
    const double xtmp = x[i][0];
    const double ytmp = x[i][1];
    const double ztmp = x[i][2];
    const double radi = radius[i];
    const int itype = type[i];
    int *jlist = firstneigh[i];
    const int jnum = numneigh[i];

    for (int jj = 0; jj < jnum; jj++) {
      const int j = jlist[jj] & NEIGHMASK;

      const double delx = xtmp - x[j][0];
      const double dely = ytmp - x[j][1];
      const double delz = ztmp - x[j][2];
      const double rsq = delx * delx + dely * dely + delz * delz;
      const double radj = radius[j];
      const double radsum = radi + radj;

      if (rsq >= radsum * radsum) continue;

      vr[0] = v[i][0] - v[j][0];
      vr[1] = v[i][1] - v[j][1];
      vr[2] = v[i][2] - v[j][2];
      wsum[0] = radi * omega[i][0] + radj * omega[j][0];
      wsum[1] = radi * omega[i][1] + radj * omega[j][1];
      wsum[2] = radi * omega[i][2] + radj * omega[j][2];

      // a frozen atom is infinitely massive: meff = the other atom's mass

      const double mi = rmass[i];
      const double mj = rmass[j];
      double meff = mi * mj / (mi + mj);
      if (mask[i] & freeze_group_bit) meff = mj;
      if (mask[j] & freeze_group_bit) meff = mi;

      // the pair's own coefficients where some pair has them, else the global law (no
      // lookup: a deck without per-type-pair coefficients runs as before they existed)
      double c_kn = kn, c_gn = gamman, c_gt = gammat, c_mu = xmu;
      if (any_own) {
        const int jtype = type[j];
        c_kn = kn_ij[itype][jtype];
        c_gn = gamman_ij[itype][jtype];
        c_gt = gammat_ij[itype][jtype];
        c_mu = xmu_ij[itype][jtype];
      }
      double rinv;
      const double ccel = ciamarra_law(loading_only, c_kn, c_gn, c_gt, c_mu, delx, dely, delz,
                                       rsq, radsum, vr, wsum, meff, fs, rinv);

      const double fx = delx * ccel + fs[0];
      const double fy = dely * ccel + fs[1];
      const double fz = delz * ccel + fs[2];
      f[i][0] += fx;
      f[i][1] += fy;
      f[i][2] += fz;

      // torque of the tangential force, lever arm = each atom's radius

      const double tor1 = rinv * (dely * fs[2] - delz * fs[1]);
      const double tor2 = rinv * (delz * fs[0] - delx * fs[2]);
      const double tor3 = rinv * (delx * fs[1] - dely * fs[0]);
      torque[i][0] -= radi * tor1;
      torque[i][1] -= radi * tor2;
      torque[i][2] -= radi * tor3;

      if (newton_pair || j < nlocal) {
        f[j][0] -= fx;
        f[j][1] -= fy;
        f[j][2] -= fz;
        torque[j][0] -= radj * tor1;
        torque[j][1] -= radj * tor2;
        torque[j][2] -= radj * tor3;
      }

      if (evflag) ev_tally_xyz(i, j, nlocal, newton_pair, 0.0, 0.0, fx, fy, fz, delx, dely, delz);
    }
  }
}

/* ----------------------------------------------------------------------
   allocate all arrays
------------------------------------------------------------------------- */

void PairGranCiamarra::allocate()
{
  allocated = 1;
  const int n = atom->ntypes;

  memory->create(setflag, n + 1, n + 1, "pair:setflag");
  for (int i = 1; i <= n; i++)
    for (int j = i; j <= n; j++) setflag[i][j] = 0;

  memory->create(cutsq, n + 1, n + 1, "pair:cutsq");
  memory->create(kn_ij, n + 1, n + 1, "pair:kn_ij");
  memory->create(gamman_ij, n + 1, n + 1, "pair:gamman_ij");
  memory->create(gammat_ij, n + 1, n + 1, "pair:gammat_ij");
  memory->create(xmu_ij, n + 1, n + 1, "pair:xmu_ij");
  memory->create(own_ij, n + 1, n + 1, "pair:own_ij");
  for (int i = 0; i <= n; i++)
    for (int j = 0; j <= n; j++) own_ij[i][j] = 0;

  onerad_dynamic = new double[n + 1];
  onerad_frozen = new double[n + 1];
  maxrad_dynamic = new double[n + 1];
  maxrad_frozen = new double[n + 1];
}

/* ----------------------------------------------------------------------
   global settings: kn gamma_n gamma_t mu
------------------------------------------------------------------------- */

void PairGranCiamarra::settings(int narg, char **arg)
{
  if (narg != 4)
    error->all(FLERR, "Illegal pair_style gran/ciamarra command: expected kn gamma_n gamma_t mu");

  kn = utils::numeric(FLERR, arg[0], false, lmp);
  gamman = utils::numeric(FLERR, arg[1], false, lmp);
  gammat = utils::numeric(FLERR, arg[2], false, lmp);
  xmu = utils::numeric(FLERR, arg[3], false, lmp);

  if (kn < 0.0 || gamman < 0.0 || gammat < 0.0 || xmu < 0.0)
    error->all(FLERR, "Illegal pair_style gran/ciamarra command: negative coefficient");
}

/* ----------------------------------------------------------------------
   set coeffs for one or more type pairs: "pair_coeff I J" (the global
   law) or "pair_coeff I J kn gamma_n gamma_t mu" (the pairs' own)
------------------------------------------------------------------------- */

void PairGranCiamarra::coeff(int narg, char **arg)
{
  if (narg != 2 && narg != 6)
    error->all(FLERR, "Incorrect args for pair coefficients: pair_coeff I J [kn gamma_n "
               "gamma_t mu]");
  if (!allocated) allocate();

  int ilo, ihi, jlo, jhi;
  utils::bounds(FLERR, arg[0], 1, atom->ntypes, ilo, ihi, error);
  utils::bounds(FLERR, arg[1], 1, atom->ntypes, jlo, jhi, error);

  const int own = narg == 6;
  double c[4] = {0.0, 0.0, 0.0, 0.0};
  if (own) {
    for (int m = 0; m < 4; m++) c[m] = utils::numeric(FLERR, arg[2 + m], false, lmp);
    if (c[0] < 0.0 || c[1] < 0.0 || c[2] < 0.0 || c[3] < 0.0)
      error->all(FLERR, "Incorrect args for pair coefficients: negative coefficient");
  }

  int count = 0;
  for (int i = ilo; i <= ihi; i++) {
    for (int j = (jlo > i ? jlo : i); j <= jhi; j++) {
      setflag[i][j] = 1;
      own_ij[i][j] = own;
      if (own) {
        kn_ij[i][j] = c[0];
        gamman_ij[i][j] = c[1];
        gammat_ij[i][j] = c[2];
        xmu_ij[i][j] = c[3];
      }
      count++;
    }
  }

  if (count == 0) error->all(FLERR, "Incorrect args for pair coefficients");
}

/* ----------------------------------------------------------------------
   init specific to this pair style
------------------------------------------------------------------------- */

void PairGranCiamarra::init_style()
{
  if (!atom->radius_flag || !atom->rmass_flag || !atom->omega_flag || !atom->torque_flag)
    error->all(FLERR, "Pair gran/ciamarra requires atom attributes radius, rmass, omega, torque "
               "(atom_style sphere)");
  if (comm->ghost_velocity == 0)
    error->all(FLERR, "Pair gran/ciamarra requires ghost atoms store velocity (comm_modify vel yes)");

  // a size-based neighbor list: pairs within ri + rj + skin

  neighbor->add_request(this, NeighConst::REQ_SIZE);

  // atoms of a fix freeze are infinitely massive in meff

  auto freeze = modify->get_fix_by_style("^freeze");
  if (freeze.size() > 1) error->all(FLERR, "Pair gran/ciamarra supports only one fix freeze");
  freeze_group_bit = freeze.empty() ? 0 : freeze.front()->groupbit;

  for (auto *fix : modify->get_fix_list())
    if (fix->rigid_flag)
      error->all(FLERR, "Pair gran/ciamarra does not support rigid bodies (fix {})", fix->style);

  // does any type pair have coefficients of its own? (coeff() or read_restart() set them)

  const int ntypes = atom->ntypes;
  any_own = 0;
  for (int i = 1; i <= ntypes; i++)
    for (int j = i; j <= ntypes; j++)
      if (own_ij[i][j]) any_own = 1;

  // largest radius per type, of dynamic and of frozen atoms, for the cutoff

  for (int t = 1; t <= ntypes; t++) onerad_dynamic[t] = onerad_frozen[t] = 0.0;

  double *radius = atom->radius;
  int *mask = atom->mask;
  int *type = atom->type;
  const int nlocal = atom->nlocal;
  for (int i = 0; i < nlocal; i++) {
    double *one = (mask[i] & freeze_group_bit) ? onerad_frozen : onerad_dynamic;
    if (radius[i] > one[type[i]]) one[type[i]] = radius[i];
  }

  MPI_Allreduce(&onerad_dynamic[1], &maxrad_dynamic[1], ntypes, MPI_DOUBLE, MPI_MAX, world);
  MPI_Allreduce(&onerad_frozen[1], &maxrad_frozen[1], ntypes, MPI_DOUBLE, MPI_MAX, world);
}

/* ----------------------------------------------------------------------
   init for one type pair i,j and corresponding j,i: the cutoff is the
   largest radius sum a contact can have (frozen-frozen pairs excluded)
------------------------------------------------------------------------- */

double PairGranCiamarra::init_one(int i, int j)
{
  if (!allocated) allocate();

  // the pair's own coefficients, or the global law; symmetric in i, j

  if (!own_ij[i][j]) {
    kn_ij[i][j] = kn;
    gamman_ij[i][j] = gamman;
    gammat_ij[i][j] = gammat;
    xmu_ij[i][j] = xmu;
  }
  kn_ij[j][i] = kn_ij[i][j];
  gamman_ij[j][i] = gamman_ij[i][j];
  gammat_ij[j][i] = gammat_ij[i][j];
  xmu_ij[j][i] = xmu_ij[i][j];

  double cut = maxrad_dynamic[i] + maxrad_dynamic[j];
  if (maxrad_frozen[i] + maxrad_dynamic[j] > cut) cut = maxrad_frozen[i] + maxrad_dynamic[j];
  if (maxrad_dynamic[i] + maxrad_frozen[j] > cut) cut = maxrad_dynamic[i] + maxrad_frozen[j];
  return cut;
}

/* ----------------------------------------------------------------------
   proc 0 writes to restart file
------------------------------------------------------------------------- */

void PairGranCiamarra::write_restart(FILE *fp)
{
  // per pair: 0 unset, 1 the global law, 2 its own coefficients (which
  // follow); files of the global law alone read as before they existed

  write_restart_settings(fp);
  for (int i = 1; i <= atom->ntypes; i++)
    for (int j = i; j <= atom->ntypes; j++) {
      const int flag = setflag[i][j] ? (own_ij[i][j] ? 2 : 1) : 0;
      fwrite(&flag, sizeof(int), 1, fp);
      if (flag == 2) {
        fwrite(&kn_ij[i][j], sizeof(double), 1, fp);
        fwrite(&gamman_ij[i][j], sizeof(double), 1, fp);
        fwrite(&gammat_ij[i][j], sizeof(double), 1, fp);
        fwrite(&xmu_ij[i][j], sizeof(double), 1, fp);
      }
    }
}

/* ----------------------------------------------------------------------
   proc 0 reads from restart file, bcasts
------------------------------------------------------------------------- */

void PairGranCiamarra::read_restart(FILE *fp)
{
  read_restart_settings(fp);
  allocate();

  const int me = comm->me;
  for (int i = 1; i <= atom->ntypes; i++)
    for (int j = i; j <= atom->ntypes; j++) {
      int flag = 0;
      if (me == 0) utils::sfread(FLERR, &flag, sizeof(int), 1, fp, nullptr, error);
      MPI_Bcast(&flag, 1, MPI_INT, 0, world);
      setflag[i][j] = flag ? 1 : 0;
      own_ij[i][j] = flag == 2;
      if (flag == 2) {
        double c[4];
        if (me == 0) utils::sfread(FLERR, c, sizeof(double), 4, fp, nullptr, error);
        MPI_Bcast(c, 4, MPI_DOUBLE, 0, world);
        kn_ij[i][j] = c[0];
        gamman_ij[i][j] = c[1];
        gammat_ij[i][j] = c[2];
        xmu_ij[i][j] = c[3];
      }
    }
}

/* ---------------------------------------------------------------------- */

void PairGranCiamarra::write_restart_settings(FILE *fp)
{
  fwrite(&kn, sizeof(double), 1, fp);
  fwrite(&gamman, sizeof(double), 1, fp);
  fwrite(&gammat, sizeof(double), 1, fp);
  fwrite(&xmu, sizeof(double), 1, fp);
}

/* ---------------------------------------------------------------------- */

void PairGranCiamarra::read_restart_settings(FILE *fp)
{
  if (comm->me == 0) {
    utils::sfread(FLERR, &kn, sizeof(double), 1, fp, nullptr, error);
    utils::sfread(FLERR, &gamman, sizeof(double), 1, fp, nullptr, error);
    utils::sfread(FLERR, &gammat, sizeof(double), 1, fp, nullptr, error);
    utils::sfread(FLERR, &xmu, sizeof(double), 1, fp, nullptr, error);
  }
  MPI_Bcast(&kn, 1, MPI_DOUBLE, 0, world);
  MPI_Bcast(&gamman, 1, MPI_DOUBLE, 0, world);
  MPI_Bcast(&gammat, 1, MPI_DOUBLE, 0, world);
  MPI_Bcast(&xmu, 1, MPI_DOUBLE, 0, world);
}

/* ----------------------------------------------------------------------
   one pair, for compute pair/local: fforce = F_n / r, no energy;
   svector = tangential force on i (x, y, z) and its magnitude
------------------------------------------------------------------------- */

double PairGranCiamarra::single(int i, int j, int itype, int jtype, double rsq,
                                double /*factor_coul*/, double /*factor_lj*/, double &fforce)
{
  double *radius = atom->radius;
  const double radi = radius[i];
  const double radj = radius[j];
  const double radsum = radi + radj;

  if (rsq >= radsum * radsum) {
    fforce = 0.0;
    for (int m = 0; m < single_extra; m++) svector[m] = 0.0;
    return 0.0;
  }

  double **x = atom->x;
  double **v = atom->v;
  double **omega = atom->omega;
  double *rmass = atom->rmass;
  int *mask = atom->mask;

  const double delx = x[i][0] - x[j][0];
  const double dely = x[i][1] - x[j][1];
  const double delz = x[i][2] - x[j][2];
  double vr[3] = {v[i][0] - v[j][0], v[i][1] - v[j][1], v[i][2] - v[j][2]};
  double wsum[3] = {radi * omega[i][0] + radj * omega[j][0],
                    radi * omega[i][1] + radj * omega[j][1],
                    radi * omega[i][2] + radj * omega[j][2]};

  const double mi = rmass[i];
  const double mj = rmass[j];
  double meff = mi * mj / (mi + mj);
  if (mask[i] & freeze_group_bit) meff = mj;
  if (mask[j] & freeze_group_bit) meff = mi;

  double fs[3], rinv;
  fforce = ciamarra_law(loading_only, kn_ij[itype][jtype], gamman_ij[itype][jtype], gammat_ij[itype][jtype],
                        xmu_ij[itype][jtype], delx, dely, delz, rsq, radsum, vr, wsum, meff,
                        fs, rinv);
  svector[0] = fs[0];
  svector[1] = fs[1];
  svector[2] = fs[2];
  svector[3] = sqrt(fs[0] * fs[0] + fs[1] * fs[1] + fs[2] * fs[2]);
  return 0.0;
}
