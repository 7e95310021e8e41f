#include "pair_water.h"

#include "atom.h"
#include "comm.h"
#include "error.h"
#include "force.h"
#include "memory.h"
#include "neigh_list.h"
#include "neighbor.h"

#include <cmath>
#include <cstring>
#include <mpi.h>

using namespace LAMMPS_NS;

PairWater::PairWater(LAMMPS *lmp) : Pair(lmp), activated(0), cut_global(0.0)
{
  single_enable = 0;
  finitecutflag = 1;
  restartinfo = 0;
}

PairWater::~PairWater()
{
  WaterPair::destroy_type_arrays(this, lmp);
}
void PairWater::settings(int narg, char **arg)
{
  if (narg == 1 && strcmp(arg[0], "active") == 0)
    activated = 1;
  else if (narg != 0)
    error->all(FLERR, "pair_style water takes no argument but the optional keyword 'active'");
}

void PairWater::coeff(int narg, char **arg)
{
  WaterPair::set_type_pairs(this, lmp, narg, arg, "water");
}

void PairWater::init_style()
{
  if (!atom->radius_flag) error->all(FLERR, "pair_style water needs atom_style sphere");
  water.find(lmp, "pair_style water");
  water.check(lmp, "pair_style water", activated);
  neighbor->add_request(this, NeighConst::REQ_SIZE);

  double maxrad = 0.0, maxrad_all;
  for (int i = 0; i < atom->nlocal; i++) maxrad = MAX(maxrad, atom->radius[i]);
  MPI_Allreduce(&maxrad, &maxrad_all, 1, MPI_DOUBLE, MPI_MAX, world);
  cut_global = 2.0 * maxrad_all;
}

double PairWater::init_one(int i, int j)
{
  if (setflag[i][j] == 0) error->all(FLERR, "pair_coeff * * water is missing");
  return cut_global;
}

void PairWater::compute(int eflag, int vflag)
{
  ev_init(eflag, vflag);

  double **x = atom->x;
  double **f = atom->f;
  int nlocal = atom->nlocal;
  int newton_pair = force->newton_pair;
  water.refresh(lmp);    // per-atom arrays move when atoms grow

  for_each_water_contact(list, x, atom->radius, water, [&](int i, int j, const double *del, double r,
                                                           double /*delta*/, double fwater) {
    double fpair = fwater / r;
    for (int k = 0; k < 3; k++) f[i][k] += del[k] * fpair;
    if (newton_pair || j < nlocal)
      for (int k = 0; k < 3; k++) f[j][k] -= del[k] * fpair;
    if (evflag) {
      double evdwl = eflag ? 0.5 * fwater * fwater / water_series(water.kw[i], water.kw[j]) : 0.0;    // K c^2/2
      ev_tally(i, j, nlocal, newton_pair, evdwl, 0.0, fpair, del[0], del[1], del[2]);
    }
  });
  if (vflag_fdotr) virial_fdotr_compute();
}
