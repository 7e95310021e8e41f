#include "fix_water_pressure.h"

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

static inline double grain_volume(double r) { return 4.0 / 3.0 * M_PI * r * r * r; }

FixWaterPressure::FixWaterPressure(LAMMPS *lmp, int narg, char **arg) :
    Fix(lmp, narg, arg), id_walls(nullptr), walls(nullptr), nlayer(0), banded(0)
{
  int iarg = 3;
  while (iarg < narg) {
    if (iarg + 1 >= narg) error->all(FLERR, "fix water/pressure: keyword {} needs a value", arg[iarg]);
    if (strcmp(arg[iarg], "walls") == 0) {
      delete[] id_walls;
      id_walls = utils::strdup(arg[iarg + 1]);
    } else if (strcmp(arg[iarg], "layers") == 0) {
      nlayer = utils::inumeric(FLERR, arg[iarg + 1], false, lmp);
    } else {
      error->all(FLERR, "fix water/pressure: unknown keyword {}", arg[iarg]);
    }
    iarg += 2;
  }
  if (!id_walls) error->all(FLERR, "fix water/pressure: walls WALLS_ID (the fix oedometer) must be given");
  if (nlayer < 1) error->all(FLERR, "fix water/pressure: layers N must be given and >= 1");

  pressure.assign(nlayer, 0.0);
  plane.assign(nlayer - 1, 0.0);
  band_volume.assign(nlayer - 1, 0.0);
  band_count.assign(nlayer - 1, 0.0);
  local_sum.assign(nlayer - 1, 0.0);
  band_shift.assign(nlayer - 1, 0.0);
  boundary.assign(nlayer + 1, 0.0);

  vector_flag = 1;
  size_vector = 3 * nlayer;
  global_freq = 1;
  extvector = 0;
  restart_global = 1;
}

FixWaterPressure::~FixWaterPressure()
{
  delete[] id_walls;
}

int FixWaterPressure::setmask()
{
  return POST_FORCE | POST_RUN;
}

void FixWaterPressure::init()
{
  if (!atom->radius_flag) error->all(FLERR, "fix water/pressure needs atom_style sphere");
  water.find(lmp, "fix water/pressure");
  walls = FixOedometer::loaded_by(lmp, this, id_walls);
  for (auto fix : modify->get_fix_by_style("^water/pressure$")) {
    auto other = dynamic_cast<FixWaterPressure *>(fix);
    if (other && other != this && strcmp(other->id_walls, id_walls) == 0)
      error->all(FLERR, "fix water/pressure {}: fix {} loads walls {} already", id, other->id, id_walls);
  }
  refuse_before_activation(pressure, walls->is_activated());
}

// A pressure needs the activation state (bands, walls' reference positions), as d_kw does.
void FixWaterPressure::refuse_before_activation(const std::vector<double> &p, int activated) const
{
  if (activated) return;
  for (double value : p)
    if (value != 0.0)
      error->all(FLERR, "fix water/pressure {}: a layer pressure is set but the water was never "
                 "activated (run the activate_water command first)", id);
}

bool FixWaterPressure::in_band(int i, int k) const
{
  return fabs(water.x0[i][2] - plane[k]) <= atom->radius[i];
}

// The bands from x0 and the activation walls (docs/method.md s.7): the same at every setup.
void FixWaterPressure::set_bands()
{
  banded = walls->is_activated();
  int ninterface = nlayer - 1;
  if (!banded || ninterface == 0) return;

  const double *w0 = walls->activation_positions();
  double thickness = (w0[5] - w0[4]) / nlayer;
  for (int k = 0; k < ninterface; k++) plane[k] = w0[5] - (k + 1) * thickness;

  std::vector<double> local(2 * ninterface, 0.0), total(2 * ninterface, 0.0);
  for (int i = 0; i < atom->nlocal; i++) {
    if (!(atom->mask[i] & groupbit)) continue;
    for (int k = 0; k < ninterface; k++)
      if (in_band(i, k)) {
        local[k] += grain_volume(atom->radius[i]);
        local[ninterface + k] += 1.0;
      }
  }
  MPI_Allreduce(local.data(), total.data(), 2 * ninterface, MPI_DOUBLE, MPI_SUM, world);
  for (int k = 0; k < ninterface; k++) {
    band_volume[k] = total[k];
    band_count[k] = total[ninterface + k];
    if (band_count[k] == 0.0)
      error->all(FLERR, "fix water/pressure {}: no grain lies within one radius of interface {} "
                 "(z = {} at activation), which then cannot carry its pressure jump: use fewer layers",
                 id, k + 1, plane[k]);
  }
}

void FixWaterPressure::setup(int vflag)
{
  water.find(lmp, "fix water/pressure");    // x0 moves when the per-atom arrays grow
  set_bands();
  post_force(vflag);
  if (!acts()) measure_interfaces(false);
}

// A zero field pushes no grain and loads no wall: the interfaces then need measuring only at the
// end of a run (post_run), which spares each step a pass over the grains (the paper's springs,
// whose field stays zero, and every dry phase). A uniform nonzero field keeps the pass: its
// lateral loads, summed layer by layer, would round differently without it.
bool FixWaterPressure::acts() const
{
  for (double p : pressure)
    if (p != 0.0) return true;
  return false;
}

