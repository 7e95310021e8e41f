/* What one face of fix oedometer does during a run (docs/plugin.md): fixed; servo-controlled to
   a total normal stress; moved at a set inward speed (a strain-controlled axial load); servoed
   to a target that cycles in time, mean + amplitude sin(2 pi t / period) (a stress-controlled
   cyclic load); servoed to a stress with the box's volume held (a constant-volume test:
   the faces' stresses then share one offset from their target, the equivalent pore pressure);
   or servoed to a total force (a rigid plate under a constant load, whose area changes with the
   walls beside it). */
#ifndef FIX_WATER_FACE_MOTION_H
#define FIX_WATER_FACE_MOTION_H

#include <cmath>

namespace LAMMPS_NS {

struct FaceMotion {
  enum Mode { FIXED = 0, SERVO = 1, RATE = 2, CYCLIC = 3, CONSTANT_VOLUME = 4, SERVO_FORCE = 5 };
  int mode = FIXED;
  double stress = 0.0;       // servo, constant volume: the total stress aimed at; cyclic: its mean (Pa)
  double speed = 0.0;        // rate: the inward speed (m/s; negative opens the box)
  double amplitude = 0.0;    // cyclic (Pa)
  double period = 0.0;       // cyclic (s)
  double force = 0.0;        // servo_force: the total force held (N)

  bool servoed() const { return mode == SERVO || mode == CYCLIC || mode == SERVO_FORCE; }

  // The servo's stress target at time t of the cycle (s), the face's area now `area_m2`.
  double target(double t, double area_m2) const
  {
    if (mode == SERVO_FORCE) return force / area_m2;
    return mode == CYCLIC ? stress + amplitude * sin(2.0 * M_PI * t / period) : stress;
  }
};

}    // namespace LAMMPS_NS

#endif
