#include "water_pair.h"

#include "atom.h"
#include "error.h"
#include "force.h"
#include "lammps.h"
#include "memory.h"
#include "pair.h"
#include "utils.h"

using namespace LAMMPS_NS;

WaterPair *WaterPair::lookup(LAMMPS *lmp)
{
  for (const char *style : {"water", "gran/hooke/history/water"}) {
    auto pair = dynamic_cast<WaterPair *>(lmp->force->pair_match(style, 1));
    if (pair) return pair;
  }
  return nullptr;
}

WaterPair *WaterPair::find(LAMMPS *lmp, const char *caller)
{
  WaterPair *pair = lookup(lmp);
  if (!pair)
    lmp->error->all(FLERR, "{} needs pair_style gran/hooke/history/water, or water (in hybrid/overlay)", caller);
  return pair;
}

void WaterPair::allocate_type_arrays(Pair *pair, LAMMPS *lmp)
{
  pair->allocated = 1;
  int n = lmp->atom->ntypes + 1;
  lmp->memory->create(pair->setflag, n, n, "pair:setflag");
  lmp->memory->create(pair->cutsq, n, n, "pair:cutsq");
  for (int i = 0; i < n; i++)
    for (int j = 0; j < n; j++) pair->setflag[i][j] = 0;
}

void WaterPair::destroy_type_arrays(Pair *pair, LAMMPS *lmp)
{
  if (!pair->allocated) return;
  lmp->memory->destroy(pair->setflag);
  lmp->memory->destroy(pair->cutsq);
}

void WaterPair::set_type_pairs(Pair *pair, LAMMPS *lmp, int narg, char **arg, const char *style)
{
  if (narg != 2) lmp->error->all(FLERR, "pair_coeff for {} takes only the two type ranges", style);
  if (!pair->allocated) allocate_type_arrays(pair, lmp);
  int ilo, ihi, jlo, jhi;
  utils::bounds(FLERR, arg[0], 1, lmp->atom->ntypes, ilo, ihi, lmp->error);
  utils::bounds(FLERR, arg[1], 1, lmp->atom->ntypes, jlo, jhi, lmp->error);
  for (int i = ilo; i <= ihi; i++)
    for (int j = MAX(jlo, i); j <= jhi; j++) pair->setflag[i][j] = 1;
}
