#include "fix_oedometer.h"

#include "atom.h"
#include "comm.h"
#include "error.h"
#include "modify.h"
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
    Fix(lmp, narg, arg), cycle_time(0.0), kept_volume(0.0), k_solid(0.0), kn_wall(0.0), gain(0.5), vmax(1.0),
    activated(0), energy(0.0), solid_force(0.0), speed_max(0.0)
{
  int seen[NWALL] = {0};
  pressure_stiffness = 0.0;
  for (int w = 0; w < NWALL; w++) force[w] = ksum[w] = ncontact[w] = face_load[w] = 0.0;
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
  pressure_stiffness = 0.0;
}

void FixOedometer::set_face_loads(const double *loads)
{
  for (int w = 0; w < NWALL; w++) face_load[w] = loads[w];
}


FixOedometer *FixOedometer::loaded_by(LAMMPS *lmp, const Fix *loader, const char *id_walls)
{
  auto walls = dynamic_cast<FixOedometer *>(lmp->modify->get_fix_by_id(id_walls));
  if (!walls) lmp->error->all(FLERR, "fix {}: walls {} is not a fix oedometer", loader->style, id_walls);
  const auto &fixes = lmp->modify->get_fix_list();
  int mine = -1, theirs = -1;
  for (int k = 0; k < static_cast<int>(fixes.size()); k++) {
    if (fixes[k] == loader) mine = k;
    if (fixes[k] == walls) theirs = k;
  }
  if (theirs < mine)
    lmp->error->all(FLERR, "fix {} {}: define it before fix oedometer {} (the walls take this fix's loads of the "
                    "current step)", loader->style, loader->id, id_walls);
  return walls;
}

int FixOedometer::wall_index(const char *name) const
{
  for (int w = 0; w < NWALL; w++)
    if (strcmp(name, wall_names[w]) == 0) return w;
  return -1;
}

