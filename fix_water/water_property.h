/* Access to the per-atom water properties stored by
   `fix property/atom d_kw d2_x0 3 ghost yes`. */
#ifndef FIX_WATER_WATER_PROPERTY_H
#define FIX_WATER_WATER_PROPERTY_H

#include "pointers.h"

namespace LAMMPS_NS {

struct WaterProperty {
  double *kw = nullptr;     // water stiffness K_w per atom (N/m)
  double **x0 = nullptr;    // positions at water activation (m)

  // Looks both up; a missing one is a LAMMPS error naming the command to add.
  void find(class LAMMPS *lmp, const char *style);
  // Error (all ranks) on a negative or non-finite K_w, or K_w > 0 before activation.
  void check(class LAMMPS *lmp, const char *style, int activated);
};

// Eq 18: two water elements in series; zero when either side is dry.
inline double water_series(double kw_a, double kw_b)
{
  return (kw_a > 0.0 && kw_b > 0.0) ? kw_a * kw_b / (kw_a + kw_b) : 0.0;
}

}    // namespace LAMMPS_NS

#endif
