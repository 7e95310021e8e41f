#include "fix_water_undrained.h"

#include "atom.h"
#include "comm.h"
#include "error.h"
#include "fix_oedometer.h"
#include "modify.h"

#include <cmath>
#include <cstring>
#include <mpi.h>

using namespace LAMMPS_NS;
using namespace FixConst;

FixWaterUndrained::FixWaterUndrained(LAMMPS *lmp, int narg, char **arg) :
    Fix(lmp, narg, arg), id_walls(nullptr), walls(nullptr), compressibility(0.0), sealed(0), p_seal(0.0),
    v_seal(0.0), v_pore(0.0), pressure(0.0), volume(0.0)
{
  int iarg = 3;
  while (iarg < narg) {
    if (iarg + 1 >= narg) error->all(FLERR, "fix water/undrained: keyword {} needs a value", arg[iarg]);
    if (strcmp(arg[iarg], "walls") == 0) {
      delete[] id_walls;
      id_walls = utils::strdup(arg[iarg + 1]);
    } else if (strcmp(arg[iarg], "compressibility") == 0) {
      compressibility = utils::numeric(FLERR, arg[iarg + 1], false, lmp);
    } else {
      error->all(FLERR, "fix water/undrained: unknown keyword {}", arg[iarg]);
    }
    iarg += 2;
  }
  if (!id_walls) error->all(FLERR, "fix water/undrained: walls WALLS_ID (the fix oedometer) must be given");
  if (!(compressibility > 0.0)) error->all(FLERR, "fix water/undrained: compressibility must be given and > 0");
  vector_flag = 1;
  size_vector = UndrainedVector::SIZE;
  global_freq = 1;
  extvector = 0;
  restart_global = 1;
}

FixWaterUndrained::~FixWaterUndrained()
{
  delete[] id_walls;
}

int FixWaterUndrained::setmask()
{
  return POST_FORCE;
}

void FixWaterUndrained::init()
{
  if (!atom->radius_flag) error->all(FLERR, "fix water/undrained needs atom_style sphere");
  walls = FixOedometer::loaded_by(lmp, this, id_walls);
}

double FixWaterUndrained::box_volume() const
{
  const double *w = walls->wall_positions();
  return (w[1] - w[0]) * (w[3] - w[2]) * (w[5] - w[4]);
}

double FixWaterUndrained::grain_volume() const
{
  double local = 0.0, total = 0.0;
  for (int i = 0; i < atom->nlocal; i++) local += 4.0 / 3.0 * M_PI * pow(atom->radius[i], 3.0);
  MPI_Allreduce(&local, &total, 1, MPI_DOUBLE, MPI_SUM, world);
  return total;
}

void FixWaterUndrained::setup(int vflag)
{
  post_force(vflag);
}

// The cell's pressure at the walls' coming positions, its face loads and stiffness to the walls.
void FixWaterUndrained::post_force(int /*vflag*/)
{
  volume = box_volume();
  pressure = sealed ? p_seal - (volume - v_seal) / (v_pore * compressibility) : 0.0;
  const double *w = walls->wall_positions();
  double load[FixOedometer::NWALL];
  for (int f = 0; f < FixOedometer::NWALL; f++) {
    int a = f / 2, b = (a + 1) % 3, c = (a + 2) % 3;
    load[f] = pressure * (w[2 * b + 1] - w[2 * b]) * (w[2 * c + 1] - w[2 * c]);
  }
  walls->set_face_loads(load);
  walls->set_pressure_stiffness(sealed ? 1.0 / (v_pore * compressibility) : 0.0);
}

int FixWaterUndrained::modify_param(int /*narg*/, char **arg)
{
  if (strcmp(arg[0], "seal") == 0) {
    if (!walls) walls = dynamic_cast<FixOedometer *>(modify->get_fix_by_id(id_walls));
    if (!walls) error->all(FLERR, "fix_modify {} seal: walls {} is not a fix oedometer", id, id_walls);
    p_seal = pressure;
    v_seal = box_volume();
    v_pore = v_seal - grain_volume();
    if (!(v_pore > 0.0)) error->all(FLERR, "fix_modify {} seal: the grains fill the box (no pore volume)", id);
    sealed = 1;
    return 1;
  }
  if (strcmp(arg[0], "drain") == 0) {
    sealed = 0;
    pressure = 0.0;
    return 1;
  }
  return 0;
}

double FixWaterUndrained::compute_vector(int n)
{
  using namespace UndrainedVector;
  switch (n + 1) {
    case PRESSURE: return pressure;
    case VOLUME: return volume;
    case SEAL_VOLUME: return v_seal;
    case PORE_VOLUME: return v_pore;
    default: return sealed;
  }
}

void FixWaterUndrained::write_restart(FILE *fp)
{
  double state[5] = {static_cast<double>(sealed), p_seal, v_seal, v_pore, pressure};
  if (comm->me == 0) {
    int size = sizeof(state);
    fwrite(&size, sizeof(int), 1, fp);
    fwrite(state, sizeof(state), 1, fp);
  }
}

void FixWaterUndrained::restart(char *buf)
{
  auto state = reinterpret_cast<double *>(buf);
  sealed = static_cast<int>(state[0]);
  p_seal = state[1];
  v_seal = state[2];
  v_pore = state[3];
  pressure = state[4];
}