int FixOedometer::modify_param(int narg, char **arg)
{
  const char *key = arg[0];
  bool by_force = strcmp(key, "servo_force") == 0;
  bool servo = strcmp(key, "servo") == 0 || by_force, rate = strcmp(key, "rate") == 0, cyclic = strcmp(key, "cyclic") == 0;
  bool volume = strcmp(key, "constant_volume") == 0;
  if (servo || rate || cyclic || volume || strcmp(key, "fixed") == 0) {
    int need = servo || rate || volume ? 3 : cyclic ? 5 : 2;
    if (narg < need)
      error->all(FLERR, "fix_modify {}: use {} WALL{}", id, key,
                 servo || volume ? " STRESS_PA" : rate ? " SPEED_M_S"
                 : cyclic ? " MEAN_PA AMPLITUDE_PA PERIOD_S [TIME_S]" : "");
    int all = strcmp(arg[1], "all") == 0;
    int w = wall_index(arg[1]);
    if (!all && w < 0) error->all(FLERR, "fix_modify {}: unknown wall {}", id, arg[1]);
    FaceMotion motion;
    motion.mode = by_force ? FaceMotion::SERVO_FORCE : servo ? FaceMotion::SERVO : rate ? FaceMotion::RATE
                : cyclic ? FaceMotion::CYCLIC : volume ? FaceMotion::CONSTANT_VOLUME : FaceMotion::FIXED;
    if (servo || cyclic || volume) motion.stress = utils::numeric(FLERR, arg[2], false, lmp);
    if (rate) motion.speed = utils::numeric(FLERR, arg[2], false, lmp);
    if ((servo || volume) && !(motion.stress > 0.0)) error->all(FLERR, "fix_modify {}: {} stress must be > 0", id, key);
    if (volume && kept_volume <= 0.0) kept_volume = box_volume(position);
    if (cyclic) {
      motion.amplitude = utils::numeric(FLERR, arg[3], false, lmp);
      motion.period = utils::numeric(FLERR, arg[4], false, lmp);
      if (!(motion.period > 0.0) || !(motion.amplitude >= 0.0) || !(motion.stress - motion.amplitude > 0.0))
        error->all(FLERR, "fix_modify {}: a cyclic target needs a period > 0 and mean > amplitude >= 0 (a wall "
                   "pushes, it cannot pull)", id);
      if (narg > 5 && utils::is_double(arg[5])) {
        cycle_time = utils::numeric(FLERR, arg[5], false, lmp);
        need = 6;
      }
    }
    if (rate && !std::isfinite(motion.speed)) error->all(FLERR, "fix_modify {}: rate SPEED must be finite", id);
    for (int k = 0; k < NWALL; k++)
      if (all || k == w) {
        face[k] = motion;
        if (by_force) face[k].force = motion.stress * area(k, position);    // the load STRESS_PA makes now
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
    if (face[w].servoed()) worst = MAX(worst, fabs(stress(w) - target(w)) / target(w));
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
// including water; sigma the total stress (contacts + face load). With a face load that is a
// pressure falling with the box's volume (set_pressure_stiffness) the servoed faces are solved
// together (servo_coupled). A rate face moves at its speed; the constant-volume faces follow.
void FixOedometer::servo_walls()
{
  double dt = update->dt;
  double out[NWALL] = {0.0};    // this step's outward displacement of each face
  bool held = false;
  for (int w = 0; w < NWALL; w++) {
    if (face[w].mode == FaceMotion::RATE) out[w] = -face[w].speed * dt;    // inward at its speed
    held = held || face[w].mode == FaceMotion::CONSTANT_VOLUME;
  }
  if (pressure_stiffness > 0.0) {
    servo_coupled(out, dt);
  } else {
    for (int w = 0; w < NWALL; w++) {
      if (!face[w].servoed()) continue;
      double speed;
      if (ncontact[w] > 0.0)
        speed = gain * area(w, measured) / (ksum[w] * dt) * (stress(w) - target(w));
      else
        speed = -vmax;    // no contact yet: close in
      speed = MAX(-vmax, MIN(vmax, speed));
      out[w] = speed * dt;
    }
  }
  if (held) servo_constant_volume(out, dt);
  speed_max = 0.0;
  for (int w = 0; w < NWALL; w++) {
    if (face[w].mode == FaceMotion::FIXED) continue;
    position[w] -= inward(w) * out[w];    // positive out opens the wall
    speed_max = MAX(speed_max, fabs(out[w]) / dt);
  }
  cycle_time += dt;
}

// The servoed faces against a pressure p of the box's volume, -dp/dV = K (a sealed cell's
// water): face f moving in by m_f changes its stress by (k_f / (gain A_f)) m_f through its
// contacts (the PFC servo's relaxation) and every face's by K sum_g A_g m_g through p, rate
// faces included: (D + K 1 A^T) m = target - stress. Solving the servoed faces' m together (a
// rank-one correction of the diagonal, Sherman-Morrison) closes the pressure part in one step: the
// explicit servo, which sees only its own face, lags a stiff fluid by many times its step.
void FixOedometer::servo_coupled(double *out, double dt)
{
  double known = 0.0, y[NWALL] = {0.0}, z[NWALL] = {0.0}, ay = 0.0, az = 0.0;
  for (int w = 0; w < NWALL; w++) {
    bool closing = face[w].servoed() && ncontact[w] <= 0.0;
    if (closing) out[w] = -vmax * dt;    // no contact yet: close in
    if (face[w].mode == FaceMotion::RATE || closing) known -= area(w, measured) * out[w];
  }
  for (int w = 0; w < NWALL; w++) {
    if (!face[w].servoed() || ncontact[w] <= 0.0) continue;
    double a = area(w, measured), d = ksum[w] / (gain * a);
    y[w] = (target(w) - stress(w) - pressure_stiffness * known) / d;
    z[w] = 1.0 / d;
    ay += a * y[w];
    az += a * z[w];
  }
  double shared = pressure_stiffness * ay / (1.0 + pressure_stiffness * az);
  for (int w = 0; w < NWALL; w++) {
    if (!face[w].servoed() || ncontact[w] <= 0.0) continue;
    double in = y[w] - z[w] * shared;
    out[w] = -MAX(-vmax * dt, MIN(vmax * dt, in));
  }
}

// The constant-volume faces: each servoed to its stress with the box held at kept_volume. Face
// f moving in by m_f changes its stress by (k_f / (gain A_f)) m_f through its contacts; the
// volume constraint sum_f A_f m_f = V - kept_volume - (the other moving faces' inward volume)
// takes a Lagrange multiplier lambda, the stress every such face then misses its target by (the
// equivalent pore pressure's change): m_f = (e_f - lambda) d_f^-1.
void FixOedometer::servo_constant_volume(double *out, double dt)
{
  double moved = 0.0, ay = 0.0, az = 0.0, y[NWALL] = {0.0}, z[NWALL] = {0.0};
  for (int w = 0; w < NWALL; w++) {
    if (face[w].mode == FaceMotion::CONSTANT_VOLUME) {
      double a = area(w, measured);
      double d = ncontact[w] > 0.0 ? ksum[w] / (gain * a) : 0.0;
      if (d <= 0.0) continue;    // no contact: it moves only as the others let it
      y[w] = (target(w) - stress(w)) / d;
      z[w] = 1.0 / d;
      ay += a * y[w];
      az += a * z[w];
    } else if (face[w].mode != FaceMotion::FIXED) {
      moved -= area(w, measured) * out[w];    // the inward volume of the faces already moved
    }
  }
  if (az <= 0.0) return;
  double lambda = (ay - (box_volume(measured) - kept_volume - moved)) / az;
  for (int w = 0; w < NWALL; w++)
    if (face[w].mode == FaceMotion::CONSTANT_VOLUME && z[w] > 0.0)
      out[w] = -MAX(-vmax * dt, MIN(vmax * dt, y[w] - z[w] * lambda));
}

double FixOedometer::box_volume(const double *walls) const
{
  return (walls[1] - walls[0]) * (walls[3] - walls[2]) * (walls[5] - walls[4]);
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
  if (entry >= WALL_CONTACTS && entry < WALL_CONTACTS + NWALL) return ncontact[entry - WALL_CONTACTS];
  if (entry >= TARGET && entry < TARGET + NWALL)
    return face[entry - TARGET].servoed() ? target(entry - TARGET) : 0.0;
  if (entry == CYCLE_TIME) return cycle_time;
  if (entry == CONTACTS) {
    double contacts = 0.0;
    for (int w = 0; w < NWALL; w++) contacts += ncontact[w];
    return contacts;
  }
  return speed_max;    // SPEED
}

// The restart's state: a tag, then per wall its position, activation position and motion (a
// servo_force face's force in its stress's place),
// then the activation flag, the cycles' clock and the kept volume. A restart written before
// the motions (no tag: positions, activation positions, servo targets, servo flags,
// activation) is read too.
static constexpr double RESTART_TAG = -1.0e300;
static constexpr int PER_WALL = 7;

void FixOedometer::write_restart(FILE *fp)
{
  double state[1 + PER_WALL * NWALL + 3];
  state[0] = RESTART_TAG;
  for (int w = 0; w < NWALL; w++) {
    double *s = &state[1 + PER_WALL * w];
    s[0] = position[w];
    s[1] = position0[w];
    s[2] = face[w].mode;
    s[3] = face[w].mode == FaceMotion::SERVO_FORCE ? face[w].force : face[w].stress;
    s[4] = face[w].speed;
    s[5] = face[w].amplitude;
    s[6] = face[w].period;
  }
  state[1 + PER_WALL * NWALL] = activated;
  state[2 + PER_WALL * NWALL] = cycle_time;
  state[3 + PER_WALL * NWALL] = kept_volume;
  if (comm->me == 0) {
    int size = sizeof(state);
    fwrite(&size, sizeof(int), 1, fp);
    fwrite(state, sizeof(state), 1, fp);
  }
}

void FixOedometer::restart(char *buf)
{
  auto state = reinterpret_cast<double *>(buf);
  if (state[0] != RESTART_TAG) {    // written before the motions
    for (int w = 0; w < NWALL; w++) {
      position[w] = state[w];
      position0[w] = state[NWALL + w];
      face[w] = FaceMotion();
      if (state[3 * NWALL + w] != 0.0) face[w] = FaceMotion{FaceMotion::SERVO, state[2 * NWALL + w]};
      measured[w] = position[w];
    }
    activated = static_cast<int>(state[4 * NWALL]);
    return;
  }
  for (int w = 0; w < NWALL; w++) {
    const double *s = &state[1 + PER_WALL * w];
    position[w] = measured[w] = s[0];
    position0[w] = s[1];
    face[w] = FaceMotion{static_cast<int>(s[2]), s[3], s[4], s[5], s[6]};
    if (face[w].mode == FaceMotion::SERVO_FORCE) {
      face[w].force = s[3];
      face[w].stress = 0.0;
    }
  }
  activated = static_cast<int>(state[1 + PER_WALL * NWALL]);
  cycle_time = state[2 + PER_WALL * NWALL];
  kept_volume = state[3 + PER_WALL * NWALL];
}
