#include "fix_contact_history.h"

#include "atom.h"
#include "comm.h"
#include "error.h"
#include "force.h"
#include "memory.h"
#include "neigh_list.h"
#include "pair.h"
#include "update.h"

#include <mpi.h>

using namespace LAMMPS_NS;
using namespace FixConst;

static constexpr int FIRST_WIDTH = 8;    // partners a row before the first widening

FixContactHistory::FixContactHistory(LAMMPS *lmp, int narg, char **arg) :
    Fix(lmp, narg, arg), pair(nullptr), nrow(0), width(0), npartner(nullptr), partner(nullptr),
    value(nullptr), nlocal_neigh(0), nall_neigh(0), have_slots(false)
{
  if (narg != 3) error->all(FLERR, "fix CONTACT_HISTORY takes no arguments");
  restart_peratom = 1;
  restart_global = 1;    // only for the write_restart() hook
  create_attribute = 1;
  maxexchange_dynamic = 1;
  resize(atom->nmax, FIRST_WIDTH);
  atom->add_callback(Atom::GROW);
  atom->add_callback(Atom::RESTART);
}

FixContactHistory::~FixContactHistory()
{
  atom->delete_callback(id, Atom::GROW);
  atom->delete_callback(id, Atom::RESTART);
  memory->destroy(npartner);
  memory->destroy(partner);
  memory->destroy(value);
}

int FixContactHistory::setmask()
{
  return PRE_EXCHANGE | MIN_PRE_EXCHANGE | POST_NEIGHBOR | MIN_POST_NEIGHBOR;
}

void FixContactHistory::init()
{
  if (!pair) error->all(FLERR, "fix CONTACT_HISTORY is made by pair_style gran/hooke/history/water only");
  if (!atom->tag_enable) error->all(FLERR, "the contact history needs atom IDs");
}

/* Partner lists -> slots, for the list just built: a neighbour keeps its shear when it
   is one of the atom's partners, else starts from zero. */
void FixContactHistory::post_neighbor()
{
  NeighList *list = pair->list;
  nlocal_neigh = atom->nlocal;
  nall_neigh = atom->nlocal + atom->nghost;
  size_t total = 0;
  for (int ii = 0; ii < list->inum; ii++) total += list->numneigh[list->ilist[ii]];
  slots.resize(NVALUE * total);
  first.resize(nlocal_neigh);

  tagint *tag = atom->tag;
  double *s = slots.data();
  for (int ii = 0; ii < list->inum; ii++) {
    int i = list->ilist[ii];
    const int *jlist = list->firstneigh[i];
    first[i] = s;
    for (int jj = 0; jj < list->numneigh[i]; jj++, s += NVALUE) {
      tagint jtag = tag[jlist[jj] & NEIGHMASK];
      int m = 0;
      while (m < npartner[i] && partner[i][m] != jtag) m++;
      for (int k = 0; k < NVALUE; k++) s[k] = m < npartner[i] ? value[i][NVALUE * m + k] : 0.0;
    }
  }
  have_slots = true;
}

/* Slots -> partner lists of the owned atoms, while the list and its ghosts are current. */
void FixContactHistory::store_partners()
{
  if (!have_slots) return;
  NeighList *list = pair->list;
  tagint *tag = atom->tag;
  int newton = force->newton_pair;
  int nrows = newton ? nall_neigh : nlocal_neigh;
  for (int i = 0; i < nrows; i++) npartner[i] = 0;

  for (int ii = 0; ii < list->inum; ii++) {
    int i = list->ilist[ii];
    const int *jlist = list->firstneigh[i];
    const double *s = first[i];
    for (int jj = 0; jj < list->numneigh[i]; jj++, s += NVALUE) {
      if (s[0] == 0.0 && s[1] == 0.0 && s[2] == 0.0) continue;
      int j = jlist[jj] & NEIGHMASK;
      add_partner(i, tag[j], s, 1.0);
      if (newton || j < nlocal_neigh) add_partner(j, tag[i], s, -1.0);
    }
  }
  if (newton) comm->reverse_comm_variable(this);    // ghosts' partners to their owners
  for (int i = nlocal_neigh; i < atom->nlocal; i++) npartner[i] = 0;    // atoms added since
}

/* A restart written during a run (the restart command) takes the slots' current state;
   one written between runs has it already (post_run). Nothing global to write. */
void FixContactHistory::write_restart(FILE *fp)
{
  if (update->whichflag) store_partners();
  if (comm->me == 0) {
    int size = 0;
    fwrite(&size, sizeof(int), 1, fp);
  }
}

void FixContactHistory::add_partner(int i, tagint tag, const double *v, double sign)
{
  if (npartner[i] == width) widen(width + 1);
  int m = npartner[i]++;
  partner[i][m] = tag;
  for (int k = 0; k < NVALUE; k++) value[i][NVALUE * m + k] = sign * v[k];
}