void FixWaterPressure::post_force(int /*vflag*/)
{
  const double *w = walls->wall_positions();
  boundary[0] = w[5];
  boundary[nlayer] = w[4];
  if (!banded) {    // before activation: no bands and (init) no pressure
    for (int k = 1; k < nlayer; k++) boundary[k] = w[5] - k * (w[5] - w[4]) / nlayer;
  } else if (acts()) {
    measure_interfaces(true);
  }
  push_face_loads();
}

void FixWaterPressure::post_run()
{
  if (banded && !acts()) measure_interfaces(false);
}

// Each interface's position, its activation plane plus its band's volume-weighted mean z - z0,
// and (push) each band grain's share of its jump's force A (p_{I+1} - p_I) in +z. The end
// boundaries are the walls' as post_force last saw them, before the walls' own move.
void FixWaterPressure::measure_interfaces(bool push)
{
  const double *w = walls->wall_positions();
  int ninterface = nlayer - 1;
  if (!banded || ninterface == 0) return;
  water.find(lmp, "fix water/pressure");    // as in setup
  double **x = atom->x, **f = atom->f;
  double area = (w[1] - w[0]) * (w[3] - w[2]);
  for (int k = 0; k < ninterface; k++) local_sum[k] = 0.0;
  for (int i = 0; i < atom->nlocal; i++) {
    if (!(atom->mask[i] & groupbit)) continue;
    double v = grain_volume(atom->radius[i]);
    for (int k = 0; k < ninterface; k++) {
      if (!in_band(i, k)) continue;
      local_sum[k] += v * (x[i][2] - water.x0[i][2]);
      if (push) f[i][2] += area * (pressure[k + 1] - pressure[k]) * v / band_volume[k];
    }
  }
  MPI_Allreduce(local_sum.data(), band_shift.data(), ninterface, MPI_DOUBLE, MPI_SUM, world);
  for (int k = 0; k < ninterface; k++) boundary[k + 1] = plane[k] + band_shift[k] / band_volume[k];
}

// The walls' loads for their coming post_force, at the positions they will take their forces at.
void FixWaterPressure::push_face_loads()
{
  const double *w = walls->wall_positions();
  double loads[FixOedometer::NWALL];
  for (int k = 0; k < FixOedometer::NWALL; k++) loads[k] = wall_load(k, w);
  walls->set_face_loads(loads);
}

double FixWaterPressure::wall_load(int w, const double *walls_at) const
{
  double width_x = walls_at[1] - walls_at[0];
  double width_y = walls_at[3] - walls_at[2];
  if (w == 5) return pressure[0] * width_x * width_y;             // zhi: the top layer
  if (w == 4) return pressure[nlayer - 1] * width_x * width_y;    // zlo: the bottom layer
  double width = (w < 2) ? width_y : width_x;    // an x wall spans y, a y wall spans x
  double load = 0.0;
  for (int layer = 0; layer < nlayer; layer++) {
    double top = (layer == 0) ? walls_at[5] : boundary[layer];
    double bottom = (layer == nlayer - 1) ? walls_at[4] : boundary[layer + 1];
    load += pressure[layer] * width * (top - bottom);
  }
  return load;
}

int FixWaterPressure::modify_param(int narg, char **arg)
{
  if (strcmp(arg[0], "pressure") != 0) return 0;
  if (narg - 1 != nlayer)
    error->all(FLERR, "fix_modify {} pressure needs {} values (one per layer, top first), got {}", id, nlayer,
               narg - 1);
  std::vector<double> p(nlayer);
  for (int layer = 0; layer < nlayer; layer++) {
    p[layer] = utils::numeric(FLERR, arg[layer + 1], false, lmp);
    if (!std::isfinite(p[layer])) error->all(FLERR, "fix_modify {} pressure: values must be finite", id);
  }
  // the walls may not be defined yet (this fix comes first): init checks again
  auto oedometer = dynamic_cast<FixOedometer *>(modify->get_fix_by_id(id_walls));
  if (oedometer) refuse_before_activation(p, oedometer->is_activated());
  pressure = p;
  return narg;
}

double FixWaterPressure::compute_vector(int n)
{
  if (n <= nlayer) return boundary[n];
  if (n < 2 * nlayer) return band_count[n - nlayer - 1];
  return pressure[n - 2 * nlayer];
}

void FixWaterPressure::write_restart(FILE *fp)
{
  std::vector<double> state(nlayer + 1);
  state[0] = nlayer;
  for (int layer = 0; layer < nlayer; layer++) state[layer + 1] = pressure[layer];
  if (comm->me == 0) {
    int size = static_cast<int>(state.size() * sizeof(double));
    fwrite(&size, sizeof(int), 1, fp);
    fwrite(state.data(), sizeof(double), state.size(), fp);
  }
}

void FixWaterPressure::restart(char *buf)
{
  auto state = reinterpret_cast<double *>(buf);
  int n = static_cast<int>(state[0]);
  bool field = false;
  for (int layer = 0; layer < n; layer++) field = field || state[layer + 1] != 0.0;
  // a restart without a field (a dry packing, the seated state) may be layered anew
  if (!field) return;
  if (n != nlayer)
    error->all(FLERR, "fix water/pressure {}: the restart file holds a field of {} layers, this fix has {}", id, n,
               nlayer);
  for (int layer = 0; layer < nlayer; layer++) pressure[layer] = state[layer + 1];
}
