#include "adopt_contact_history.h"

#include "error.h"
#include "fix.h"
#include "modify.h"
#include "utils.h"

#include <cstring>
#include <string>

using namespace LAMMPS_NS;

namespace {
const std::string PLACEHOLDER = "NEIGH_HISTORY_HH_DUMMY";    // made by the pair_style command
const std::string HISTORY = "NEIGH_HISTORY_HH";

// Modify keeps the restart's fix IDs protected; a derived class may name them, and the
// member pointers it forms are typed on Modify, so they apply to the real object.
struct RestartInfo : Modify {
  static constexpr auto global_ids = &RestartInfo::id_restart_global;
  static constexpr auto global_styles = &RestartInfo::style_restart_global;
  static constexpr auto peratom_ids = &RestartInfo::id_restart_peratom;
  static constexpr auto peratom_styles = &RestartInfo::style_restart_peratom;
};

int rename(char **ids, char **styles, int n, const std::string &target)
{
  int renamed = 0;
  for (int i = 0; i < n; i++) {
    if (strcmp(styles[i], "NEIGH_HISTORY") != 0) continue;
    delete[] ids[i];
    ids[i] = utils::strdup(target);
    renamed++;
  }
  return renamed;
}
}    // namespace

void AdoptContactHistory::command(int narg, char ** /*arg*/)
{
  if (narg != 0) error->all(FLERR, "adopt_contact_history takes no arguments");
  std::string target;
  for (auto fix : modify->get_fix_list())
    if (utils::strmatch(fix->id, "^" + PLACEHOLDER)) {
      if (!target.empty()) error->all(FLERR, "adopt_contact_history: more than one granular history pair");
      target = HISTORY + std::string(fix->id).substr(PLACEHOLDER.size());
    }
  if (target.empty())
    error->all(FLERR, "adopt_contact_history: define the granular pair style (after read_restart) first");

  int global = rename(modify->*RestartInfo::global_ids, modify->*RestartInfo::global_styles,
                      modify->nfix_restart_global, target);
  int peratom = rename(modify->*RestartInfo::peratom_ids, modify->*RestartInfo::peratom_styles,
                       modify->nfix_restart_peratom, target);
  if (global > 1 || peratom > 1)
    error->all(FLERR, "adopt_contact_history: the restart holds more than one contact history");
  if (peratom == 0) error->warning(FLERR, "adopt_contact_history: the restart holds no contact history");
}
