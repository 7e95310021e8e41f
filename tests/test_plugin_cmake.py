"""fix_water/CMakeLists.txt without LAMMPS_PY_DIR: find_package(LAMMPS) and LAMMPS::lammps, as
against a cluster's own LAMMPS. The wheel's LAMMPSConfig.cmake points at a missing lmp, so a
stub package stands in: an IMPORTED LAMMPS::lammps on the wheel's liblammps.so and headers,
with a package version as LAMMPS's own LAMMPSConfigVersion.cmake gives it (year.month.day.update)."""
import importlib.util
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = pytest.mark.slow  # a compiler run (the build test: ~10 s)

ROOT = Path(__file__).resolve().parent.parent
BIN = Path(sys.executable).parent
WHEEL = Path(importlib.util.find_spec("lammps").submodule_search_locations[0])
# only the given prefix: no LAMMPS the machine may have (make then needs naming)
ONLY_THE_PREFIX = ["-DCMAKE_FIND_USE_SYSTEM_ENVIRONMENT_PATH=OFF", "-DCMAKE_FIND_USE_CMAKE_SYSTEM_PATH=OFF",
                   "-DCMAKE_FIND_USE_PACKAGE_REGISTRY=OFF", f"-DCMAKE_MAKE_PROGRAM={shutil.which('make')}"]


def stub_lammps(prefix: Path, version: str, include: Path) -> Path:
    """<prefix>/lib/cmake/LAMMPS: LAMMPSConfig.cmake and LAMMPSConfigVersion.cmake."""
    d = prefix / "lib" / "cmake" / "LAMMPS"
    d.mkdir(parents=True)
    (d / "LAMMPSConfig.cmake").write_text(f"""
if(NOT TARGET LAMMPS::lammps)
  add_library(LAMMPS::lammps SHARED IMPORTED)
  set_target_properties(LAMMPS::lammps PROPERTIES
    IMPORTED_LOCATION "{WHEEL / 'liblammps.so'}"
    INTERFACE_INCLUDE_DIRECTORIES "{include}"
    INTERFACE_COMPILE_DEFINITIONS "LAMMPS_SMALLBIG")
endif()
""")
    (d / "LAMMPSConfigVersion.cmake").write_text(f'set(PACKAGE_VERSION "{version}")\n'
                                                  "set(PACKAGE_VERSION_COMPATIBLE TRUE)\n")
    return prefix


def configure(build: Path, prefix: Path | None, *extra: str) -> subprocess.CompletedProcess:
    args = ["cmake", "-S", str(ROOT / "fix_water"), "-B", str(build), f"-DCMAKE_CXX_COMPILER={BIN / 'mpicxx'}", *extra]
    if prefix is not None:
        args.append(f"-DCMAKE_PREFIX_PATH={prefix}")
    return subprocess.run(args, capture_output=True, text=True, timeout=300)


def flags(build: Path, name: str) -> str:
    """CXX_DEFINES or CXX_INCLUDES as CMake generated them for the plugin."""
    text = (build / "CMakeFiles" / "fixwaterplugin.dir" / "flags.make").read_text()
    return re.search(rf"^{name} = (.*)$", text, re.M).group(1)


def include_dirs(build: Path) -> list[Path]:
    """The plugin's header search path (-I or -isystem)."""
    return [Path(d) for d in re.findall(r"(?:-I|-isystem )(\S+)", flags(build, "CXX_INCLUDES"))]


def declared_version(build: Path) -> str:
    """The LAMMPS_VERSION_STRING the plugin is compiled with (quoted as CMake quotes it)."""
    value = re.search(r"-DLAMMPS_VERSION_STRING=(.*?) -D", flags(build, "CXX_DEFINES")).group(1)
    return value.replace("\\", "").strip('"')


