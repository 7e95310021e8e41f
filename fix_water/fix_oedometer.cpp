#include "fix_oedometer.h"

#include "atom.h"
#include "comm.h"
#include "error.h"
#include "update.h"

#include <cmath>
#include <cstring>
#include <mpi.h>

using namespace LAMMPS_NS;
using namespace FixConst;

static const char *wall_names[FixOedometer::NWALL] = {"xlo", "xhi", "ylo", "yhi", "zlo", "zhi"};

// wall w acts along axis w/2; its inward normal points to +axis for lo walls.
static inline int axis_of(int w) { return w / 2; }
static inline double inward(int w) { return (w % 2 == 0) ? 1.0 : -1.0; }

FixOedometer::FixOedometer(LAMMPS *lmp, int narg, char **arg) :
    Fix(lmp, narg, arg), k_solid(0.0), kn_wall(0.0), gain(0.5), vmax(1.0), activated(0), energy(0.0),
    solid_force(0.0), speed_max(0.0)
{
  int seen[NWALL] = {0};
  for (int w = 0; w < NWALL; w++) {
    servo[w] = by_force[w] = 0;
    target[w] = target_force[w] = 0.0;
    force[w] = ksum[w] = ncontact[w] = face_load[w] = 0.0;
  }
  int iarg = 3;
  while (iarg < narg) {
    if (iarg + 1 >= narg) error->all(FLERR, "fix oedometer: keyword {} needs a value", arg[iarg]);
    int w = wall_index(arg[iarg]);
    if (w >= 0) {
      position[w] = utils::numeric(FLERR, arg[iarg + 1], false, lmp);
      seen[w] = 1;
    } else if (strcmp(arg[iarg], "kn") == 0) {
      k_solid = utils::numeric(FLERR, arg[iarg + 1], false, lmp);
    } else if (strcmp(arg[iarg], "water") == 0) {
      if (strcmp(arg[iarg + 1], "rigid") == 0) {
        kn_wall = 0.0;
      } else if (strcmp(arg[iarg + 1], "series") == 0) {
        if (iarg + 2 >= narg) error->all(FLERR, "fix oedometer: water series needs the wall stiffness K_WALL");
        kn_wall = utils::numeric(FLERR, arg[iarg + 2], false, lmp);
        if (!(kn_wall > 0.0)) error->all(FLERR, "fix oedometer: water series K_WALL must be > 0");
        iarg++;
      } else {
        error->all(FLERR, "fix oedometer: water must be rigid or series K_WALL, not {}", arg[iarg + 1]);
      }
    } else if (strcmp(arg[iarg], "gain") == 0) {
      gain = utils::numeric(FLERR, arg[iarg + 1], false, lmp);
    } else if (strcmp(arg[iarg], "vmax") == 0) {
      vmax = utils::numeric(FLERR, arg[iarg + 1], false, lmp);
    } else if (strcmp(arg[iarg], "check_every") == 0) {
      error->all(FLERR, "fix oedometer: check_every is a keyword of fix equilibrium/check");
    } else {
      error->all(FLERR, "fix oedometer: unknown keyword {}", arg[iarg]);
    }
    iarg += 2;
  }
  for (int w = 0; w < NWALL; w++)
    if (!seen[w]) error->all(FLERR, "fix oedometer: wall {} position missing", wall_names[w]);
  for (int a = 0; a < 3; a++)
    if (position[2 * a + 1] <= position[2 * a])
      error->all(FLERR, "fix oedometer: {} must be above {}", wall_names[2 * a + 1], wall_names[2 * a]);
  if (!(k_solid > 0.0)) error->all(FLERR, "fix oedometer: kn (the ball-wall contact stiffness) must be given and > 0");
  if (gain <= 0.0 || gain > 1.0) error->all(FLERR, "fix oedometer: gain must be in (0, 1]");
  if (vmax <= 0.0) error->all(FLERR, "fix oedometer: vmax must be > 0");

  for (int w = 0; w < NWALL; w++) position0[w] = measured[w] = position[w];

  scalar_flag = 1;
  vector_flag = 1;
  size_vector = NVECTOR;
  global_freq = 1;
  extscalar = 1;
  extvector = 0;
  energy_global_flag = 1;
  restart_global = 1;
}

FixOedometer::~FixOedometer() {}

int FixOedometer::setmask()
{
  return POST_FORCE;
}

