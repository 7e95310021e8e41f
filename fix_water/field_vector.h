/* The global vector of fix water/field: the one definition of its layout, 1-based as LAMMPS
   numbers a fix vector (f_ID[n]). A fixed block, then one entry per node (the nodes' pore-volume
   changes). porewater/engine.py reads the `NAME = value,` lines of this enum. */
#ifndef FIX_WATER_FIELD_VECTOR_H
#define FIX_WATER_FIELD_VECTOR_H

namespace LAMMPS_NS {
namespace FieldVector {
enum : int {
  BOX = 1,             // 6 grid bounds (m): the walls, each moved inward by its inset
  FACE_LOAD = 7,       // 6 face loads int_f p dA (N), pushing each wall outward, xlo xhi ylo yhi zlo zhi
  WORK = 13,           // the field's work on grains and faces since the last reset (J)
  NET_FORCE = 14,      // 3 components of the field's net force on the grains at the last step (N)
  WEIGHT_SUM = 17,     // sum of the grains' weights w_g (m3): the walls' box, where the field extends
  GRAINS = 18,         // grains the field acts on
  RAMPING = 19,        // 1 while a pressure change is being ramped in (fix_modify ramp), else 0
  RENEWALS = 20,       // grains' operators evaluated anew since the last reset (every grain at every step with skin 0)
  SIZE = 20,           // the fixed block; entry SIZE + 1 + i is node i's volume change
};
}    // namespace FieldVector
}    // namespace LAMMPS_NS

#endif
