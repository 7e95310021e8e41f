#include "compute_contact_local.h"

#include "atom.h"
#include "error.h"
#include "memory.h"
#include "neigh_list.h"
#include "update.h"
#include "water_pair.h"

#include <cmath>

using namespace LAMMPS_NS;

ComputeContactLocal::ComputeContactLocal(LAMMPS *lmp, int narg, char **arg) :
    Compute(lmp, narg, arg), nmax(0), contacts(nullptr), pair(nullptr)
{
  if (narg != 3) error->all(FLERR, "compute contact/local takes no arguments");
  local_flag = 1;
  size_local_cols = NCOLUMN;
}

ComputeContactLocal::~ComputeContactLocal()
{
  memory->destroy(contacts);
}

void ComputeContactLocal::init()
{
  pair = WaterPair::find(lmp, "compute contact/local");
  if (!atom->radius_flag) error->all(FLERR, "compute contact/local needs atom_style sphere");
  water.find(lmp, "compute contact/local");
}

int ComputeContactLocal::visit(bool store)
{
  const NeighList *list = pair->water_list();
  if (!list || !list->ilist) error->all(FLERR, "compute contact/local: invoked before the first run");
  water.refresh(lmp);
  double **x = atom->x;
  double *radius = atom->radius;
  int *mask = atom->mask;
  tagint *tag = atom->tag;
  double kn = pair->solid_normal_stiffness();
  int n = 0;
  for (int ii = 0; ii < list->inum; ii++) {
    int i = list->ilist[ii];
    const int *jlist = list->firstneigh[i];
    for (int jj = 0; jj < list->numneigh[i]; jj++) {
      int j = jlist[jj] & NEIGHMASK;
      if (!(mask[i] & groupbit) || !(mask[j] & groupbit)) continue;
      double del[3] = {x[i][0] - x[j][0], x[i][1] - x[j][1], x[i][2] - x[j][2]};
      double radsum = radius[i] + radius[j];
      double rsq = del[0] * del[0] + del[1] * del[1] + del[2] * del[2];
      if (rsq >= radsum * radsum) continue;
      if (store) {
        double r = sqrt(rsq), delta = radsum - r;
        double fwater = (water.kw[i] > 0.0 && water.kw[j] > 0.0)
            ? water_force(r, delta, radsum, water.x0[i], water.x0[j], water.kw[i], water.kw[j])
            : 0.0;
        contacts[n][0] = tag[i];
        contacts[n][1] = tag[j];
        contacts[n][2] = kn * delta;
        contacts[n][3] = fwater;
      }
      n++;
    }
  }
  return n;
}

void ComputeContactLocal::compute_local()
{
  invoked_local = update->ntimestep;
  int n = visit(false);
  if (n > nmax) {
    memory->destroy(contacts);
    nmax = n;
    memory->create(contacts, nmax, NCOLUMN, "contact/local:contacts");
  }
  array_local = contacts;
  size_local_rows = n;
  visit(true);
}

double ComputeContactLocal::memory_usage()
{
  return static_cast<double>(nmax) * NCOLUMN * sizeof(double);
}
