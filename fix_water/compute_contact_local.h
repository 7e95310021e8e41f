/* compute ID group contact/local: the contact network, one row per overlapping pair of
   spheres: atom IDs i and j, the solid normal force kn delta (N, from the fused pair
   gran/hooke/history/water; 0 under hybrid/overlay, whose granular style is not ours) and the
   water force K_w,c c (N, Eq 18; negative is suction). Read from the water pair's own
   neighbour list; each pair once over all ranks. For `dump local` (force chains in OVITO). */
#ifdef COMPUTE_CLASS
#else

#ifndef FIX_WATER_COMPUTE_CONTACT_LOCAL_H
#define FIX_WATER_COMPUTE_CONTACT_LOCAL_H

#include "compute.h"
#include "water_property.h"

namespace LAMMPS_NS {

class ComputeContactLocal : public Compute {
 public:
  ComputeContactLocal(class LAMMPS *, int, char **);
  ~ComputeContactLocal() override;
  void init() override;
  void compute_local() override;
  double memory_usage() override;

 private:
  static constexpr int NCOLUMN = 4;
  int nmax;
  double **contacts;
  class WaterPair *pair;
  WaterProperty water;

  int visit(bool store);    // counts (and stores) the group's overlapping pairs
};

}    // namespace LAMMPS_NS

#endif
#endif
