#include "water_property.h"

#include "atom.h"
#include "error.h"
#include "lammps.h"

#include <cmath>
#include <mpi.h>

using namespace LAMMPS_NS;

void WaterProperty::find(LAMMPS *lmp, const char *style)
{
  int flag, cols;
  int ikw = lmp->atom->find_custom("kw", flag, cols);
  if (ikw < 0 || flag != 1 || cols != 0)
    lmp->error->all(FLERR, "{} needs per-atom water stiffness: fix property/atom d_kw d2_x0 3 ghost yes",
                    style);
  int ix0 = lmp->atom->find_custom("x0", flag, cols);
  if (ix0 < 0 || flag != 1 || cols != 3)
    lmp->error->all(FLERR, "{} needs per-atom reference positions: fix property/atom d_kw d2_x0 3 ghost yes",
                    style);
  index_kw = ikw;
  index_x0 = ix0;
  refresh(lmp);
}

void WaterProperty::refresh(LAMMPS *lmp)
{
  kw = lmp->atom->dvector[index_kw];
  x0 = lmp->atom->darray[index_x0];
}

void WaterProperty::check(LAMMPS *lmp, const char *style, int activated)
{
  int bad[2] = {0, 0}, all[2];
  for (int i = 0; i < lmp->atom->nlocal; i++) {
    if (!std::isfinite(kw[i]) || kw[i] < 0.0) bad[0] = 1;
    if (!activated && kw[i] != 0.0) bad[1] = 1;
  }
  MPI_Allreduce(bad, all, 2, MPI_INT, MPI_MAX, lmp->world);
  if (all[0]) lmp->error->all(FLERR, "{}: water stiffness d_kw must be finite and >= 0", style);
  if (all[1])
    lmp->error->all(FLERR, "{}: water stiffness d_kw is set but the water was never activated "
                    "(run the activate_water command first)", style);
}
