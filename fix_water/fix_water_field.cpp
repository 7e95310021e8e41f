#include "fix_water_field.h"

#include "atom.h"
#include "comm.h"
#include "error.h"
#include "field_vector.h"
#include "fix_oedometer.h"
#include "memory.h"
#include "modify.h"
#include "update.h"

#include <cmath>
#include <cstring>
#include <mpi.h>

using namespace LAMMPS_NS;
using namespace FixConst;

static const char *face_names[6] = {"xlo", "xhi", "ylo", "yhi", "zlo", "zhi"};
static constexpr double PI = 3.14159265358979323846;
// half the side of the cube of a sphere's volume, over its radius: (4 pi / 3)^(1/3) / 2
static const double CUBE_HALF = 0.5 * std::cbrt(4.0 * PI / 3.0);

FixWaterField::FixWaterField(LAMMPS *lmp, int narg, char **arg) :
    Fix(lmp, narg, arg), id_walls(nullptr), walls(nullptr), nnode(0), average(1), consistent(0), local_weights(1),
    grain_volume_sum(0.0), grains(0.0), ramp_steps(0), ramp_done(0), have_previous(false), nmax(0),
    grain_pressure(nullptr), skin(0.0), min_radius(0.0), frozen(nullptr), frozen_valid(false), renew(false)
{
  int cells[3] = {0, 0, 0}, degree = 1;
  for (int f = 0; f < 6; f++) inset[f] = face_load[f] = 0.0;
  for (int d = 0; d < 3; d++) centred[d] = 0;
  int iarg = 3;
  while (iarg < narg) {
    if (iarg + 1 >= narg) error->all(FLERR, "fix water/field: keyword {} needs a value", arg[iarg]);
    if (strcmp(arg[iarg], "walls") == 0) {
      delete[] id_walls;
      id_walls = utils::strdup(arg[iarg + 1]);
      iarg += 2;
    } else if (strcmp(arg[iarg], "cells") == 0) {
      if (iarg + 3 >= narg) error->all(FLERR, "fix water/field: cells needs NX NY NZ");
      for (int d = 0; d < 3; d++) cells[d] = utils::inumeric(FLERR, arg[iarg + 1 + d], false, lmp);
      iarg += 4;
    } else if (strcmp(arg[iarg], "degree") == 0) {
      degree = utils::inumeric(FLERR, arg[iarg + 1], false, lmp);
      iarg += 2;
    } else if (strcmp(arg[iarg], "average") == 0) {
      average = utils::logical(FLERR, arg[iarg + 1], false, lmp);
      iarg += 2;
    } else if (strcmp(arg[iarg], "weights") == 0) {
      if (strcmp(arg[iarg + 1], "local") == 0) local_weights = 1;
      else if (strcmp(arg[iarg + 1], "uniform") == 0) local_weights = 0;
      else error->all(FLERR, "fix water/field: weights must be local or uniform, not {}", arg[iarg + 1]);
      iarg += 2;
    } else if (strcmp(arg[iarg], "loads") == 0) {
      if (strcmp(arg[iarg + 1], "consistent") == 0) consistent = 1;
      else if (strcmp(arg[iarg + 1], "exact") == 0) consistent = 0;
      else error->all(FLERR, "fix water/field: loads must be consistent or exact, not {}", arg[iarg + 1]);
      iarg += 2;
    } else if (strcmp(arg[iarg], "centre") == 0) {
      int d = -1;
      for (int k = 0; k < 3; k++)
        if (arg[iarg + 1][0] == "xyz"[k] && arg[iarg + 1][1] == 0) d = k;
      if (d < 0) error->all(FLERR, "fix water/field: centre takes an axis x, y or z, not {}", arg[iarg + 1]);
      centred[d] = 1;
      iarg += 2;
    } else if (strcmp(arg[iarg], "skin") == 0) {
      skin = utils::numeric(FLERR, arg[iarg + 1], false, lmp);
      if (!(skin >= 0.0)) error->all(FLERR, "fix water/field: skin must be >= 0, not {}", arg[iarg + 1]);
      iarg += 2;
    } else if (strcmp(arg[iarg], "inset") == 0) {
      if (iarg + 2 >= narg) error->all(FLERR, "fix water/field: inset needs FACE R");
      int f = -1;
      for (int k = 0; k < 6; k++)
        if (strcmp(arg[iarg + 1], face_names[k]) == 0) f = k;
      if (f < 0) error->all(FLERR, "fix water/field: inset face {} is not one of xlo xhi ylo yhi zlo zhi", arg[iarg + 1]);
      inset[f] = utils::numeric(FLERR, arg[iarg + 2], false, lmp);
      if (!(inset[f] >= 0.0)) error->all(FLERR, "fix water/field: inset {} must be >= 0", arg[iarg + 1]);
      iarg += 3;
    } else {
      error->all(FLERR, "fix water/field: unknown keyword {}", arg[iarg]);
    }
  }
  if (!id_walls) error->all(FLERR, "fix water/field: walls WALLS_ID (the fix oedometer) must be given");
  if (cells[0] < 1 || cells[1] < 1 || cells[2] < 1)
    error->all(FLERR, "fix water/field: cells NX NY NZ must be given, each >= 1");
  if (degree != 1 && degree != 2) error->all(FLERR, "fix water/field: degree must be 1 (Q1) or 2 (quadratic)");
  for (int d = 0; d < 3; d++) {
    axis[d].degree = degree;
    axis[d].cells = cells[d];
  }
  faces.setup(axis);
  nnode = faces.nnode;
  for (int d = 0; d < 3; d++) nfun[d] = faces.nfun[d];
  pressure.assign(nnode, 0.0);
  target.assign(nnode, 0.0);
  ramp_start.assign(nnode, 0.0);
  share.assign(nnode, 0.0);
  for (int f = 0; f < 6; f++) box[f] = previous_walls[f] = frozen_box[f] = 0.0;
  local.assign(nnode + 5, 0.0);
  total.assign(nnode + 5, 0.0);

  vector_flag = 1;
  size_vector = FieldVector::SIZE + nnode;
  global_freq = 1;
  extvector = 0;
  restart_global = 1;
  peratom_flag = 1;
  size_peratom_cols = 0;
  peratom_freq = 1;
  maxexchange = FROZEN;
  grow_arrays(atom->nmax);
  atom->add_callback(Atom::GROW);
}

