#include "water_pair.h"

#include "error.h"
#include "force.h"
#include "lammps.h"
#include "pair.h"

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
