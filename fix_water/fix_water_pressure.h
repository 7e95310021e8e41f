/* fix water/pressure: the pore-pressure field of water.model = "pressure" (docs/method.md s.7).
   One pore pressure p_L per horizontal layer L (1 on top), N layers of equal thickness
   between the walls' activation positions (recorded by activate_water).

     fix ID group water/pressure walls WALLS_ID layers N
     fix_modify ID pressure P_1 ... P_N      (Pa, layer 1 on top; nonzero only after activate_water)

   Within a layer p is uniform and pushes on no grain. The jump across interface I (between
   layers I and I+1) is the body force A (p_I+1 - p_I) in +z, A the current area between
   the lateral walls, shared in proportion to grain volume by the grains of the group whose
   activation centre lies within one radius of the interface's activation plane:
   |z0 - z_I| <= r (the finite-volume form of -V_p/(1-n) dp/dz). Membership is a function
   of x0 and the activation walls only: set at each run's setup, the same every time, and
   never changed during a run. An interface's current position is its activation plane plus
   the volume-weighted mean z - z0 of its band.

   The field reads the geometry of the fix oedometer WALLS_ID (positions now and at
   activation) and sets the walls' face loads (wall_load, FixOedometer::set_face_loads) at the
   end of each post_force; the walls add them to their forces, stresses and servo and know
   nothing else of the field. Define this fix after gravity and before the walls (checked at
   init): the walls then take the loads of the current step, and the body forces are in f
   before the equilibrium check reads it.

   Global vector (3N entries, from the last force evaluation; while every pressure is zero the
   interfaces are measured at the setup and the end of each run only, the field then pushing on
   no grain and loading no wall):
     1 .. N+1     layer boundaries (m), top wall first: zhi, interfaces 1 .. N-1, zlo
     N+2 .. 2N    number of grains in each interface band (1 .. N-1)
     2N+1 .. 3N   layer pressures p_1 .. p_N (Pa)
   Before activation the interfaces are the equal-depth planes between the current walls and
   the bands are empty. The pressures are part of the restart file. */
#ifdef FIX_CLASS
#else

#ifndef FIX_WATER_FIX_WATER_PRESSURE_H
#define FIX_WATER_FIX_WATER_PRESSURE_H

#include "fix.h"
#include "water_property.h"

#include <vector>

namespace LAMMPS_NS {

class FixOedometer;

class FixWaterPressure : public Fix {
 public:
  FixWaterPressure(class LAMMPS *, int, char **);
  ~FixWaterPressure() override;
  int setmask() override;
  void init() override;
  void setup(int) override;
  void post_force(int) override;
  void post_run() override;
  int modify_param(int, char **) override;
  double compute_vector(int) override;
  void write_restart(FILE *) override;
  void restart(char *) override;

 private:
  // Normal force (N, outward on the wall) of the water on wall w (xlo xhi ylo yhi zlo zhi)
  // with the walls at positions walls[6]: zhi p_1 A, zlo p_N A, a lateral wall the sum over
  // layers of p_L times its width times the layer's thickness, from the layer boundaries of
  // the last post_force.
  double wall_load(int w, const double *walls) const;

  char *id_walls;
  FixOedometer *walls;
  int nlayer;
  int banded;                        // 1 once the bands are set (the water is activated)
  std::vector<double> pressure;      // p_L, top layer first (Pa)
  std::vector<double> plane;         // interface planes at activation, top one first (m)
  std::vector<double> band_volume;   // grain volume of each band, over all ranks (m3)
  std::vector<double> band_count;    // grains in each band, over all ranks
  std::vector<double> boundary;      // N+1 current layer boundaries, top wall first (m)
  std::vector<double> local_sum;     // per-rank band sums of V (z - z0)
  std::vector<double> band_shift;    // their sums over all ranks
  WaterProperty water;

  void set_bands();
  bool acts() const;
  void measure_interfaces(bool push);
  bool in_band(int i, int interface) const;
  void refuse_before_activation(const std::vector<double> &p, int activated) const;
  void push_face_loads();
};

}    // namespace LAMMPS_NS

#endif
#endif
