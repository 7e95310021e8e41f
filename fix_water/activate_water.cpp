#include "activate_water.h"

#include "atom.h"
#include "error.h"
#include "fix_oedometer.h"
#include "force.h"
#include "modify.h"
#include "water_pair.h"
#include "water_property.h"

using namespace LAMMPS_NS;

void ActivateWater::command(int narg, char ** /*arg*/)
{
  if (narg != 0) error->all(FLERR, "activate_water takes no arguments");
  // the water is the contact springs (a water pair style), the pressure field (fix
  // water/pressure) or both; the field alone needs no water pair
  WaterPair *pair = WaterPair::lookup(lmp);
  bool field = !modify->get_fix_by_style("^water/pressure$").empty();
  if (!pair && !field)
    error->all(FLERR, "activate_water needs pair_style gran/hooke/history/water, water (in hybrid/overlay), "
               "or a fix water/pressure");

  WaterProperty water;
  water.find(lmp, "activate_water");
  double **x = atom->x;
  for (int i = 0; i < atom->nlocal; i++)
    for (int k = 0; k < 3; k++) water.x0[i][k] = x[i][k];
  // ghost copies of x0 refresh when the next run sets up

  if (pair) pair->activate();
  for (auto fix : modify->get_fix_by_style("^oedometer$"))
    dynamic_cast<FixOedometer *>(fix)->activate();
}
