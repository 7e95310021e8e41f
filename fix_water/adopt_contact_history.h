/* adopt_contact_history: hands the tangential contact history stored in a restart file
   to the granular pair style defined after read_restart.

   GRANULAR names its history fix NEIGH_HISTORY_HH<n>, n counting pair instances in the
   process, so after `clear` the new instance never matches the stored ID and LAMMPS
   drops the history ("Unused restart file ... fix info"): every restore would let the
   frictional skeleton slip. Use it after read_restart and pair_style, before any run. */
#ifdef COMMAND_CLASS
#else

#ifndef FIX_WATER_ADOPT_CONTACT_HISTORY_H
#define FIX_WATER_ADOPT_CONTACT_HISTORY_H

#include "command.h"

namespace LAMMPS_NS {

class AdoptContactHistory : public Command {
 public:
  AdoptContactHistory(class LAMMPS *lmp) : Command(lmp) {}
  void command(int, char **) override;
};

}    // namespace LAMMPS_NS

#endif
#endif
