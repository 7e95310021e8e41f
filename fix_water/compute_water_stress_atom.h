/* compute ID group water/stress/atom: per-atom water stress, the sum of Eq 36 without
   the (1-n)/V_m factor, over ball-ball contacts (the water law, evaluated here on the
   neighbour list of the water pair style in use, pair water or gran/hooke/history/water,
   so the force loop stays lean and no second list is built) and ball-wall contacts
   (fix oedometer). Six columns xx yy zz xy xz yz, compression positive (N m).
   The branch runs from the centre to the middle of the overlap (ball-ball) or to the
   wall plane. Sum it per layer with compute reduce/chunk. */
#ifdef COMPUTE_CLASS
#else

#ifndef FIX_WATER_COMPUTE_WATER_STRESS_ATOM_H
#define FIX_WATER_COMPUTE_WATER_STRESS_ATOM_H

#include "compute.h"
#include "water_property.h"

namespace LAMMPS_NS {

class ComputeWaterStressAtom : public Compute {
 public:
  ComputeWaterStressAtom(class LAMMPS *, int, char **);
  ~ComputeWaterStressAtom() override;
  void init() override;
  void compute_peratom() override;
  int pack_reverse_comm(int, int, double *) override;
  void unpack_reverse_comm(int, int *, double *) override;
  double memory_usage() override;

 private:
  int nmax;
  double **stress;
  class WaterPair *pair;
  class FixOedometer *walls;
  WaterProperty water;
};

}    // namespace LAMMPS_NS

#endif
#endif