def run_example(plugin: Path, cwd: Path) -> str:
    env = {k: v for k, v in os.environ.items() if k != "LAMMPS_PLUGIN_PATH"}
    r = subprocess.run([str(BIN / "lmp"), "-in", str(ROOT / "examples" / "undrained.lmp"), "-log", "none",
                        "-nocite", "-var", "plugin", str(plugin)], cwd=cwd, env=env, capture_output=True,
                       text=True, timeout=300)
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
    return r.stdout


def printed(stdout: str, key: str) -> float:
    return float(re.search(rf"^\s+{key}\s+=\s+(\S+)\s*$", stdout, re.M).group(1))


def test_find_package_build_loads_and_runs_the_example(tmp_path):
    """The installed layout: LAMMPS::lammps exports <prefix>/include, the headers are in its
    lammps/ subdirectory (as the wheel's own LAMMPS_Targets.cmake has it). The version comes
    from the package: 2025.7.22.4 is LAMMPS 22 Jul 2025, so LAMMPS logs no version note."""
    prefix = stub_lammps(tmp_path / "stub", "2025.7.22.4", WHEEL / "include")
    build = tmp_path / "build"
    r = configure(build, prefix)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "find_package(LAMMPS) 2025.7.22.4" in r.stdout and 'plugin version "22 Jul 2025"' in r.stdout
    assert WHEEL / "include" / "lammps" in include_dirs(build)
    assert declared_version(build) == "22 Jul 2025"
    b = subprocess.run(["cmake", "--build", str(build), "-j2"], capture_output=True, text=True, timeout=900)
    assert b.returncode == 0, b.stdout[-5000:] + b.stderr[-5000:]
    plugin = build / "fixwaterplugin.so"

    stdout = run_example(plugin, tmp_path)
    assert "Loading plugin: six servo-controlled oedometer walls" in stdout  # fix oedometer registered
    assert "compiled for LAMMPS version" not in stdout
    # the same sources as the wheel route's build: the same equilibrium
    wheel = run_example(ROOT / "build" / "fixwaterplugin.so", tmp_path)
    for key in ("share", "settlement_m", "increment_pa"):
        assert printed(stdout, key) == pytest.approx(printed(wheel, key), rel=1e-6)


def test_headers_exported_directly(tmp_path):
    """A package that exports the header directory itself (include/lammps) works as well."""
    build = tmp_path / "build"
    r = configure(build, stub_lammps(tmp_path / "stub", "2025.7.22.4", WHEEL / "include" / "lammps"))
    assert r.returncode == 0, r.stdout + r.stderr
    assert WHEEL / "include" / "lammps" in include_dirs(build)


@pytest.mark.parametrize("version, extra, declared", [
    ("2024.8.29.1", [], "29 Aug 2024"),
    ("2023.2.2", [], "2 Feb 2023"),
    ("2024.8.29.1", ["-DLAMMPS_VERSION_STRING=4 Feb 2025"], "4 Feb 2025"),  # the user's wins
])
def test_plugin_version_from_the_package(tmp_path, version, extra, declared):
    build = tmp_path / "build"
    r = configure(build, stub_lammps(tmp_path / "stub", version, WHEEL / "include"), *extra)
    assert r.returncode == 0, r.stdout + r.stderr
    assert declared_version(build) == declared


def test_unreadable_package_version_warns(tmp_path):
    build = tmp_path / "build"
    r = configure(build, stub_lammps(tmp_path / "stub", "develop", WHEEL / "include"))
    assert r.returncode == 0, r.stdout + r.stderr
    assert "is not year.month.day" in r.stderr
    assert declared_version(build) == "unknown"


def test_no_lammps_found_says_how_to_point_at_one(tmp_path):
    (tmp_path / "empty").mkdir()
    r = configure(tmp_path / "build", tmp_path / "empty", *ONLY_THE_PREFIX)
    assert r.returncode != 0
    assert "No LAMMPS with a LAMMPSConfig.cmake found" in r.stderr and "LAMMPS_PY_DIR" in r.stderr