void FixOedometer::init()
{
  if (!atom->radius_flag) error->all(FLERR, "fix oedometer needs atom_style sphere");
  water.find(lmp, "fix oedometer");
  water.check(lmp, "fix oedometer", activated);
  // a load nobody sets any more (its fix deleted) is no load
  for (int w = 0; w < NWALL; w++) face_load[w] = 0.0;
}

void FixOedometer::set_face_loads(const double *loads)
{
  for (int w = 0; w < NWALL; w++) face_load[w] = loads[w];
}

int FixOedometer::wall_index(const char *name) const
{
  for (int w = 0; w < NWALL; w++)
    if (strcmp(name, wall_names[w]) == 0) return w;
  return -1;
}

int FixOedometer::modify_param(int narg, char **arg)
{
  if (strcmp(arg[0], "servo") == 0 || strcmp(arg[0], "fixed") == 0 || strcmp(arg[0], "servo_force") == 0) {
    int is_servo = (arg[0][0] == 's');
    int force = strcmp(arg[0], "servo_force") == 0;
    int need = is_servo ? 3 : 2;
    if (narg < need) error->all(FLERR, "fix_modify {}: use {} WALL{}", id, arg[0], is_servo ? " STRESS_PA" : "");
    int all = strcmp(arg[1], "all") == 0;
    int w = wall_index(arg[1]);
    if (!all && w < 0) error->all(FLERR, "fix_modify {}: unknown wall {}", id, arg[1]);
    double value = is_servo ? utils::numeric(FLERR, arg[2], false, lmp) : 0.0;
    if (is_servo && !(value > 0.0)) error->all(FLERR, "fix_modify {}: servo stress must be > 0", id);
    for (int k = 0; k < NWALL; k++)
      if (all || k == w) {
        servo[k] = is_servo;
        target[k] = value;
        by_force[k] = force;
        target_force[k] = force ? value * area(k, position) : 0.0;
      }
    return need;
  }
  if (strcmp(arg[0], "vmax") == 0) {
    if (narg < 2) error->all(FLERR, "fix_modify {}: vmax needs a value", id);
    vmax = utils::numeric(FLERR, arg[1], false, lmp);
    if (vmax <= 0.0) error->all(FLERR, "fix_modify {}: vmax must be > 0", id);
    return 2;
  }
  if (strcmp(arg[0], "gain") == 0) {
    if (narg < 2) error->all(FLERR, "fix_modify {}: gain needs a value", id);
    gain = utils::numeric(FLERR, arg[1], false, lmp);
    return 2;
  }
  return 0;
}

void FixOedometer::activate()
{
  activated = 1;
  for (int w = 0; w < NWALL; w++) position0[w] = position[w];
}

double FixOedometer::area(int w, const double *walls) const
{
  int a = axis_of(w);
  int b = (a + 1) % 3, c = (a + 2) % 3;
  return (walls[2 * b + 1] - walls[2 * b]) * (walls[2 * c + 1] - walls[2 * c]);
}

double FixOedometer::servo_error() const
{
  double worst = 0.0;
  for (int w = 0; w < NWALL; w++)
    if (servo[w]) worst = MAX(worst, fabs(stress(w) - target_stress(w)) / target_stress(w));
  return worst;
}

void FixOedometer::setup(int /*vflag*/)
{
  contact_forces();
}

void FixOedometer::post_force(int /*vflag*/)
{
  contact_forces();
  servo_walls();
}

// One ball-wall contact: solid overlap delta, water stiffness K_w,c and the compression since
// activation c (water_law.h); false when the sphere does not reach the wall.
bool FixOedometer::wall_contact(int i, int w, const double *walls, double &gap, double &delta, double &kwc,
                                double &c) const
{
  int a = axis_of(w);
  gap = inward(w) * (atom->x[i][a] - walls[w]);    // centre to wall plane
  delta = atom->radius[i] - gap;
  if (delta <= 0.0) return false;
  kwc = wall_water_stiffness(water.kw[i], kn_wall);
  c = 0.0;
  if (kwc > 0.0) {
    double gap0 = inward(w) * (water.x0[i][a] - position0[w]);
    c = water_compression(delta, gap0, gap);
  }
  return true;
}

void FixOedometer::add_water_stress(int i, double *stress) const
{
  double gap, delta, kwc, c;
  for (int w = 0; w < NWALL; w++)
    if (wall_contact(i, w, measured, gap, delta, kwc, c))
      stress[axis_of(w)] += gap * kwc * c;    // Eq 36, contact point on the wall plane
}

