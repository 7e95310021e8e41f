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

PairWater::PairWater(LAMMPS *lmp) :
    Pair(lmp), water_stress(nullptr), activated(0), nmax(0), cut_global(0.0)
{
  single_enable = 0;
  finitecutflag = 1;
  restartinfo = 0;
  comm_reverse = 6;
}

PairWater::~PairWater()
{
  memory->destroy(water_stress);
  if (allocated) {
    memory->destroy(setflag);
    memory->destroy(cutsq);
  }
}

void PairWater::allocate()
{
  allocated = 1;
  int n = atom->ntypes + 1;
  memory->create(setflag, n, n, "pair:setflag");
  memory->create(cutsq, n, n, "pair:cutsq");
  for (int i = 0; i < n; i++)
    for (int j = 0; j < n; j++) setflag[i][j] = 0;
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
  if (narg != 2) error->all(FLERR, "pair_coeff for water takes only the two type ranges");
  if (!allocated) allocate();
  int ilo, ihi, jlo, jhi;
  utils::bounds(FLERR, arg[0], 1, atom->ntypes, ilo, ihi, error);
  utils::bounds(FLERR, arg[1], 1, atom->ntypes, jlo, jhi, error);
  for (int i = ilo; i <= ihi; i++)
    for (int j = MAX(jlo, i); j <= jhi; j++) setflag[i][j] = 1;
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

void PairWater::grow_stress()
{
  if (atom->nmax > nmax) {
    memory->destroy(water_stress);
    nmax = atom->nmax;
    memory->create(water_stress, nmax, 6, "pair:water_stress");
  }
}

void PairWater::compute(int eflag, int vflag)
{
  ev_init(eflag, vflag);
  grow_stress();

  double **x = atom->x;
  double **f = atom->f;
  double *radius = atom->radius;
  double *kw = water.kw;
  double **x0 = water.x0;
  int nlocal = atom->nlocal;
  int newton_pair = force->newton_pair;
  int nall = nlocal + (newton_pair ? atom->nghost : 0);
  memset(&water_stress[0][0], 0, sizeof(double) * 6 * nall);

  int inum = list->inum;
  int *ilist = list->ilist;
  int *numneigh = list->numneigh;
  int **firstneigh = list->firstneigh;

  for (int ii = 0; ii < inum; ii++) {
    int i = ilist[ii];
    int *jlist = firstneigh[i];
    for (int jj = 0; jj < numneigh[i]; jj++) {
      int j = jlist[jj] & NEIGHMASK;
      double kwc = water_series(kw[i], kw[j]);
      if (kwc == 0.0) continue;
      double del[3] = {x[i][0] - x[j][0], x[i][1] - x[j][1], x[i][2] - x[j][2]};
      double rsq = del[0] * del[0] + del[1] * del[1] + del[2] * del[2];
      double radsum = radius[i] + radius[j];
      if (rsq >= radsum * radsum) continue;

      double r = sqrt(rsq);
      double delta = radsum - r;
      double d0[3] = {x0[i][0] - x0[j][0], x0[i][1] - x0[j][1], x0[i][2] - x0[j][2]};
      double r0 = sqrt(d0[0] * d0[0] + d0[1] * d0[1] + d0[2] * d0[2]);
      double c = MIN(delta, r0 - r);    // compression since activation (METHOD.md s.1)
      double fwater = kwc * c;          // Eqs 17-20, repulsive when positive
      double fpair = fwater / r;

      f[i][0] += del[0] * fpair;
      f[i][1] += del[1] * fpair;
      f[i][2] += del[2] * fpair;
      if (newton_pair || j < nlocal) {
        f[j][0] -= del[0] * fpair;
        f[j][1] -= del[1] * fpair;
        f[j][2] -= del[2] * fpair;
      }

      // Eq 36: branch from centre to the middle of the overlap, times F_w n n.
      double n[3] = {del[0] / r, del[1] / r, del[2] / r};
      double nn[6] = {n[0] * n[0], n[1] * n[1], n[2] * n[2], n[0] * n[1], n[0] * n[2], n[1] * n[2]};
      double si = (radius[i] - 0.5 * delta) * fwater;
      double sj = (radius[j] - 0.5 * delta) * fwater;
      for (int k = 0; k < 6; k++) water_stress[i][k] += si * nn[k];
      if (newton_pair || j < nlocal)
        for (int k = 0; k < 6; k++) water_stress[j][k] += sj * nn[k];

      if (evflag) {
        double evdwl = eflag ? 0.5 * kwc * c * c : 0.0;
        ev_tally(i, j, nlocal, newton_pair, evdwl, 0.0, fpair, del[0], del[1], del[2]);
      }
    }
  }

  if (newton_pair) comm->reverse_comm(this);
  if (vflag_fdotr) virial_fdotr_compute();
}

int PairWater::pack_reverse_comm(int n, int first, double *buf)
{
  int m = 0;
  for (int i = first; i < first + n; i++)
    for (int k = 0; k < 6; k++) buf[m++] = water_stress[i][k];
  return m;
}

void PairWater::unpack_reverse_comm(int n, int *list, double *buf)
{
  int m = 0;
  for (int i = 0; i < n; i++)
    for (int k = 0; k < 6; k++) water_stress[list[i]][k] += buf[m++];
}

double PairWater::memory_usage()
{
  return 6.0 * nmax * sizeof(double);
}
