# The water-element plugin, built either
# - against the PyPI `lammps` wheel (what `make plugin` does): -DLAMMPS_PY_DIR=<site-packages>/lammps
#   and CMAKE_CXX_COMPILER=<venv>/bin/mpicxx. The wheel's LAMMPSConfig.cmake points at a missing
#   lmp, so its include dir and liblammps.so are used directly; or
# - against a LAMMPS of your own (a cluster's build) that provides find_package(LAMMPS): leave
#   LAMMPS_PY_DIR empty and point CMAKE_PREFIX_PATH (or LAMMPS_DIR) at its installation, with
#   the MPI compiler wrapper that LAMMPS was built with.
cmake_minimum_required(VERSION 3.16)
project(fix_water LANGUAGES CXX)

set(LAMMPS_PY_DIR "" CACHE PATH "the lammps Python package directory of the wheel (empty: find_package(LAMMPS))")
set(LAMMPS_VERSION_STRING "" CACHE STRING
    "the LAMMPS version the plugin declares, as LAMMPS prints it (\"22 Jul 2025\"); empty: the wheel's, or the found package's")

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

add_library(fixwaterplugin MODULE
  plugin.cpp water_property.cpp pair_water.cpp fix_oedometer.cpp fix_water_pressure.cpp
  compute_water_stress_atom.cpp activate_water.cpp adopt_contact_history.cpp
  water_pair.cpp pair_gran_hooke_history_water.cpp fix_contact_history.cpp compute_contact_local.cpp
  fix_equilibrium_check.cpp fix_weight.cpp fix_water_undrained.cpp fix_water_field.cpp)
target_include_directories(fixwaterplugin PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})

# "2025.7.22.4" (a LAMMPS package version: year.month.day.update) -> "22 Jul 2025" (LAMMPS_VERSION,
# what a running LAMMPS compares a plugin's version with; it only logs a note on a mismatch)
function(lammps_version_string package_version out)
  set(${out} "" PARENT_SCOPE)
  if(package_version MATCHES "^([0-9][0-9][0-9][0-9])\\.0*([1-9][0-9]?)\\.0*([1-9][0-9]?)(\\.|$)")
    set(months Jan Feb Mar Apr May Jun Jul Aug Sep Oct Nov Dec)
    math(EXPR month "${CMAKE_MATCH_2} - 1")
    if(month LESS 12 AND CMAKE_MATCH_3 LESS 32)
      list(GET months ${month} name)
      set(${out} "${CMAKE_MATCH_3} ${name} ${CMAKE_MATCH_1}" PARENT_SCOPE)
    endif()
  endif()
endfunction()

if(LAMMPS_PY_DIR)
  if(NOT EXISTS "${LAMMPS_PY_DIR}/include/lammps/pair.h")
    message(FATAL_ERROR "LAMMPS_PY_DIR=${LAMMPS_PY_DIR} holds no include/lammps/pair.h")
  endif()
  target_include_directories(fixwaterplugin PRIVATE ${LAMMPS_PY_DIR}/include/lammps)
  target_link_libraries(fixwaterplugin PRIVATE ${LAMMPS_PY_DIR}/liblammps.so)
  set(version_string "22 Jul 2025")    # the pinned wheel's (requirements.txt)
  set(route "the wheel in ${LAMMPS_PY_DIR}")
else()
  find_package(LAMMPS CONFIG)
  if(NOT LAMMPS_FOUND OR NOT TARGET LAMMPS::lammps)
    message(FATAL_ERROR "No LAMMPS with a LAMMPSConfig.cmake found: give its installation prefix in "
      "CMAKE_PREFIX_PATH (or LAMMPS_DIR=<prefix>/lib/cmake/LAMMPS), or build against the PyPI wheel "
      "with -DLAMMPS_PY_DIR=<site-packages>/lammps (make plugin)")
  endif()
  target_link_libraries(fixwaterplugin PRIVATE LAMMPS::lammps)
  # An installed LAMMPS puts its headers in <prefix>/include/lammps and exports <prefix>/include;
  # the sources include them by bare name ("pair.h"), so the lammps/ subdirectory is added.
  get_target_property(lammps_include_dirs LAMMPS::lammps INTERFACE_INCLUDE_DIRECTORIES)
  set(lammps_headers "")
  foreach(dir IN LISTS lammps_include_dirs)
    if(EXISTS "${dir}/lammps/pair.h")
      set(lammps_headers "${dir}/lammps")
    elseif(EXISTS "${dir}/pair.h")
      set(lammps_headers "${dir}")
    endif()
  endforeach()
  if(NOT lammps_headers)
    message(FATAL_ERROR "LAMMPS::lammps (${LAMMPS_DIR}) exports no directory with pair.h or lammps/pair.h: "
      "${lammps_include_dirs}")
  endif()
  target_include_directories(fixwaterplugin PRIVATE ${lammps_headers})
  lammps_version_string("${LAMMPS_VERSION}" version_string)
  if(NOT version_string AND NOT LAMMPS_VERSION_STRING)
    message(WARNING "LAMMPS package version '${LAMMPS_VERSION}' is not year.month.day: the plugin declares "
      "version 'unknown' (LAMMPS then logs a note at load); set LAMMPS_VERSION_STRING to the version LAMMPS prints")
    set(version_string "unknown")
  endif()
  set(route "find_package(LAMMPS) ${LAMMPS_VERSION} in ${LAMMPS_DIR}, headers ${lammps_headers}")
endif()
if(LAMMPS_VERSION_STRING)
  set(version_string "${LAMMPS_VERSION_STRING}")
endif()
message(STATUS "fix_water: built against ${route}; plugin version \"${version_string}\"")

target_compile_definitions(fixwaterplugin PRIVATE LAMMPS_VERSION_STRING="${version_string}")
# -fno-math-errno: sqrt is one instruction (no errno branch), as in the wheel's liblammps
target_compile_options(fixwaterplugin PRIVATE -Wall -Wextra -Wno-unused-parameter -fno-math-errno)
set_target_properties(fixwaterplugin PROPERTIES PREFIX "")
