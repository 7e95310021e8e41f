# The water-element plugin, built against the `lammps` wheel (its LAMMPSConfig.cmake
# points at a missing lmp, so the include dir and liblammps.so are used directly).
# Configure with CMAKE_CXX_COMPILER=<venv>/bin/mpicxx and LAMMPS_PY_DIR=<site-packages>/lammps.
cmake_minimum_required(VERSION 3.16)
project(fix_water LANGUAGES CXX)

set(LAMMPS_PY_DIR "" CACHE PATH "the lammps Python package directory of the wheel")
set(LAMMPS_VERSION_STRING "22 Jul 2025" CACHE STRING "LAMMPS_VERSION of the wheel")
if(NOT EXISTS "${LAMMPS_PY_DIR}/include/lammps/pair.h")
  message(FATAL_ERROR "LAMMPS_PY_DIR=${LAMMPS_PY_DIR} holds no include/lammps/pair.h")
endif()

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

add_library(fixwaterplugin MODULE
  plugin.cpp water_property.cpp pair_water.cpp fix_oedometer.cpp fix_water_pressure.cpp
  compute_water_stress_atom.cpp activate_water.cpp adopt_contact_history.cpp
  water_pair.cpp pair_gran_hooke_history_water.cpp fix_contact_history.cpp compute_contact_local.cpp)
target_include_directories(fixwaterplugin PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${LAMMPS_PY_DIR}/include/lammps)
target_compile_definitions(fixwaterplugin PRIVATE LAMMPS_VERSION_STRING="${LAMMPS_VERSION_STRING}")
# -fno-math-errno: sqrt is one instruction (no errno branch), as in the wheel's liblammps
target_compile_options(fixwaterplugin PRIVATE -Wall -Wextra -Wno-unused-parameter -fno-math-errno)
target_link_libraries(fixwaterplugin PRIVATE ${LAMMPS_PY_DIR}/liblammps.so)
set_target_properties(fixwaterplugin PROPERTIES PREFIX "")
