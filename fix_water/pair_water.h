/* pair_style water: the water element of Cui, Chan & Nouri (2017), a normal-only
   spring K_w,c * c between overlapping spheres, to be overlaid on pair granular:
     pair_style hybrid/overlay granular water
     pair_coeff * * water
   `pair_style ... water active` declares the reference x0 already recorded (a resumed run).
   K_w,c is Eq 18's series combination of the per-atom d_kw; c is the compression
   since activation, min(delta, |x0_i - x0_j| - |x_i - x_j|) (docs/method.md section 1). */
#ifdef PAIR_CLASS
#else

#ifndef FIX_WATER_PAIR_WATER_H
#define FIX_WATER_PAIR_WATER_H

#include "pair.h"
#include "water_pair.h"
#include "water_property.h"

namespace LAMMPS_NS {

class PairWater : public Pair, public WaterPair {
 public:
  PairWater(class LAMMPS *);
  ~PairWater() override;

  void compute(int, int) override;
  void settings(int, char **) override;
  void coeff(int, char **) override;
  void init_style() override;
  double init_one(int, int) override;

  void activate() override { activated = 1; }
  class NeighList *water_list() const override { return list; }

 private:
  WaterProperty water;
  int activated;
  double cut_global;

};

}    // namespace LAMMPS_NS

#endif
#endif
