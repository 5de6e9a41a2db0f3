/* ----------------------------------------------------------------------
   Plugin entry of gran/ciamarra and gran/hooke/typed: "plugin load
   gran_ciamarra.so" in a LAMMPS built with the PLUGIN package registers
   both pair styles.

   The plugin record below is the C structure the PLUGIN package reads
   (see LAMMPS's lammpsplugin.h).  Installed LAMMPS headers (the Python
   wheel's among them) do not ship that header, so the structure is
   declared here; the version string is taken from the running LAMMPS,
   whose loader compares it with its own.
------------------------------------------------------------------------- */

#include "lammps.h"
#include "pair_gran_ciamarra.h"

using namespace LAMMPS_NS;

extern "C" {
typedef void *(lammpsgran_factory1)(void *);
typedef void *(lammpsgran_factory2)(void *, int, char **);
typedef struct {
  const char *version;
  const char *style;
  const char *name;
  const char *info;
  const char *author;
  union {
    lammpsgran_factory1 *v1;
    lammpsgran_factory2 *v2;
  } creator;
  void *handle;
} lammpsgran_plugin_t;
typedef void (*lammpsgran_regfunc)(lammpsgran_plugin_t *, void *);

void lammpsplugin_init(void *lmp, void *handle, void *regfunc);
}

static Pair *gran_ciamarra_creator(LAMMPS *lmp)
{
  return new PairGranCiamarra(lmp);
}

static Pair *gran_hooke_typed_creator(LAMMPS *lmp)
{
  return new PairGranHookeTyped(lmp);
}

extern "C" void lammpsplugin_init(void *lmp, void *handle, void *regfunc)
{
  lammpsgran_plugin_t plugin;
  auto register_plugin = (lammpsgran_regfunc) regfunc;

  plugin.version = static_cast<LAMMPS *>(lmp)->version;
  plugin.style = "pair";
  plugin.name = "gran/ciamarra";
  plugin.info = "Ciamarra et al. (2004) granular contact: Hooke spring, loading-only normal "
                "dashpot, viscous shear capped by Coulomb (lammpsgran)";
  plugin.author = "lammpsgran";
  plugin.creator.v1 = (lammpsgran_factory1 *) &gran_ciamarra_creator;
  plugin.handle = handle;
  (*register_plugin)(&plugin, lmp);

  plugin.name = "gran/hooke/typed";
  plugin.info = "LAMMPS's gran/hooke law with per-type-pair coefficients (lammpsgran)";
  plugin.creator.v1 = (lammpsgran_factory1 *) &gran_hooke_typed_creator;
  (*register_plugin)(&plugin, lmp);
}
