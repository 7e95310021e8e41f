/* fix water/field: the pore-pressure field on a structured grid spanning the walls and
   stretching with them (docs/method.md s.12, docs/plugin.md).

     fix ID group water/field walls WALLS_ID cells NX NY NZ [degree 1|2] [average yes|no]
                                [weights local|uniform] [loads exact|consistent] [inset FACE R ...]
                                [centre x|y|z ...] [skin S]
     fix_modify ID pressure P_0 ... P_{n-1}    nodal pressures (Pa), node (a ny' + b) nz' + c
     fix_modify ID ramp N                      later pressure changes ramped over N steps (0: at once)
     fix_modify ID volumes reset               the nodes' volume changes (and work) from zero

   Per axis n + p clamped B-spline functions of degree p on box fractions (field_basis.h), the
   grid box the walls' positions, each moved inward by its inset (a drained face's boundary at
   the centres of the grains against it) and, along a centred axis, by half a layer: the nodes
   then sit at the centres of n + 1 equal layers between the walls (the layers of the finite-volume
   form, a drained face reached through its half layer). Beyond the grid, p extends constantly to
   the walls. With the nodal pressures p_i:
   - each grain g of the group feels F_g = -w_g sum_i p_i grad N_i(x_g), w_g the mixture volume
     it stands for (sum w_g = V_walls, the box between the walls: the grains carry the whole seepage force): uniform,
     V_g V_walls / sum V_g, or local (the default), each node's int N_i dV shared by the grains of
     its support in proportion to V_g <N_i>(x_g), set at each run's setup; with average yes the
     gradient is averaged over the cube of the grain's volume centred on it (exact for the
     tensor product: no jump when a grain crosses a cell face);
   - each wall feels the face load int_f p dA of the grid face beside it (set_face_loads of fix
     oedometer), with loads consistent plus what the grains' quadrature leaves of
     each grad N_i (field_faces.h: the field's net force on grains and walls then vanishes for
     every p; computed at each run's setup); the walls take it into their forces and servo;
   - each node i accumulates its pore-volume increase dV_i = -sum_g w_g grad N_i . dx_g (the
     transpose of the force) plus the faces' share sum_f u_f A_f int_f N_i / A_f, u_f the
     outward move of face f; the box's change is split per axis with the areas of the step's
     start and end in turn (dLx Ly Lz + Lx' dLy Lz + Lx' Ly' dLz), so sum_i dV_i is the grid's
     volume change exactly and the field's work on grains and faces is sum_i p_i dV_i.
   dx_g is dt v_g at post_force (velocity Verlet: the step's displacement); a run's setup adds
   the walls' last move of the run before (the servo moves them after their forces).
   With skin S > 0 each grain's operator (w_g and <grad N_i> at its place, on the grid box of the
   last renewal) is frozen until the grain moves S r_g from that place along an axis, or the grid's
   bounds move S r_min, or the nodal pressures change: the force is the frozen operator's (a ramp
   interpolates its forces at the ramp's two ends), and the frozen operator's transpose takes the
   grain's whole displacement since the freeze when it is renewed and at the run's end. Both
   identities hold for any S; S = 0 evaluates the operator at every step.
   Sums are local during a run and reduced over ranks at its end (post_run): no per-step
   communication. Define it after gravity and before the walls (checked at init).

   Global vector: field_vector.h. Per-atom vector (f_ID): the field p at each grain of the group
   (averaged over its cube with average yes; 0 elsewhere), computed at the end of each run for
   the dumps. The pressures, cells and degree are part of the restart file; the volume changes
   start from zero after a restart. */
#ifdef FIX_CLASS
#else

#ifndef FIX_WATER_FIX_WATER_FIELD_H
#define FIX_WATER_FIX_WATER_FIELD_H

#include "field_basis.h"
#include "field_faces.h"
#include "fix.h"

#include <vector>

namespace LAMMPS_NS {

class FixOedometer;

class FixWaterField : public Fix {
 public:
  FixWaterField(class LAMMPS *, int, char **);
  ~FixWaterField() override;
  int setmask() override;
  void init() override;
  void setup(int) override;
  void post_force(int) override;
  void post_run() override;
  int modify_param(int, char **) override;
  double memory_usage() override;
  double compute_vector(int) override;
  void write_restart(FILE *) override;
  void restart(char *) override;
  void grow_arrays(int) override;
  void copy_arrays(int, int, int) override;
  int pack_exchange(int, double *) override;
  int unpack_exchange(int, double *) override;

 private:
  char *id_walls;
  FixOedometer *walls;
  FieldAxis axis[3];
  int nfun[3], nnode;
  int average, consistent, local_weights;
  FieldFaces faces;
  double inset[6];               // each face's boundary inside its wall (m)
  double grain_volume_sum;       // sum V_g over the group (all ranks), set at setup
  double grains;
  std::vector<double> pressure;  // nodal p (Pa) the grains feel
  std::vector<double> target, ramp_start;    // a ramp's end and start
  int ramp_steps, ramp_done;
  std::vector<double> share;     // local weights: each node's mixture volume over its grains' V_g <N_i>
  std::vector<double> local;     // this rank's node sums since the reset, then work, net force (3)
  std::vector<double> total;     // their sums over ranks at the last post_run
  int centred[3];               // axes whose nodes sit at the centres of n + 1 layers
  double box[6], previous_walls[6];
  double face_load[6];
  bool have_previous;
  int nmax;
  double *grain_pressure;        // the per-atom vector
  double skin;                   // the freeze distance over the grain's radius (0: no freezing)
  double min_radius;             // over the group (all ranks), set at setup
  double **frozen;               // per grain: its place (3), w_g, F at ramp_start (3), F at target (3)
  static constexpr int FROZEN = 10;
  double frozen_box[6];          // the grid box the frozen operators were evaluated on
  bool frozen_valid;             // the frozen operators hold this run's grains
  bool renew;                    // the nodal pressures changed: every grain's forces anew

  void grain_pressures();

  void post_force_at(bool grains_moved);
  void grid_box(double *out) const;
  void correct_faces();
  bool grain_basis(int i, int *first, int *count, double (*val)[FieldAxis::MAXFUN],
                   double (*slope)[FieldAxis::MAXFUN]) const;
  bool grain_basis(const double *x, double r, const double *on_box, int *first, int *count,
                   double (*val)[FieldAxis::MAXFUN], double (*slope)[FieldAxis::MAXFUN]) const;
  void gradient(const std::vector<double> &p, const int *first, const int *count,
                double (*val)[FieldAxis::MAXFUN], double (*slope)[FieldAxis::MAXFUN], double *g) const;
  void add_transpose(double w, const double *dx, const int *first, const int *count,
                     double (*val)[FieldAxis::MAXFUN], double (*slope)[FieldAxis::MAXFUN]);
  int grains_every_step(bool moving, double *net, double &work);
  int grains_frozen(bool moving, double *net, double &work);
  bool freeze(int i);
  void thaw(int i);
  void thaw_all();
  double weight(int i, const int *first, const int *count, double (*val)[FieldAxis::MAXFUN]) const;
  void share_volumes();
  int node(int a, int b, int c) const { return (a * nfun[1] + b) * nfun[2] + c; }
};

}    // namespace LAMMPS_NS

#endif
#endif
