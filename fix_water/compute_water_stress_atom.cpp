#include "compute_water_stress_atom.h"

#include "atom.h"
#include "error.h"
#include "fix_oedometer.h"
#include "force.h"
#include "memory.h"
#include "modify.h"
#include "pair_water.h"
#include "update.h"

#include <cstring>

using namespace LAMMPS_NS;

ComputeWaterStressAtom::ComputeWaterStressAtom(LAMMPS *lmp, int narg, char **arg) :
    Compute(lmp, narg, arg), nmax(0), stress(nullptr), pair(nullptr), walls(nullptr)
{
  if (narg != 3) error->all(FLERR, "compute water/stress/atom takes no arguments");
  peratom_flag = 1;
  size_peratom_cols = 6;
}

ComputeWaterStressAtom::~ComputeWaterStressAtom()
{
  memory->destroy(stress);
}

void ComputeWaterStressAtom::init()
{
  pair = dynamic_cast<PairWater *>(force->pair_match("^water", 0));
  if (!pair) error->all(FLERR, "compute water/stress/atom needs pair_style water (in hybrid/overlay)");
  auto fixes = modify->get_fix_by_style("^oedometer$");
  walls = fixes.empty() ? nullptr : dynamic_cast<FixOedometer *>(fixes.front());
}

void ComputeWaterStressAtom::compute_peratom()
{
  invoked_peratom = update->ntimestep;
  if (atom->nmax > nmax) {
    memory->destroy(stress);
    nmax = atom->nmax;
    memory->create(stress, nmax, 6, "water/stress/atom:stress");
    array_atom = stress;
  }
  int nlocal = atom->nlocal;
  int *mask = atom->mask;
  // Both sources hold values from the last force evaluation (none before the first run).
  double **from_pair = pair->water_stress;
  double **from_walls = walls ? walls->water_stress : nullptr;
  for (int i = 0; i < nlocal; i++)
    for (int k = 0; k < 6; k++) {
      double s = 0.0;
      if (mask[i] & groupbit) {
        if (from_pair) s += from_pair[i][k];
        if (from_walls) s += from_walls[i][k];
      }
      stress[i][k] = s;
    }
}

double ComputeWaterStressAtom::memory_usage()
{
  return 6.0 * nmax * sizeof(double);
}
