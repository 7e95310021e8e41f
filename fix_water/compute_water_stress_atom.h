/* compute ID group water/stress/atom: per-atom water stress, the sum of Eq 36 without
   the (1-n)/V_m factor, over ball-ball (pair water) and ball-wall (fix oedometer)
   contacts. Six columns xx yy zz xy xz yz, compression positive (N m). Sum it per
   layer with compute reduce/chunk. */
#ifdef COMPUTE_CLASS
#else

#ifndef FIX_WATER_COMPUTE_WATER_STRESS_ATOM_H
#define FIX_WATER_COMPUTE_WATER_STRESS_ATOM_H

#include "compute.h"

namespace LAMMPS_NS {

class ComputeWaterStressAtom : public Compute {
 public:
  ComputeWaterStressAtom(class LAMMPS *, int, char **);
  ~ComputeWaterStressAtom() override;
  void init() override;
  void compute_peratom() override;
  double memory_usage() override;

 private:
  int nmax;
  double **stress;
  class PairWater *pair;
  class FixOedometer *walls;
};

}    // namespace LAMMPS_NS

#endif
#endif
