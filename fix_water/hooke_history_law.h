/* The solid contact law of LAMMPS's pair gran/hooke/history, term by term in its order
   of operations, so a pair style using it gives that style's forces to the last bit:
   normal Hookean spring with viscous damping, tangential shear-history spring with
   viscous damping and the Coulomb limit (the shear displacement rotated into the tangent
   plane each step and rescaled at the limit). */
#ifndef FIX_WATER_HOOKE_HISTORY_LAW_H
#define FIX_WATER_HOOKE_HISTORY_LAW_H

#include <cmath>

namespace LAMMPS_NS {

struct HookeHistoryLaw {
  double kn = 0.0, kt = 0.0;            // normal and tangential stiffness
  double gamman = 0.0, gammat = 0.0;    // damping (of the relative velocity, per meff)
  double xmu = 0.0;                     // Coulomb friction coefficient
  int limit_damping = 0;                // 1: no attractive normal force from damping

  // Whether the effective mass enters at all: with no damping, meff only multiplies zeros.
  bool damped() const { return gamman != 0.0 || gammat != 0.0; }

  // One overlapping pair: del = x_i - x_j at distance r (rsq = r^2), vr = v_i - v_j,
  // wr = (rad_i omega_i + rad_j omega_j) / r, meff the effective mass (any value when
  // not damped()). Advances and
  // rotates the shear displacement when `update` (not during setup). Returns the normal
  // force over r (ccel); fs the tangential force on i.
  double contact(const double *del, double rsq, double r, double radsum, const double *vr,
                 const double *wr, double meff, double dt, int update, double *shear, double *fs) const
  {
    double rinv = 1.0 / r;
    double rsqinv = 1.0 / rsq;
    double vnnr = vr[0] * del[0] + vr[1] * del[1] + vr[2] * del[2];
    double vt[3] = {vr[0] - del[0] * vnnr * rsqinv, vr[1] - del[1] * vnnr * rsqinv,
                    vr[2] - del[2] * vnnr * rsqinv};

    double damp = meff * gamman * vnnr * rsqinv;
    double ccel = kn * (radsum - r) * rinv - damp;
    if (limit_damping && ccel < 0.0) ccel = 0.0;

    // tangential relative velocity at the contact point
    double vtr[3] = {vt[0] - (del[2] * wr[1] - del[1] * wr[2]), vt[1] - (del[0] * wr[2] - del[2] * wr[0]),
                     vt[2] - (del[1] * wr[0] - del[0] * wr[1])};
    if (update)
      for (int k = 0; k < 3; k++) shear[k] += vtr[k] * dt;
    // |shear| before the rotation, only ever compared with zero: its square will do
    double shrsq = shear[0] * shear[0] + shear[1] * shear[1] + shear[2] * shear[2];
    double rsht = (shear[0] * del[0] + shear[1] * del[1] + shear[2] * del[2]) * rsqinv;
    if (update)
      for (int k = 0; k < 3; k++) shear[k] -= rsht * del[k];

    for (int k = 0; k < 3; k++) fs[k] = -(kt * shear[k] + meff * gammat * vtr[k]);
    double fssq = fs[0] * fs[0] + fs[1] * fs[1] + fs[2] * fs[2];
    double fn = xmu * fabs(ccel * r);
    // |fs| > fn decided as the original does (with the root), but the root taken only
    // near the limit: |fs| > fn needs |fs|^2 > 0.99 fn^2 whatever the rounding
    if (fssq > 0.99 * fn * fn && sqrt(fssq) > fn) {    // sliding: cut back to the Coulomb limit
      double fsmag = sqrt(fssq);
      if (shrsq != 0.0) {
        for (int k = 0; k < 3; k++) {
          double viscous = meff * gammat * vtr[k] / kt;
          shear[k] = (fn / fsmag) * (shear[k] + viscous) - viscous;
          fs[k] *= fn / fsmag;
        }
      } else {
        fs[0] = fs[1] = fs[2] = 0.0;
      }
    }
    return ccel;
  }
};

}    // namespace LAMMPS_NS

#endif
