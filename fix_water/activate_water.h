/* activate_water: records the reference state the water compression is measured
   from (docs/method.md section 1): x0 = x for every atom, and the oedometer wall positions.
   Run it at the seated state, before K_w or a layer pressure is set. The bands of a fix
   water/pressure follow from these at the next run's setup (docs/method.md section 7). */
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
