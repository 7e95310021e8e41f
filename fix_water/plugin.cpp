/* Registers the water-element styles with LAMMPS (`plugin load fixwaterplugin.so`). */
#include "lammpsplugin.h"

#include "activate_water.h"
#include "adopt_contact_history.h"
#include "compute_contact_local.h"
#include "compute_water_stress_atom.h"
#include "fix_contact_history.h"
#include "fix_equilibrium_check.h"
#include "fix_oedometer.h"
#include "fix_water_field.h"
#include "fix_water_pressure.h"
#include "fix_weight.h"
#include "fix_water_undrained.h"
#include "pair_gran_hooke_history_water.h"
#include "pair_water.h"

using namespace LAMMPS_NS;

static Pair *pair_water_creator(LAMMPS *lmp) { return new PairWater(lmp); }
static Pair *pair_fused_creator(LAMMPS *lmp) { return new PairGranHookeHistoryWater(lmp); }
static Fix *fix_contact_history_creator(LAMMPS *lmp, int narg, char **arg)
{
  return new FixContactHistory(lmp, narg, arg);
}
static Fix *fix_oedometer_creator(LAMMPS *lmp, int narg, char **arg) { return new FixOedometer(lmp, narg, arg); }
static Fix *fix_water_pressure_creator(LAMMPS *lmp, int narg, char **arg)
{
  return new FixWaterPressure(lmp, narg, arg);
}
static Fix *fix_water_field_creator(LAMMPS *lmp, int narg, char **arg) { return new FixWaterField(lmp, narg, arg); }
static Fix *fix_equilibrium_check_creator(LAMMPS *lmp, int narg, char **arg)
{
  return new FixEquilibriumCheck(lmp, narg, arg);
}
static Fix *fix_weight_creator(LAMMPS *lmp, int narg, char **arg) { return new FixWeight(lmp, narg, arg); }
static Fix *fix_water_undrained_creator(LAMMPS *lmp, int narg, char **arg)
{
  return new FixWaterUndrained(lmp, narg, arg);
}
static Compute *compute_contact_local_creator(LAMMPS *lmp, int narg, char **arg)
{
  return new ComputeContactLocal(lmp, narg, arg);
}
static Compute *compute_water_stress_creator(LAMMPS *lmp, int narg, char **arg)
{
  return new ComputeWaterStressAtom(lmp, narg, arg);
}
static Command *activate_water_creator(LAMMPS *lmp) { return new ActivateWater(lmp); }
static Command *adopt_contact_history_creator(LAMMPS *lmp) { return new AdoptContactHistory(lmp); }

extern "C" void lammpsplugin_init(void *lmp, void *handle, void *regfunc)
{
  auto register_plugin = (lammpsplugin_regfunc) regfunc;
  lammpsplugin_t plugin;
  plugin.version = LAMMPS_VERSION_STRING;
  plugin.author = "porewater developers";
  plugin.handle = handle;

  plugin.style = "pair";
  plugin.name = "water";
  plugin.info = "water element of Cui, Chan & Nouri (2017)";
  plugin.creator.v1 = (lammpsplugin_factory1 *) &pair_water_creator;
  (*register_plugin)(&plugin, lmp);

  plugin.name = "gran/hooke/history/water";
  plugin.info = "gran/hooke/history and the water element in one contact loop";
  plugin.creator.v1 = (lammpsplugin_factory1 *) &pair_fused_creator;
  (*register_plugin)(&plugin, lmp);

  plugin.style = "fix";
  plugin.name = "CONTACT_HISTORY";
  plugin.info = "contact history of gran/hooke/history/water (made by the pair)";
  plugin.creator.v2 = (lammpsplugin_factory2 *) &fix_contact_history_creator;
  (*register_plugin)(&plugin, lmp);

  plugin.name = "oedometer";
  plugin.info = "six servo-controlled oedometer walls with water contacts";
  plugin.creator.v2 = (lammpsplugin_factory2 *) &fix_oedometer_creator;
  (*register_plugin)(&plugin, lmp);

  plugin.name = "water/pressure";
  plugin.info = "layered pore-pressure field: interface body forces and wall loads";
  plugin.creator.v2 = (lammpsplugin_factory2 *) &fix_water_pressure_creator;
  (*register_plugin)(&plugin, lmp);

  plugin.name = "water/field";
  plugin.info = "pore-pressure field on a grid: nodal pressures, grain forces, nodal volume changes, wall loads";
  plugin.creator.v2 = (lammpsplugin_factory2 *) &fix_water_field_creator;
  (*register_plugin)(&plugin, lmp);

  plugin.name = "equilibrium/check";
  plugin.info = "verified equilibrium: unbalanced-force ratio and servo error of an oedometer";
  plugin.creator.v2 = (lammpsplugin_factory2 *) &fix_equilibrium_check_creator;
  (*register_plugin)(&plugin, lmp);

  plugin.name = "weight";
  plugin.info = "the true weight rho V g of each sphere";
  plugin.creator.v2 = (lammpsplugin_factory2 *) &fix_weight_creator;
  (*register_plugin)(&plugin, lmp);

  plugin.name = "water/undrained";
  plugin.info = "the pore water sealed in the cell: one uniform pressure from the box volume";
  plugin.creator.v2 = (lammpsplugin_factory2 *) &fix_water_undrained_creator;
  (*register_plugin)(&plugin, lmp);

  plugin.style = "compute";
  plugin.name = "water/stress/atom";
  plugin.info = "per-atom water stress (Eq 36)";
  plugin.creator.v2 = (lammpsplugin_factory2 *) &compute_water_stress_creator;
  (*register_plugin)(&plugin, lmp);

  plugin.name = "contact/local";
  plugin.info = "the contact network: solid normal and water force per contact";
  plugin.creator.v2 = (lammpsplugin_factory2 *) &compute_contact_local_creator;
  (*register_plugin)(&plugin, lmp);

  plugin.style = "command";
  plugin.name = "activate_water";
  plugin.info = "record the water reference state";
  plugin.creator.v1 = (lammpsplugin_factory1 *) &activate_water_creator;
  (*register_plugin)(&plugin, lmp);

  plugin.name = "adopt_contact_history";
  plugin.info = "keep the granular contact history across read_restart";
  plugin.creator.v1 = (lammpsplugin_factory1 *) &adopt_contact_history_creator;
  (*register_plugin)(&plugin, lmp);
}