FixWaterField::~FixWaterField()
{
  atom->delete_callback(id, Atom::GROW);
  delete[] id_walls;
  memory->destroy(grain_pressure);
  memory->destroy(frozen);
}

int FixWaterField::setmask()
{
  return POST_FORCE | POST_RUN;
}

void FixWaterField::init()
{
  if (!atom->radius_flag) error->all(FLERR, "fix water/field needs atom_style sphere");
  walls = FixOedometer::loaded_by(lmp, this, id_walls);
  // one pore model loads the walls: a second one would overwrite this one's face loads
  for (auto fix : modify->get_fix_list())
    if (fix != this && (strcmp(fix->style, "water/field") == 0 || strcmp(fix->style, "water/pressure") == 0))
      error->all(FLERR, "fix water/field {}: fix {} ({}) is another pore-pressure model", id, fix->id, fix->style);
}

// the grid between the walls: each face moved inward by its inset, and along a centred axis by
// half of one of its n + 1 layers (the nodes at the layers' centres)
void FixWaterField::grid_box(double *out) const
{
  const double *w = walls->wall_positions();
  for (int d = 0; d < 3; d++) {
    double half = centred[d] ? 0.5 * (w[2 * d + 1] - w[2 * d]) / (axis[d].cells + 1) : 0.0;
    out[2 * d] = w[2 * d] + inset[2 * d] + half;
    out[2 * d + 1] = w[2 * d + 1] - inset[2 * d + 1] - half;
    if (!(out[2 * d + 1] > out[2 * d]))
      error->all(FLERR, "fix water/field {}: the insets leave no grid between walls {} and {}", id,
                 face_names[2 * d], face_names[2 * d + 1]);
  }
}

// Grain i's shape functions per axis on the current box: the first function, their count (0: an
// extent wider than FieldAxis::MAXFUN functions), the values and the slopes (1/m), averaged over
// the grain's cube with average yes
bool FixWaterField::grain_basis(int i, int *first, int *count, double (*val)[FieldAxis::MAXFUN],
                                double (*slope)[FieldAxis::MAXFUN]) const
{
  return grain_basis(atom->x[i], atom->radius[i], box, first, count, val, slope);
}

