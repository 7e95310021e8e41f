#include "pair_gran_hooke_history_water.h"

#include "atom.h"
#include "comm.h"
#include "error.h"
#include "fix.h"
#include "fix_contact_history.h"
#include "force.h"
#include "memory.h"
#include "modify.h"
#include "neigh_list.h"
#include "neighbor.h"
#include "update.h"

#include <cmath>
#include <cstring>
#include <mpi.h>

using namespace LAMMPS_NS;

static const char *const STYLE = "pair_style gran/hooke/history/water";

PairGranHookeHistoryWater::PairGranHookeHistoryWater(LAMMPS *lmp) :
    Pair(lmp), activated(0), dt(0.0), freeze_group_bit(0), history(nullptr)
{
  single_enable = 0;
  restartinfo = 0;    // the deck defines the style again after read_restart
  no_virial_fdotr_compute = 1;
  centroidstressflag = CENTROID_NOTAVAIL;
  finitecutflag = 1;
}

PairGranHookeHistoryWater::~PairGranHookeHistoryWater()
{
  if (history && modify->get_fix_by_id(FixContactHistory::ID)) modify->delete_fix(FixContactHistory::ID);
  WaterPair::destroy_type_arrays(this, lmp);
}

// Kn Kt gamma_n gamma_t xmu dampflag [limit_damping] [active], as gran/hooke/history
void PairGranHookeHistoryWater::settings(int narg, char **arg)
{
  if (narg < 6) error->all(FLERR, "{} needs Kn Kt gamma_n gamma_t xmu dampflag", STYLE);
  solid.kn = utils::numeric(FLERR, arg[0], false, lmp);
  solid.kt = strcmp(arg[1], "NULL") == 0 ? solid.kn * 2.0 / 7.0 : utils::numeric(FLERR, arg[1], false, lmp);
  solid.gamman = utils::numeric(FLERR, arg[2], false, lmp);
  solid.gammat = strcmp(arg[3], "NULL") == 0 ? 0.5 * solid.gamman : utils::numeric(FLERR, arg[3], false, lmp);
  solid.xmu = utils::numeric(FLERR, arg[4], false, lmp);
  int dampflag = utils::inumeric(FLERR, arg[5], false, lmp);
  if (dampflag == 0) solid.gammat = 0.0;

  solid.limit_damping = 0;
  activated = 0;
  for (int iarg = 6; iarg < narg; iarg++) {
    if (strcmp(arg[iarg], "limit_damping") == 0)
      solid.limit_damping = 1;
    else if (strcmp(arg[iarg], "active") == 0)
      activated = 1;
    else
      error->all(FLERR, "{}: unknown keyword {} (limit_damping or active)", STYLE, arg[iarg]);
  }
  if (solid.kn < 0.0 || solid.kt < 0.0 || solid.gamman < 0.0 || solid.gammat < 0.0 || solid.xmu < 0.0 ||
      solid.xmu > 10000.0 || dampflag < 0 || dampflag > 1)
    error->all(FLERR, "{}: a stiffness, damping or friction out of range", STYLE);
}

void PairGranHookeHistoryWater::coeff(int narg, char **arg)
{
  WaterPair::set_type_pairs(this, lmp, narg, arg, STYLE);
}

void PairGranHookeHistoryWater::init_style()
{
  if (!atom->radius_flag || !atom->rmass_flag) error->all(FLERR, "{} needs atom_style sphere", STYLE);
  if (comm->ghost_velocity == 0) error->all(FLERR, "{} needs ghost velocities: comm_modify vel yes", STYLE);
  for (auto fix : modify->get_fix_list())
    if (fix->rigid_flag) error->all(FLERR, "{} does not support rigid bodies (fix {})", STYLE, fix->style);
  water.find(lmp, STYLE);
  water.check(lmp, STYLE, activated);
  neighbor->add_request(this, NeighConst::REQ_SIZE);
  dt = update->dt;

  // the history fix, on the first init: before the first run, so it still finds the
  // history of a restart file (as read, or handed over by adopt_contact_history)
  if (!history) {
    if (modify->get_fix_by_id(FixContactHistory::ID))
      error->all(FLERR, "{}: fix ID {} is taken (one such pair style at a time)", STYLE, FixContactHistory::ID);
    history = dynamic_cast<FixContactHistory *>(
        modify->add_fix(std::string(FixContactHistory::ID) + " all CONTACT_HISTORY"));
    history->attach(this);
  }

  auto freeze = modify->get_fix_by_style("^freeze");
  freeze_group_bit = freeze.empty() ? 0 : freeze.front()->groupbit;

  // cutoff of a type pair: the sum of the largest radii of the two types
  int ntypes = atom->ntypes;
  std::vector<double> onerad(ntypes + 1, 0.0);
  maxrad.assign(ntypes + 1, 0.0);
  for (int i = 0; i < atom->nlocal; i++) onerad[atom->type[i]] = MAX(onerad[atom->type[i]], atom->radius[i]);
  MPI_Allreduce(onerad.data(), maxrad.data(), ntypes + 1, MPI_DOUBLE, MPI_MAX, world);
}

