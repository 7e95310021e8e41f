/* adopt_contact_history: hands the tangential contact history stored in a restart file
   to the granular pair style defined after read_restart.

   GRANULAR names its history fix NEIGH_HISTORY_HH<n>, n counting pair instances in the
   process, so after `clear` the new instance never matches the stored ID and LAMMPS
   drops the history ("Unused restart file ... fix info"): every restore would let the
   frictional skeleton slip. pair gran/hooke/history/water keeps its history in a fix of
   fixed ID (CONTACT_HISTORY), which finds its restart data with no help; for it the
   command only hands over a history written by gran/hooke/history (the two per-atom
   layouts are the same), and the other way round, so a restart of either style restores
   into either. Use it after read_restart and pair_style, before any run. */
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