// the same for a grain of radius r at x on the grid box on_box
bool FixWaterField::grain_basis(const double *x, double r, const double *on_box, int *first, int *count,
                                double (*val)[FieldAxis::MAXFUN], double (*slope)[FieldAxis::MAXFUN]) const
{
  for (int d = 0; d < 3; d++) {
    double len = on_box[2 * d + 1] - on_box[2 * d], u = (x[d] - on_box[2 * d]) / len;
    if (average) {
      first[d] = axis[d].averaged(u, CUBE_HALF * r / len, val[d], slope[d], count[d]);
      if (count[d] < 0) return false;
    } else {
      first[d] = axis[d].centre(u, val[d], slope[d]);
      count[d] = axis[d].degree + 1;
    }
    for (int k = 0; k < count[d]; k++) slope[d][k] /= len;
  }
  return true;
}

// w_g: uniform, V_g V_walls / sum V_g; local, V_g sum_i <N_i>(x_g) c_i with c_i = int N_i dV /
// sum_h V_h <N_i>(x_h) (each node's mixture volume shared by its grains: a grain where the
// packing is sparse, beside a wall, stands for more of it), from the values at hand
double FixWaterField::weight(int i, const int *first, const int *count, double (*val)[FieldAxis::MAXFUN]) const
{
  double r = atom->radius[i], volume = 4.0 / 3.0 * PI * r * r * r;
  if (!local_weights) {    // the grains stand for the walls' box: the field extends to the walls
    const double *w = walls->wall_positions();
    return volume * (w[1] - w[0]) * (w[3] - w[2]) * (w[5] - w[4]) / grain_volume_sum;
  }
  double sum = 0.0;
  for (int a = 0; a < count[0]; a++)
    for (int b = 0; b < count[1]; b++) {
      const double *c = &share[node(first[0] + a, first[1] + b, first[2])];
      double vab = val[0][a] * val[1][b];
      for (int k = 0; k < count[2]; k++) sum += vab * val[2][k] * c[k];
    }
  return volume * sum;
}

// c_i of the local weights on this run's starting configuration (over all ranks)
void FixWaterField::share_volumes()
{
  std::vector<double> mine(nnode, 0.0), all(nnode, 0.0);
  int first[3], count[3];
  double val[3][FieldAxis::MAXFUN], slope[3][FieldAxis::MAXFUN];
  for (int i = 0; i < atom->nlocal; i++) {
    if (!(atom->mask[i] & groupbit) || !grain_basis(i, first, count, val, slope)) continue;
    double r = atom->radius[i], volume = 4.0 / 3.0 * PI * r * r * r;
    for (int a = 0; a < count[0]; a++)
      for (int b = 0; b < count[1]; b++)
        for (int c = 0; c < count[2]; c++)
          mine[node(first[0] + a, first[1] + b, first[2] + c)] += volume * val[0][a] * val[1][b] * val[2][c];
  }
  MPI_Allreduce(mine.data(), all.data(), nnode, MPI_DOUBLE, MPI_SUM, world);
  const double *w = walls->wall_positions();
  for (int n = 0; n < nnode; n++) {    // int N_i dV over the walls' box, the field extended beyond the grid
    double node_volume = 1.0;
    for (int d = 0; d < 3; d++) node_volume *= FieldFaces::extended(axis, d, faces.function_index(n, d), box, w);
    share[n] = all[n] > 0.0 ? node_volume / all[n] : 0.0;
  }
}

void FixWaterField::setup(int vflag)
{
  double sums[2] = {0.0, 0.0}, all[2], smallest = INFINITY;
  for (int i = 0; i < atom->nlocal; i++)
    if (atom->mask[i] & groupbit) {
      double r = atom->radius[i];
      sums[0] += 4.0 / 3.0 * PI * r * r * r;
      sums[1] += 1.0;
      smallest = std::min(smallest, r);
    }
  MPI_Allreduce(sums, all, 2, MPI_DOUBLE, MPI_SUM, world);
  MPI_Allreduce(&smallest, &min_radius, 1, MPI_DOUBLE, MPI_MIN, world);
  grain_volume_sum = all[0];
  grains = all[1];
  frozen_valid = false;    // this run's weights and faces are new: every operator anew
  if (grains == 0.0) error->all(FLERR, "fix water/field {}: the group holds no grain", id);
  grid_box(box);
  if (local_weights) share_volumes();
  if (consistent) correct_faces();
  // the walls' last servo move of the previous run comes in here (the grains' was counted at
  // their last step); after a restart there is no previous box: the volume changes start here
  post_force_at(false);
  grain_pressures();
}

