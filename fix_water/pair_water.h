/* pair_style water: the water element of Cui, Chan & Nouri (2017), a normal-only
   spring K_w,c * c between overlapping spheres, to be overlaid on pair granular:
     pair_style hybrid/overlay granular water
     pair_coeff * * water
   `pair_style ... water active` declares the reference x0 already recorded (a resumed run).
   K_w,c is Eq 18's series combination of the per-atom d_kw; c is the compression
   since activation, min(delta, |x0_i - x0_j| - |x_i - x_j|) (METHOD.md section 1). */
#ifdef PAIR_CLASS
#else

#ifndef FIX_WATER_PAIR_WATER_H
#define FIX_WATER_PAIR_WATER_H

#include "pair.h"
#include "water_property.h"

namespace LAMMPS_NS {

class PairWater : public Pair {
 public:
  PairWater(class LAMMPS *);
  ~PairWater() override;

  void compute(int, int) override;
  void settings(int, char **) override;
  void coeff(int, char **) override;
  void init_style() override;
  double init_one(int, int) override;
  int pack_reverse_comm(int, int, double *) override;
  void unpack_reverse_comm(int, int *, double *) override;
  double memory_usage() override;

  void activate() { activated = 1; }
  int is_activated() const { return activated; }

  // Per-atom water stress, sum over contacts of |x_c - x_p| F_w n n (Eq 36 without
  // (1-n)/V_m), compression positive, columns xx yy zz xy xz yz (N m).
  double **water_stress;

 private:
  WaterProperty water;
  int activated;
  int nmax;
  double cut_global;

  void allocate();
  void grow_stress();
};

}    // namespace LAMMPS_NS

#endif
#endif
