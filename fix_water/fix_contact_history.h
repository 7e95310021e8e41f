/* fix CONTACT_HISTORY: the tangential contact history (the shear displacement, 3 values)
   of pair gran/hooke/history/water, which creates it with the fixed ID CONTACT_HISTORY
   (not a per-process instance number), so a restart file's history finds the pair's
   fix again after clear / read_restart / pair_style with no help.

   Two stores, as LAMMPS's neighbour history: during a run the shear lives in slots
   parallel to the pair's neighbour list (3 per neighbour, list order); before atoms
   migrate (pre_exchange), at the end of a run and when a restart is written mid-run, it
   moves to per-atom partner lists (the partner's ID and the shear from the atom's side,
   del = x_atom - x_partner, so -shear for the other atom), which migrate with the atoms
   and are written to restart files; after the list is rebuilt (post_neighbor) they go
   back into the slots. A zero shear is no history: only nonzero ones are stored. With
   newton on, a ghost's partners are sent back to its owner (reverse communication).

   The per-atom layout is that of LAMMPS's NEIGH_HISTORY with 3 values (count, then ID
   and 3 values per partner), so adopt_contact_history can hand one's restart data to
   the other. */
#ifdef FIX_CLASS
#else

#ifndef FIX_WATER_FIX_CONTACT_HISTORY_H
#define FIX_WATER_FIX_CONTACT_HISTORY_H

#include "fix.h"

#include <vector>

namespace LAMMPS_NS {

class FixContactHistory : public Fix {
 public:
  static constexpr const char *ID = "CONTACT_HISTORY";
  static constexpr int NVALUE = 3;    // the shear displacement's components

  FixContactHistory(class LAMMPS *, int, char **);
  ~FixContactHistory() override;
  int setmask() override;
  void init() override;
  void setup_post_neighbor() override { post_neighbor(); }
  void post_neighbor() override;
  void min_post_neighbor() override { post_neighbor(); }
  void pre_exchange() override { store_partners(); }
  void min_pre_exchange() override { store_partners(); }
  void post_run() override { store_partners(); }
  void write_restart(FILE *) override;

  void grow_arrays(int) override;
  void copy_arrays(int, int, int) override;
  void set_arrays(int) override;
  int pack_exchange(int, double *) override;
  int unpack_exchange(int, double *) override;
  int pack_restart(int, double *) override;
  void unpack_restart(int, int) override;
  int size_restart(int) override;
  int maxsize_restart() override;
  int pack_reverse_comm_size(int, int) override;
  int pack_reverse_comm(int, int, double *) override;
  void unpack_reverse_comm(int, int *, double *) override;
  double memory_usage() override;

  // The pair whose neighbour list the slots follow (its `list`).
  void attach(class Pair *owner) { pair = owner; }
  // firstshear()[i]: the slots of local atom i, NVALUE per neighbour of i in the list.
  double *const *firstshear() const { return first.data(); }

 private:
  class Pair *pair;
  int nrow, width;      // per-atom arrays: rows (atom->nmax), partners a row
  int *npartner;        // partners of each atom
  tagint **partner;     // their IDs
  double **value;       // NVALUE per partner
  int nlocal_neigh, nall_neigh;    // atom counts when the list was built
  bool have_slots;                 // the slots follow the list (a run has set up)
  std::vector<double> slots;       // NVALUE per list entry
  std::vector<double *> first;     // per local atom: its first slot

  void store_partners();
  void add_partner(int i, tagint tag, const double *v, double sign);
  void widen(int n);
  void resize(int rows, int partners);
};

}    // namespace LAMMPS_NS

#endif
#endif