// The grains' integrals G_i = sum_g w_g <grad N_i> on this run's starting configuration, over all
// ranks, and from them the faces' consistent loads (field_faces.h)
void FixWaterField::correct_faces()
{
  std::vector<double> mine(3 * nnode, 0.0), g(3 * nnode, 0.0);
  int first[3], count[3];
  double val[3][FieldAxis::MAXFUN], slope[3][FieldAxis::MAXFUN];
  int overflow = 0;
  for (int i = 0; i < atom->nlocal; i++) {
    if (!(atom->mask[i] & groupbit)) continue;
    if (!grain_basis(i, first, count, val, slope)) {
      overflow = 1;
      continue;
    }
    double w = weight(i, first, count, val);
    for (int a = 0; a < count[0]; a++)
      for (int b = 0; b < count[1]; b++)
        for (int c = 0; c < count[2]; c++) {
          double *gi = &mine[3 * node(first[0] + a, first[1] + b, first[2] + c)];
          gi[0] += w * slope[0][a] * val[1][b] * val[2][c];
          gi[1] += w * val[0][a] * slope[1][b] * val[2][c];
          gi[2] += w * val[0][a] * val[1][b] * slope[2][c];
        }
  }
  if (overflow) error->one(FLERR, "fix water/field {}: a grain's extent spans more than {} functions along an "
                           "axis: use fewer cells or average no", id, FieldAxis::MAXFUN);
  MPI_Allreduce(mine.data(), g.data(), 3 * nnode, MPI_DOUBLE, MPI_SUM, world);
  faces.correct(axis, g, box, walls->wall_positions());
}

void FixWaterField::post_force(int /*vflag*/)
{
  // a pressure change is ramped over ramp_steps steps: the grains follow it quasi-statically
  if (ramp_done < ramp_steps) {
    ramp_done++;
    double fraction = static_cast<double>(ramp_done) / ramp_steps;
    for (int n = 0; n < nnode; n++) pressure[n] = ramp_start[n] + fraction * (target[n] - ramp_start[n]);
  }
  post_force_at(true);
}

// The forces of the field at this step; with grains_moved, the grains' displacements since the
// last step are added to the nodes' volume changes (the faces' always are, once a box is known).
void FixWaterField::post_force_at(bool grains_moved)
{
  grid_box(box);
  const double *w = walls->wall_positions();
  if (have_previous && comm->me == 0)    // rank 0 adds the faces' share: the sum over ranks counts it once
    local[nnode] += faces.volumes(axis, previous_walls, w, box, pressure, local.data());
  bool moving = grains_moved && have_previous;
  double net[3] = {0.0, 0.0, 0.0}, work = 0.0;
  int overflow = skin > 0.0 ? grains_frozen(moving, net, work) : grains_every_step(moving, net, work);
  if (overflow)
    error->one(FLERR, "fix water/field {}: a grain's extent spans more than {} functions along an axis: "
               "use fewer cells or average no", id, FieldAxis::MAXFUN);
  local[nnode] += work;
  for (int d = 0; d < 3; d++) local[nnode + 1 + d] = net[d];
  faces.loads(axis, pressure, box, w, face_load);
  walls->set_face_loads(face_load);
  for (int k = 0; k < 6; k++) previous_walls[k] = w[k];
  have_previous = true;
}

// grad p at a grain from its shape functions: sum_abc p_abc (S_a V_b V_c, V_a S_b V_c, V_a V_b S_c)
void FixWaterField::gradient(const std::vector<double> &p, const int *first, const int *count,
                             double (*val)[FieldAxis::MAXFUN], double (*slope)[FieldAxis::MAXFUN], double *g) const
{
  g[0] = g[1] = g[2] = 0.0;
  for (int a = 0; a < count[0]; a++)
    for (int b = 0; b < count[1]; b++) {
      const double *pc = &p[node(first[0] + a, first[1] + b, first[2])];
      double sv = 0.0, ss = 0.0;
      for (int c = 0; c < count[2]; c++) {
        sv += pc[c] * val[2][c];
        ss += pc[c] * slope[2][c];
      }
      g[0] += slope[0][a] * val[1][b] * sv;
      g[1] += val[0][a] * slope[1][b] * sv;
      g[2] += val[0][a] * val[1][b] * ss;
    }
}

