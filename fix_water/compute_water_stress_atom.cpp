#include "compute_water_stress_atom.h"

#include "atom.h"
#include "comm.h"
#include "error.h"
#include "fix_oedometer.h"
#include "force.h"
#include "memory.h"
#include "modify.h"
#include "neigh_list.h"
#include "neighbor.h"
#include "update.h"
#include "water_pair.h"

#include <cstring>

using namespace LAMMPS_NS;

ComputeWaterStressAtom::ComputeWaterStressAtom(LAMMPS *lmp, int narg, char **arg) :
    Compute(lmp, narg, arg), nmax(0), stress(nullptr), pair(nullptr), walls(nullptr)
{
  if (narg != 3) error->all(FLERR, "compute water/stress/atom takes no arguments");
  peratom_flag = 1;
  size_peratom_cols = 6;
  comm_reverse = 6;
}

ComputeWaterStressAtom::~ComputeWaterStressAtom()
{
  memory->destroy(stress);
}

void ComputeWaterStressAtom::init()
{
  pair = WaterPair::find(lmp, "compute water/stress/atom");
  if (!atom->radius_flag) error->all(FLERR, "compute water/stress/atom needs atom_style sphere");
  water.find(lmp, "compute water/stress/atom");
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
  int newton_pair = force->newton_pair;
  int nall = nlocal + (newton_pair ? atom->nghost : 0);
  if (nall > 0) memset(&stress[0][0], 0, sizeof(double) * 6 * nall);

  // the pair's list holds every overlapping pair once a run has set up
  const NeighList *list = pair->water_list();
  if (!list || !list->ilist) error->all(FLERR, "compute water/stress/atom: invoked before the first run");
  water.refresh(lmp);
  double *radius = atom->radius;
  for_each_water_contact(list, atom->x, radius, water, [&](int i, int j, const double *del, double r,
                                                           double delta, double fwater) {
    double n[3] = {del[0] / r, del[1] / r, del[2] / r};
    double nn[6] = {n[0] * n[0], n[1] * n[1], n[2] * n[2], n[0] * n[1], n[0] * n[2], n[1] * n[2]};
    double si = (radius[i] - 0.5 * delta) * fwater;    // Eq 36: branch to mid-overlap x F_w
    double sj = (radius[j] - 0.5 * delta) * fwater;
    for (int k = 0; k < 6; k++) stress[i][k] += si * nn[k];
    if (newton_pair || j < nlocal)
      for (int k = 0; k < 6; k++) stress[j][k] += sj * nn[k];
  });
  if (newton_pair) comm->reverse_comm(this);

  // wall contacts, at the wall positions of the last force evaluation
  int *mask = atom->mask;
  for (int i = 0; i < nlocal; i++) {
    if (!(mask[i] & groupbit))
      for (int k = 0; k < 6; k++) stress[i][k] = 0.0;
    else if (walls)
      walls->add_water_stress(i, stress[i]);
  }
}

int ComputeWaterStressAtom::pack_reverse_comm(int n, int first, double *buf)
{
  int m = 0;
  for (int i = first; i < first + n; i++)
    for (int k = 0; k < 6; k++) buf[m++] = stress[i][k];
  return m;
}

void ComputeWaterStressAtom::unpack_reverse_comm(int n, int *list, double *buf)
{
  int m = 0;
  for (int i = 0; i < n; i++)
    for (int k = 0; k < 6; k++) stress[list[i]][k] += buf[m++];
}

double ComputeWaterStressAtom::memory_usage()
{
  return 6.0 * nmax * sizeof(double);
}
