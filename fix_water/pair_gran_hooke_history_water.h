/* pair_style gran/hooke/history/water: the solid contact of LAMMPS's gran/hooke/history
   (Hookean normal spring kn*delta with viscous damping, tangential shear-history spring
   kt with the Coulomb limit xmu) and the water element of pair water (Eq 18 series of
   the per-atom d_kw, compression since activation from d2_x0) in one pass over one
   neighbour list: what `hybrid/overlay gran/hooke/history ... water` computes, at about
   the cost of the solid contact alone.
     pair_style gran/hooke/history/water Kn Kt gamma_n gamma_t xmu dampflag [limit_damping] [active]
     pair_coeff * *
   The Coulomb limit acts on the solid normal force only, as in the overlay. The shear
   history lives in fix CONTACT_HISTORY (fix_contact_history.h), which keeps it across
   migration and restarts. */
#ifdef PAIR_CLASS
#else

#ifndef FIX_WATER_PAIR_GRAN_HOOKE_HISTORY_WATER_H
#define FIX_WATER_PAIR_GRAN_HOOKE_HISTORY_WATER_H

#include "hooke_history_law.h"
#include "pair.h"
#include "water_pair.h"
#include "water_property.h"

#include <vector>

namespace LAMMPS_NS {

class PairGranHookeHistoryWater : public Pair, public WaterPair {
 public:
  PairGranHookeHistoryWater(class LAMMPS *);
  ~PairGranHookeHistoryWater() override;

  void compute(int, int) override;
  void settings(int, char **) override;
  void coeff(int, char **) override;
  void init_style() override;
  double init_one(int, int) override;

  void activate() override { activated = 1; }
  class NeighList *water_list() const override { return list; }
  double solid_normal_stiffness() const override { return solid.kn; }

 private:
  HookeHistoryLaw solid;
  WaterProperty water;
  int activated;
  double dt;
  int freeze_group_bit;
  std::vector<double> maxrad;    // per type
  class FixContactHistory *history;

};

}    // namespace LAMMPS_NS

#endif
#endif