// the transpose: dV_i -= w <grad N_i> . dx
void FixWaterField::add_transpose(double w, const double *dx, const int *first, const int *count,
                                  double (*val)[FieldAxis::MAXFUN], double (*slope)[FieldAxis::MAXFUN])
{
  for (int a = 0; a < count[0]; a++)
    for (int b = 0; b < count[1]; b++) {
      double in_plane = slope[0][a] * val[1][b] * dx[0] + val[0][a] * slope[1][b] * dx[1];
      double normal = val[0][a] * val[1][b] * dx[2];
      double *dv = &local[node(first[0] + a, first[1] + b, first[2])];
      for (int c = 0; c < count[2]; c++) dv[c] -= w * (in_plane * val[2][c] + normal * slope[2][c]);
    }
}

// The operator at every step on the current box; dV with the step's displacement dx = dt v.
// Returns 1 when a grain's extent overflows MAXFUN.
int FixWaterField::grains_every_step(bool moving, double *net, double &work)
{
  double dt = update->dt;
  double **v = atom->v, **f = atom->f;
  int first[3], count[3];
  double val[3][FieldAxis::MAXFUN], slope[3][FieldAxis::MAXFUN];
  int overflow = 0;
  double renewed = 0.0;    // every grain's operator anew
  for (int i = 0; i < atom->nlocal; i++) {
    if (!(atom->mask[i] & groupbit)) continue;
    if (!grain_basis(i, first, count, val, slope)) {
      overflow = 1;
      continue;
    }
    renewed += 1.0;
    double w = weight(i, first, count, val), g[3];
    gradient(pressure, first, count, val, slope, g);
    double force[3] = {-w * g[0], -w * g[1], -w * g[2]};
    for (int d = 0; d < 3; d++) {
      f[i][d] += force[d];
      net[d] += force[d];
    }
    if (!moving) continue;
    double dx[3] = {dt * v[i][0], dt * v[i][1], dt * v[i][2]};
    work += force[0] * dx[0] + force[1] * dx[1] + force[2] * dx[2];
    add_transpose(w, dx, first, count, val, slope);
  }
  local[nnode + 4] += renewed;
  return overflow;
}

// Grain i's operator frozen at its place on frozen_box: w_g and its forces at the ramp's start and
// end (the same pressures when no ramp is under way)
bool FixWaterField::freeze(int i)
{
  int first[3], count[3];
  double val[3][FieldAxis::MAXFUN], slope[3][FieldAxis::MAXFUN];
  if (!grain_basis(atom->x[i], atom->radius[i], frozen_box, first, count, val, slope)) return false;
  double *c = frozen[i], g[3];
  for (int d = 0; d < 3; d++) c[d] = atom->x[i][d];
  c[3] = weight(i, first, count, val);
  gradient(target, first, count, val, slope, g);
  for (int d = 0; d < 3; d++) c[7 + d] = -c[3] * g[d];
  if (ramp_done < ramp_steps) {
    gradient(ramp_start, first, count, val, slope, g);
    for (int d = 0; d < 3; d++) c[4 + d] = -c[3] * g[d];
  } else {
    for (int d = 0; d < 3; d++) c[4 + d] = c[7 + d];
  }
  return true;
}

// the grain's displacement since its freeze into the nodes' volume changes, by the frozen transpose
void FixWaterField::thaw(int i)
{
  int first[3], count[3];
  double val[3][FieldAxis::MAXFUN], slope[3][FieldAxis::MAXFUN];
  const double *c = frozen[i];
  grain_basis(c, atom->radius[i], frozen_box, first, count, val, slope);    // it froze: no overflow
  double dx[3] = {atom->x[i][0] - c[0], atom->x[i][1] - c[1], atom->x[i][2] - c[2]};
  add_transpose(c[3], dx, first, count, val, slope);
}

void FixWaterField::thaw_all()
{
  for (int i = 0; i < atom->nlocal; i++)
    if (atom->mask[i] & groupbit) thaw(i);
}