double PairGranHookeHistoryWater::init_one(int i, int j)
{
  if (setflag[i][j] == 0) error->all(FLERR, "pair_coeff * * is missing for {}", STYLE);
  return maxrad[i] + maxrad[j];
}

void PairGranHookeHistoryWater::compute(int eflag, int vflag)
{
  ev_init(eflag, vflag);
  const int update_shear = update->setupflag ? 0 : 1;

  double **x = atom->x, **v = atom->v, **f = atom->f;
  double **omega = atom->omega, **torque = atom->torque;
  const double *radius = atom->radius, *rmass = atom->rmass;
  const int *mask = atom->mask;
  const int nlocal = atom->nlocal, newton_pair = force->newton_pair;
  water.refresh(lmp);    // per-atom arrays move when atoms grow
  const double *kw = water.kw;
  double **x0 = water.x0;
  double *const *firstshear = history->firstshear();
  const bool damped = solid.damped();

  for (int ii = 0; ii < list->inum; ii++) {
    const int i = list->ilist[ii];
    const double xi[3] = {x[i][0], x[i][1], x[i][2]};
    const double vi[3] = {v[i][0], v[i][1], v[i][2]};
    const double omegai[3] = {omega[i][0], omega[i][1], omega[i][2]};
    const double radi = radius[i], mi = rmass[i], kwi = kw[i];
    const double *x0i = x0[i];
    const bool frozeni = mask[i] & freeze_group_bit;
    const int *jlist = list->firstneigh[i];
    const int jnum = list->numneigh[i];
    double *shear_i = firstshear[i];
    double fi[3] = {0.0, 0.0, 0.0}, ti[3] = {0.0, 0.0, 0.0};    // on i, summed over its neighbours

    for (int jj = 0; jj < jnum; jj++) {
      const int j = jlist[jj] & NEIGHMASK;
      double *shear = &shear_i[3 * jj];
      const double del[3] = {xi[0] - x[j][0], xi[1] - x[j][1], xi[2] - x[j][2]};
      const double rsq = del[0] * del[0] + del[1] * del[1] + del[2] * del[2];
      const double radj = radius[j];
      const double radsum = radi + radj;
      if (rsq >= radsum * radsum) {    // apart: the contact's history ends
        shear[0] = shear[1] = shear[2] = 0.0;
        continue;
      }

      const double r = sqrt(rsq);
      const double rinv = 1.0 / r;
      const double vr[3] = {vi[0] - v[j][0], vi[1] - v[j][1], vi[2] - v[j][2]};
      const double wr[3] = {(radi * omegai[0] + radj * omega[j][0]) * rinv,
                            (radi * omegai[1] + radj * omega[j][1]) * rinv,
                            (radi * omegai[2] + radj * omega[j][2]) * rinv};
      double meff = 0.0;    // only the damping terms use it (a division a pair saved)
      if (damped) {
        const double mj = rmass[j];
        meff = mi * mj / (mi + mj);
        if (frozeni) meff = mj;
        if (mask[j] & freeze_group_bit) meff = mi;
      }

      double fs[3];
      const double ccel = solid.contact(del, rsq, r, radsum, vr, wr, meff, dt, update_shear, shear, fs);
      const double kwj = kw[j];
      const bool wet = kwi > 0.0 && kwj > 0.0;
      const double fwater = wet ? water_force(r, radsum - r, radsum, x0i, x0[j], kwi, kwj) : 0.0;

      const double fnormal = ccel + fwater * rinv;    // both along del, over r
      const double fpair[3] = {del[0] * fnormal + fs[0], del[1] * fnormal + fs[1], del[2] * fnormal + fs[2]};
      const double tor[3] = {rinv * (del[1] * fs[2] - del[2] * fs[1]), rinv * (del[2] * fs[0] - del[0] * fs[2]),
                             rinv * (del[0] * fs[1] - del[1] * fs[0])};
      for (int k = 0; k < 3; k++) {
        fi[k] += fpair[k];
        ti[k] -= radi * tor[k];
      }
      if (newton_pair || j < nlocal)
        for (int k = 0; k < 3; k++) {
          f[j][k] -= fpair[k];
          torque[j][k] -= radj * tor[k];
        }
      if (evflag) {
        // the water spring's energy, K c^2 / 2 = F^2 / 2K (the solid's is not tallied, as in GRANULAR)
        double evdwl = eflag && wet ? 0.5 * fwater * fwater / water_series(kwi, kwj) : 0.0;
        ev_tally_xyz(i, j, nlocal, newton_pair, evdwl, 0.0, fpair[0], fpair[1], fpair[2], del[0], del[1], del[2]);
      }
    }
    for (int k = 0; k < 3; k++) {
      f[i][k] += fi[k];
      torque[i][k] += ti[k];
    }
  }
}