void FixOedometer::contact_forces()
{
  water.refresh(lmp);    // per-atom arrays move when atoms grow
  double **f = atom->f;
  int *mask = atom->mask;
  int nlocal = atom->nlocal;
  for (int w = 0; w < NWALL; w++) measured[w] = position[w];

  // local sums: force[6], ksum[6], ncontact[6], energy, solid force
  constexpr int NSUM = 3 * NWALL + 2;
  double local[NSUM] = {0.0};
  for (int i = 0; i < nlocal; i++) {
    if (!(mask[i] & groupbit)) continue;
    double gap, delta, kwc, c;
    for (int w = 0; w < NWALL; w++) {
      if (!wall_contact(i, w, position, gap, delta, kwc, c)) continue;
      double fsolid = k_solid * delta;
      double fwater = kwc * c;
      f[i][axis_of(w)] += inward(w) * (fsolid + fwater);
      local[w] += fsolid + fwater;
      local[NWALL + w] += k_solid + kwc;
      local[2 * NWALL + w] += 1.0;
      local[3 * NWALL] += 0.5 * (fsolid * delta + fwater * c);
      local[3 * NWALL + 1] += fsolid;
    }
  }

  double total[NSUM];
  MPI_Allreduce(local, total, NSUM, MPI_DOUBLE, MPI_SUM, world);
  for (int w = 0; w < NWALL; w++) {
    force[w] = total[w];
    ksum[w] = total[NWALL + w];
    ncontact[w] = total[2 * NWALL + w];
  }
  energy = total[3 * NWALL];
  solid_force = total[3 * NWALL + 1];
}

// PFC servo (docs/method.md s.4): v = G (sigma - target), G = gain A / (k_c N_c dt), k_c
// including water; sigma the total stress (contacts + face load).
void FixOedometer::servo_walls()
{
  double dt = update->dt;
  speed_max = 0.0;
  for (int w = 0; w < NWALL; w++) {
    if (!servo[w]) continue;
    double speed;
    if (ncontact[w] > 0.0)
      speed = gain * area(w, measured) / (ksum[w] * dt) * (stress(w) - target_stress(w));
    else
      speed = -vmax;    // no contact yet: close in
    speed = MAX(-vmax, MIN(vmax, speed));
    position[w] -= inward(w) * speed * dt;    // positive speed opens the wall
    speed_max = MAX(speed_max, fabs(speed));
  }
}

double FixOedometer::compute_scalar()
{
  return energy;
}

double FixOedometer::compute_vector(int n)
{
  using namespace OedometerVector;
  int entry = n + 1;    // LAMMPS passes a 0-based index; the layout is 1-based
  if (entry >= POSITION && entry < POSITION + NWALL) return measured[entry - POSITION];
  if (entry >= FORCE && entry < FORCE + NWALL) return total_force(entry - FORCE);
  if (entry >= STRESS && entry < STRESS + NWALL) return stress(entry - STRESS);
  if (entry >= WATER_FORCE && entry < WATER_FORCE + NWALL) return face_load[entry - WATER_FORCE];
  if (entry == SERVO_ERROR) return servo_error();
  if (entry == CONTACTS) {
    double contacts = 0.0;
    for (int w = 0; w < NWALL; w++) contacts += ncontact[w];
    return contacts;
  }
  return speed_max;    // SPEED
}

void FixOedometer::write_restart(FILE *fp)
{
  double state[4 * NWALL + 1];
  for (int w = 0; w < NWALL; w++) {
    state[w] = position[w];
    state[NWALL + w] = position0[w];
    state[2 * NWALL + w] = target_stress(w);
    state[3 * NWALL + w] = servo[w];
  }
  state[4 * NWALL] = activated;
  if (comm->me == 0) {
    int size = sizeof(state);
    fwrite(&size, sizeof(int), 1, fp);
    fwrite(state, sizeof(state), 1, fp);
  }
}

void FixOedometer::restart(char *buf)
{
  auto state = reinterpret_cast<double *>(buf);
  for (int w = 0; w < NWALL; w++) {
    position[w] = state[w];
    position0[w] = state[NWALL + w];
    measured[w] = position[w];
    target[w] = state[2 * NWALL + w];
    servo[w] = static_cast<int>(state[3 * NWALL + w]);
  }
  activated = static_cast<int>(state[4 * NWALL]);
}