// The frozen operators (skin > 0): renewed for a grain that moved skin r_g along an axis, for all
// when the grid's bounds moved skin r_min or the pressures changed. The step's work is the force
// it applied over the step's displacement, the one the frozen transpose takes.
int FixWaterField::grains_frozen(bool moving, double *net, double &work)
{
  double shift = 0.0;
  for (int k = 0; k < 6; k++) shift = std::max(shift, std::fabs(box[k] - frozen_box[k]));
  bool all = !frozen_valid || renew || shift > skin * min_radius;
  moving = moving && frozen_valid;    // no kept operator yet (a run's start, a reset): nothing to take
  if (all) {
    if (frozen_valid) thaw_all();
    for (int k = 0; k < 6; k++) frozen_box[k] = box[k];
  }
  double fraction = ramp_done < ramp_steps ? static_cast<double>(ramp_done) / ramp_steps : 1.0;
  double dt = update->dt;
  double **x = atom->x, **v = atom->v, **f = atom->f;
  int overflow = 0;
  double renewed = 0.0;
  for (int i = 0; i < atom->nlocal; i++) {
    if (!(atom->mask[i] & groupbit)) continue;
    double *c = frozen[i], force[3];
    for (int d = 0; d < 3; d++) force[d] = c[4 + d] + fraction * (c[7 + d] - c[4 + d]);
    if (moving) work += force[0] * dt * v[i][0] + force[1] * dt * v[i][1] + force[2] * dt * v[i][2];
    double limit = skin * atom->radius[i];
    if (all || std::fabs(x[i][0] - c[0]) > limit || std::fabs(x[i][1] - c[1]) > limit ||
        std::fabs(x[i][2] - c[2]) > limit) {
      if (!all) thaw(i);
      if (!freeze(i)) {
        overflow = 1;
        continue;
      }
      renewed += 1.0;
      for (int d = 0; d < 3; d++) force[d] = c[4 + d] + fraction * (c[7 + d] - c[4 + d]);
    }
    for (int d = 0; d < 3; d++) {
      f[i][d] += force[d];
      net[d] += force[d];
    }
  }
  frozen_valid = true;
  renew = false;
  local[nnode + 4] += renewed;
  return overflow;
}

void FixWaterField::post_run()
{
  if (frozen_valid) thaw_all();    // every grain's displacement into the volumes before they are read
  frozen_valid = false;
  MPI_Allreduce(local.data(), total.data(), nnode + 5, MPI_DOUBLE, MPI_SUM, world);
  grain_pressures();
}

// p at each grain of the group (the mean over its cube with average yes), for the dumps
void FixWaterField::grain_pressures()
{
  if (atom->nmax > nmax) {
    nmax = atom->nmax;
    memory->destroy(grain_pressure);
    memory->create(grain_pressure, nmax, "water/field:grain_pressure");
    vector_atom = grain_pressure;
  }
  int first[3], count[3];
  double val[3][FieldAxis::MAXFUN], slope[3][FieldAxis::MAXFUN];
  for (int i = 0; i < atom->nlocal; i++) {
    grain_pressure[i] = 0.0;
    if (!(atom->mask[i] & groupbit) || !grain_basis(i, first, count, val, slope)) continue;
    double sum = 0.0;
    for (int a = 0; a < count[0]; a++)
      for (int b = 0; b < count[1]; b++)
        for (int c = 0; c < count[2]; c++)
          sum += pressure[node(first[0] + a, first[1] + b, first[2] + c)] * val[0][a] * val[1][b] * val[2][c];
    grain_pressure[i] = sum;
  }
}

double FixWaterField::memory_usage()
{
  return static_cast<double>(nmax) * sizeof(double) + static_cast<double>(atom->nmax) * FROZEN * sizeof(double) +
      15.0 * nnode * sizeof(double);
}

void FixWaterField::grow_arrays(int n)
{
  memory->grow(frozen, n, FROZEN, "water/field:frozen");
}

void FixWaterField::copy_arrays(int i, int j, int /*delflag*/)
{
  for (int k = 0; k < FROZEN; k++) frozen[j][k] = frozen[i][k];
}

int FixWaterField::pack_exchange(int i, double *buf)
{
  for (int k = 0; k < FROZEN; k++) buf[k] = frozen[i][k];
  return FROZEN;
}