void FixContactHistory::widen(int n)
{
  if (n > width) resize(nrow, MAX(n, 2 * width));
}

void FixContactHistory::resize(int rows, int partners)
{
  int *count;
  tagint **tags;
  double **values;
  memory->create(count, rows, "contact_history:npartner");
  memory->create(tags, rows, partners, "contact_history:partner");
  memory->create(values, rows, NVALUE * partners, "contact_history:value");
  for (int i = 0; i < rows; i++) {
    count[i] = i < nrow ? npartner[i] : 0;
    for (int m = 0; m < count[i]; m++) {
      tags[i][m] = partner[i][m];
      for (int k = 0; k < NVALUE; k++) values[i][NVALUE * m + k] = value[i][NVALUE * m + k];
    }
  }
  memory->destroy(npartner);
  memory->destroy(partner);
  memory->destroy(value);
  npartner = count;
  partner = tags;
  value = values;
  nrow = rows;
  width = partners;
  maxexchange = 1 + (NVALUE + 1) * width;
}

void FixContactHistory::grow_arrays(int nmax)
{
  if (nmax > nrow) resize(nmax, width);
}

void FixContactHistory::copy_arrays(int i, int j, int /*delflag*/)
{
  npartner[j] = npartner[i];
  for (int m = 0; m < npartner[i]; m++) {
    partner[j][m] = partner[i][m];
    for (int k = 0; k < NVALUE; k++) value[j][NVALUE * m + k] = value[i][NVALUE * m + k];
  }
}

void FixContactHistory::set_arrays(int i)
{
  npartner[i] = 0;
}

// one atom's partners: count, then per partner its ID (as ubuf) and NVALUE values
static int pack_partners(int n, const tagint *tags, const double *values, double *buf)
{
  int m = 0;
  buf[m++] = n;
  for (int p = 0; p < n; p++) {
    buf[m++] = ubuf(tags[p]).d;
    for (int k = 0; k < FixContactHistory::NVALUE; k++) buf[m++] = values[FixContactHistory::NVALUE * p + k];
  }
  return m;
}

int FixContactHistory::pack_exchange(int i, double *buf)
{
  return pack_partners(npartner[i], partner[i], value[i], buf);
}

int FixContactHistory::unpack_exchange(int nlocal, double *buf)
{
  int n = static_cast<int>(buf[0]);
  widen(n);
  npartner[nlocal] = 0;
  int m = 1;
  for (int p = 0; p < n; p++, m += 1 + NVALUE) add_partner(nlocal, ubuf(buf[m]).i, &buf[m + 1], 1.0);
  return m;
}

int FixContactHistory::pack_restart(int i, double *buf)
{
  int m = 1 + pack_partners(npartner[i], partner[i], value[i], &buf[1]);
  buf[0] = m;    // the size leads, as every fix's restart record
  return m;
}

void FixContactHistory::unpack_restart(int nlocal, int nth)
{
  double *buf = atom->extra[nlocal];
  int m = 0;
  for (int k = 0; k < nth; k++) m += static_cast<int>(buf[m]);
  unpack_exchange(nlocal, &buf[m + 1]);
}

int FixContactHistory::size_restart(int nlocal)
{
  return 2 + (NVALUE + 1) * npartner[nlocal];
}

int FixContactHistory::maxsize_restart()
{
  int most = 0, most_all;
  for (int i = 0; i < atom->nlocal; i++) most = MAX(most, npartner[i]);
  MPI_Allreduce(&most, &most_all, 1, MPI_INT, MPI_MAX, world);
  return 2 + (NVALUE + 1) * most_all;
}

int FixContactHistory::pack_reverse_comm_size(int n, int first_atom)
{
  int m = 0;
  for (int i = first_atom; i < first_atom + n; i++) m += 1 + (NVALUE + 1) * npartner[i];
  return m;
}

int FixContactHistory::pack_reverse_comm(int n, int first_atom, double *buf)
{
  int m = 0;
  for (int i = first_atom; i < first_atom + n; i++) m += pack_partners(npartner[i], partner[i], value[i], &buf[m]);
  return m;
}

void FixContactHistory::unpack_reverse_comm(int n, int *list, double *buf)
{
  int m = 0;
  for (int i = 0; i < n; i++) {
    int count = static_cast<int>(buf[m++]);
    for (int p = 0; p < count; p++, m += 1 + NVALUE) add_partner(list[i], ubuf(buf[m]).i, &buf[m + 1], 1.0);
  }
}

double FixContactHistory::memory_usage()
{
  double bytes = (double) nrow * (sizeof(int) + width * (sizeof(tagint) + NVALUE * sizeof(double)));
  return bytes + slots.capacity() * sizeof(double) + first.capacity() * sizeof(double *);
}
