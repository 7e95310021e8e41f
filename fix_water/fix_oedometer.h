/* fix oedometer: the six rigid, frictionless, axis-aligned walls of the oedometer.
   Each wall contact carries the solid spring kn * delta (kn the ball-wall contact
   stiffness) and the water spring of water_law.h (K_w alone, "rigid", or Eq 18's series
   with the wall's K_WALL, "series"). Each wall does what its FaceMotion says (face_motion.h):
   fixed, servo-controlled to a normal stress (PFC servo, docs/method.md s.4), moved at a set
   speed, servoed to a cyclic target, or servoed to a stress with the box's volume held.

     fix ID group oedometer xlo X xhi X ylo Y yhi Y zlo Z zhi Z
         kn K [water rigid|series K_WALL] [gain A] [vmax V]
     fix_modify ID servo WALL STRESS_PA | servo_force WALL STRESS_PA | fixed WALL | rate WALL SPEED_M_S
                   | cyclic WALL MEAN_PA AMPLITUDE_PA PERIOD_S [TIME_S]
                   | constant_volume WALL STRESS_PA | vmax V | gain A
         (WALL = xlo xhi ylo yhi zlo zhi or all; constant_volume: the wall moves, with the others
          so set, to hold the box at the volume it has when the command is first given, their
          stresses kept equal to one another: each is STRESS_PA less a common offset, solved
          with the volume each step as a Lagrange multiplier)

   servo_force holds the total force STRESS_PA makes on the wall's area when given (a rigid plate
   under a constant load, whose area changes with the walls beside it); a restart keeps its
   force.

   A face may also carry a load that is not a contact's (set_face_loads: the pore pressure
   of a fix water/pressure or water/undrained, which sets it every step before this fix's
   post_force): the wall forces and stresses are then total (contacts + face load), so the
   servo holds the total stress; the face loads alone are their own block of the vector. A
   face load that is a pressure uniform over the box and falling with its volume (a sealed
   cell's water: dp/dV = -1/(V_p C_f), set_pressure_stiffness) couples the servoed faces: a face
   moving in by dx raises the load on every face. The servo counts it as each face's share of
   the servoed faces moving together, A_f (dp/dV) sum_g A_g over the servoed faces g, beside the
   contacts' stiffness.

   The contact sums of the last force evaluation (contact_force, contact_count,
   solid_contact_force) and servo_error are what fix equilibrium/check reads.

   Global vector (layout: oedometer_vector.h; fix_modify energy yes adds the wall energy
   to pe), all from the last force evaluation. */
#ifdef FIX_CLASS
#else

#ifndef FIX_WATER_FIX_OEDOMETER_H
#define FIX_WATER_FIX_OEDOMETER_H

#include "face_motion.h"
#include "fix.h"
#include "oedometer_vector.h"
#include "water_property.h"

namespace LAMMPS_NS {

class FixOedometer : public Fix {
 public:
  static constexpr int NWALL = 6;
  static constexpr int NVECTOR = OedometerVector::SIZE;

  FixOedometer(class LAMMPS *, int, char **);
  ~FixOedometer() override;
  int setmask() override;
  void init() override;
  void setup(int) override;
  void post_force(int) override;
  int modify_param(int, char **) override;
  double compute_scalar() override;
  double compute_vector(int) override;
  void write_restart(FILE *) override;
  void restart(char *) override;

  void activate();    // record the wall positions the water compression is measured from
  int is_activated() const { return activated; }
  const double *wall_positions() const { return position; }          // now (the next forces)
  const double *activation_positions() const { return position0; }   // at activate_water

  // The load on each face (N, outward on the wall, xlo xhi ylo yhi zlo zhi) that is not a
  // contact's, for the coming post_force; zero from init until set.
  void set_face_loads(const double *loads);
  // -dp/dV (Pa/m3) of a face load that is a pressure uniform over the box, counted in the
  // servo gain; zero from init until set.
  void set_pressure_stiffness(double dp_dv) { pressure_stiffness = dp_dv; }

  // The wall contacts of the last force evaluation, over all ranks: wall w's normal force
  // (solid + water springs, N) and number of contacts, and the solid springs' force summed
  // over every contact of every wall.
  double contact_force(int w) const { return force[w]; }
  double contact_count(int w) const { return ncontact[w]; }
  double solid_contact_force() const { return solid_force; }
  // The largest |stress - target| / target over the servoed walls (0 when none is).
  double servo_error() const;

  // Adds atom i's wall contacts to its water stress (Eq 36, xx yy zz ...), at the wall
  // positions of the last force evaluation.
  void add_water_stress(int i, double *stress) const;

  // The fix oedometer id_walls whose face loads the fix `loader` sets: an error unless it is
  // one and is defined after `loader` (post_force runs in definition order: the walls then
  // take the loads of the current step).
  static FixOedometer *loaded_by(LAMMPS *lmp, const Fix *loader, const char *id_walls);

 private:
  double position[NWALL], position0[NWALL];
  double measured[NWALL];    // wall positions the last forces were computed at
  FaceMotion face[NWALL];
  double cycle_time;         // time since the cyclic faces were set (s): their targets' clock
  double kept_volume;        // constant_volume: the box volume held (m3; 0 until set)
  double k_solid;    // solid ball-wall contact stiffness
  double kn_wall;    // > 0: water in series with the wall (Eq 18); 0: rigid wall
  double gain, vmax;
  int activated;
  WaterProperty water;
  double face_load[NWALL];        // set_face_loads
  double pressure_stiffness;      // set_pressure_stiffness

  // reduced over ranks each step
  double force[NWALL], ksum[NWALL], ncontact[NWALL];    // contacts only
  double energy, solid_force, speed_max;

  void contact_forces();
  bool wall_contact(int i, int w, const double *walls, double &gap, double &delta, double &kwc,
                    double &c) const;
  void servo_walls();
  void servo_coupled(double *out, double dt);
  void servo_constant_volume(double *out, double dt);
  double target(int w) const { return face[w].target(cycle_time, area(w, measured)); }
  double box_volume(const double *walls) const;
  double area(int, const double *) const;
  double total_force(int w) const { return force[w] + face_load[w]; }
  double stress(int w) const { return total_force(w) / area(w, measured); }
  int wall_index(const char *) const;
};

}    // namespace LAMMPS_NS

#endif
#endif