int FixWaterField::unpack_exchange(int n, double *buf)
{
  for (int k = 0; k < FROZEN; k++) frozen[n][k] = buf[k];
  return FROZEN;
}

int FixWaterField::modify_param(int narg, char **arg)
{
  if (strcmp(arg[0], "pressure") == 0) {
    if (narg - 1 < nnode)
      error->all(FLERR, "fix_modify {} pressure needs {} values (one per node), got {}", id, nnode, narg - 1);
    ramp_start = pressure;    // a ramp starts from what the grains feel now
    for (int n = 0; n < nnode; n++) {
      target[n] = utils::numeric(FLERR, arg[n + 1], false, lmp);
      if (!std::isfinite(target[n])) error->all(FLERR, "fix_modify {} pressure: values must be finite", id);
    }
    ramp_done = 0;
    if (ramp_steps == 0) pressure = target;
    renew = true;
    return nnode + 1;
  }
  if (strcmp(arg[0], "ramp") == 0) {
    if (narg < 2) error->all(FLERR, "fix_modify {}: ramp needs a number of steps", id);
    ramp_steps = utils::inumeric(FLERR, arg[1], false, lmp);
    if (ramp_steps < 0) error->all(FLERR, "fix_modify {}: ramp must be >= 0 steps", id);
    return 2;
  }
  if (strcmp(arg[0], "volumes") == 0) {
    if (narg < 2 || strcmp(arg[1], "reset") != 0) error->all(FLERR, "fix_modify {}: use volumes reset", id);
    for (auto &value : local) value = 0.0;
    for (auto &value : total) value = 0.0;
    frozen_valid = false;    // the displacements so far are not this reset's
    return 2;
  }
  return 0;
}

double FixWaterField::compute_vector(int n)
{
  using namespace FieldVector;
  int entry = n + 1;
  if (entry >= BOX && entry < BOX + 6) return box[entry - BOX];
  if (entry >= FACE_LOAD && entry < FACE_LOAD + 6) return face_load[entry - FACE_LOAD];
  if (entry == WORK) return total[nnode];
  if (entry >= NET_FORCE && entry < NET_FORCE + 3) return total[nnode + 1 + entry - NET_FORCE];
  if (entry == WEIGHT_SUM) {
    const double *w = walls->wall_positions();
    return (w[1] - w[0]) * (w[3] - w[2]) * (w[5] - w[4]);
  }
  if (entry == GRAINS) return grains;
  if (entry == RAMPING) return ramp_done < ramp_steps ? 1.0 : 0.0;
  if (entry == RENEWALS) return total[nnode + 4];
  return total[entry - SIZE - 1];
}

void FixWaterField::write_restart(FILE *fp)
{
  std::vector<double> state(5 + nnode);
  for (int d = 0; d < 3; d++) state[d] = axis[d].cells;
  state[3] = axis[0].degree;
  state[4] = nnode;
  for (int k = 0; k < nnode; k++) state[5 + k] = target[k];    // where a ramp is going
  if (comm->me == 0) {
    int size = static_cast<int>(state.size() * sizeof(double));
    fwrite(&size, sizeof(int), 1, fp);
    fwrite(state.data(), sizeof(double), state.size(), fp);
  }
}

void FixWaterField::restart(char *buf)
{
  auto state = reinterpret_cast<double *>(buf);
  int n = static_cast<int>(state[4]);
  bool field = false;
  for (int k = 0; k < n; k++) field = field || state[5 + k] != 0.0;
  if (!field) return;    // no field yet (a dry state): any grid may take it up
  bool same = n == nnode && static_cast<int>(state[3]) == axis[0].degree;
  for (int d = 0; d < 3; d++) same = same && static_cast<int>(state[d]) == axis[d].cells;
  if (!same)
    error->all(FLERR, "fix water/field {}: the restart file holds a field on {} x {} x {} cells of degree {}, "
               "this fix has {} x {} x {} of degree {}", id, static_cast<int>(state[0]), static_cast<int>(state[1]),
               static_cast<int>(state[2]), static_cast<int>(state[3]), axis[0].cells, axis[1].cells, axis[2].cells,
               axis[0].degree);
  for (int k = 0; k < nnode; k++) pressure[k] = target[k] = state[5 + k];
}
