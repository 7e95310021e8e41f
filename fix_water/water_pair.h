/* What the pair styles that carry the water element (pair water, alone or under
   hybrid/overlay, and pair gran/hooke/history/water) show the rest of the plugin:
   activate_water declares the reference state recorded, and compute water/stress/atom
   reads the wet contacts from the pair's own neighbour list instead of building one. */
#ifndef FIX_WATER_WATER_PAIR_H
#define FIX_WATER_WATER_PAIR_H

namespace LAMMPS_NS {

class WaterPair {
 public:
  // From now on K_w may be set: x0 holds the reference positions.
  virtual void activate() = 0;
  // The pair's half neighbour list (of atom_style sphere atoms): every overlapping pair is
  // in it while the list is current, i.e. from the first run's setup on.
  virtual class NeighList *water_list() const = 0;
  // The solid contact's normal stiffness (Hooke, N/m), or 0 when another style carries it.
  virtual double solid_normal_stiffness() const { return 0.0; }

  // The water pair style in use, or nullptr.
  static WaterPair *lookup(class LAMMPS *lmp);
  // The water pair style in use; an error naming `caller` when there is none.
  static WaterPair *find(class LAMMPS *lmp, const char *caller);

  // A pair style's per-type-pair arrays (setflag cleared, cutsq), and their release: the same
  // for every pair style with one coefficient line `pair_coeff * *`.
  static void allocate_type_arrays(class Pair *pair, class LAMMPS *lmp);
  static void destroy_type_arrays(class Pair *pair, class LAMMPS *lmp);
  // pair_coeff I J with no coefficients: marks the type pairs set (an error naming `style`
  // for anything else).
  static void set_type_pairs(class Pair *pair, class LAMMPS *lmp, int narg, char **arg, const char *style);

 protected:
  ~WaterPair() = default;
};

}    // namespace LAMMPS_NS

#endif
