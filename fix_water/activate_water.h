/* activate_water: records the reference state the water compression is measured
   from (METHOD.md section 1): x0 = x for every atom, and the oedometer wall positions.
   Run it at the seated state, before K_w is set. */
#ifdef COMMAND_CLASS
#else

#ifndef FIX_WATER_ACTIVATE_WATER_H
#define FIX_WATER_ACTIVATE_WATER_H

#include "command.h"

namespace LAMMPS_NS {

class ActivateWater : public Command {
 public:
  ActivateWater(class LAMMPS *lmp) : Command(lmp) {}
  void command(int, char **) override;
};

}    // namespace LAMMPS_NS

#endif
#endif
