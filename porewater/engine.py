"""One LAMMPS instance: libmpi preload, plugin load, deck fragments from templates,
per-atom K_w through lmp.numpy, and runs to verified equilibrium (fix halt)."""
from __future__ import annotations

import ctypes
import os
import re
import sys
from pathlib import Path

import numpy as np

from postproc.geometry import WALLS

ROOT = Path(__file__).resolve().parent.parent
TEMPLATES = ROOT / "decks" / "templates"
PLUGIN = Path(os.environ.get("POREWATER_PLUGIN", ROOT / "build" / "fixwaterplugin.so"))


def _vector_layout(header: str) -> dict[str, int]:
    """A fix's global vector, 1-based as LAMMPS numbers it: the `NAME = value` lines of
    fix_water/HEADER, its one definition."""
    text = (ROOT / "fix_water" / header).read_text()
    layout = {name: int(value) for name, value in re.findall(r"^\s*([A-Z_]+)\s*=\s*(\d+),?", text, re.M)}
    if "SIZE" not in layout:
        raise ImportError(f"fix_water/{header}: no SIZE entry in the vector layout")
    return layout


VECTOR = _vector_layout("oedometer_vector.h")  # fix walls (oedometer)
CRITERION = _vector_layout("equilibrium_vector.h")  # fix criterion (equilibrium/check)
UNDRAINED = _vector_layout("undrained_vector.h")  # fix cell (water/undrained)
# deck fragments name single entries, e.g. f_walls[{VECTOR[STRESS_zhi]}]
_VECTOR_ENTRIES = {**VECTOR, **{f"{block}_{wall}": VECTOR[block] + k for block in ("POSITION", "FORCE", "STRESS", "WATER_FORCE")
                                for k, wall in enumerate(WALLS)}}


class EngineError(RuntimeError):
    """A LAMMPS error, named with the deck line or phase that caused it."""


class EquilibriumError(EngineError):
    """A stage hit its step cap without reaching verified equilibrium."""


class InstabilityError(EngineError):
    """The run blew up (non-finite state)."""


def _one_line(exc: Exception) -> str:
    """A LAMMPS error message on one line."""
    return " ".join(str(exc).split())


_MPI = None  # libmpi, loaded once (preload_mpi)
MPI_COMM_WORLD = 0x44000000  # MPICH's ABI: the handle of MPI_COMM_WORLD (mpi.h)


def preload_mpi() -> None:
    """The lammps wheel links libmpi.so.12 from the mpich wheel in the venv's lib/."""
    global _MPI
    if _MPI is not None:
        return
    for prefix in (sys.prefix, Path(sys.executable).resolve().parent.parent):
        lib = Path(prefix) / "lib" / "libmpi.so.12"
        if lib.exists():
            _MPI = ctypes.CDLL(str(lib), mode=ctypes.RTLD_GLOBAL)
            return
    raise EngineError("libmpi.so.12 not found in the virtual environment: install the mpich wheel")


_LAMMPS_LIB = None  # the library handle, for finalize_mpi


def finalize_mpi() -> None:
    """MPI_Finalize on every rank at a clean exit. A rank that exits without it can make
    mpirun (hydra) kill the ranks still shutting down (exit status 9 after a finished run).
    Not called after an error: hydra then takes the other ranks down, as it should."""
    if _LAMMPS_LIB is not None:
        _LAMMPS_LIB.lammps_mpi_finalize()


def render(name: str, **params) -> list[str]:
    """A deck fragment decks/templates/NAME.lmp with {param} fields filled; {VECTOR[NAME]}
    (or {VECTOR[BLOCK_wall]}) is an index of fix oedometer's vector, {CRITERION[NAME]} one of
    fix equilibrium/check's."""
    text = (TEMPLATES / f"{name}.lmp").read_text()
    lines = []
    for raw in text.format_map({"VECTOR": _VECTOR_ENTRIES, "CRITERION": CRITERION, **params}).splitlines():
        line = raw.split("#", 1)[0].strip()
        if line:
            lines.append(line)
    return lines


class Engine:
    def __init__(self, log_file: str | os.PathLike | None = None):
        preload_mpi()
        from lammps import lammps

        args = ["-log", str(log_file) if log_file else "none", "-screen", "none", "-nocite"]
        self.lmp = lammps(cmdargs=args)
        global _LAMMPS_LIB
        _LAMMPS_LIB = self.lmp.lib
        self.rank = self.lmp.extract_setting("world_rank")
        self.nprocs = self.lmp.extract_setting("world_size")
        self.phase = "start"
        if not PLUGIN.exists():
            raise EngineError(f"plugin {PLUGIN} is not built: run `make plugin`")
        self.command(f"plugin load {PLUGIN}")

    def barrier(self) -> None:
        """Wait for every rank: rank 0 may still be writing files, and a rank that exits first
        takes the others down with it. MPI_Barrier itself, so it needs no atoms (a run resumed
        whole from its records has restored none)."""
        if _MPI.MPI_Barrier(ctypes.c_int(MPI_COMM_WORLD)) != 0:
            raise EngineError(f"[{self.phase}] MPI_Barrier failed")

    def close(self) -> None:
        self.lmp.close()

    # --- commands -------------------------------------------------------------------
    def command(self, *lines: str) -> None:
        for line in lines:
            try:
                self.lmp.command(line)
            except Exception as exc:  # lammps raises its own exception types
                raise EngineError(f"[{self.phase}] LAMMPS rejected `{line}`: {_one_line(exc)}") from None

    def fragment(self, name: str, **params) -> None:
        self.command(*render(name, **params))

    # --- state ----------------------------------------------------------------------
    @property
    def step(self) -> int:
        return int(self.lmp.extract_global("ntimestep"))

    def atoms(self, name: str) -> np.ndarray:
        """Per-atom array of the local atoms (writable view)."""
        array = self.lmp.numpy.extract_atom(name)
        if array is None:
            raise EngineError(f"[{self.phase}] no per-atom property {name}")
        return array[: self.lmp.extract_global("nlocal")]

    def gather(self, name: str, count: int, integer: bool = False) -> np.ndarray:
        """All atoms' values ordered by atom ID (collective under MPI)."""
        data = self.lmp.gather_atoms(name, 0 if integer else 1, count)
        array = np.ctypeslib.as_array(data).copy()
        return array.reshape(-1, count) if count > 1 else array

    def walls(self) -> dict[str, np.ndarray]:
        """Wall positions (m), normal forces (N) and stresses (Pa), in WALLS order; forces and
        stresses are totals, water_force_n the pore-pressure field's share of the forces; the
        unbalanced-force ratios are those of the equilibrium check (fix criterion)."""
        v = [None] + [self.lmp.numpy.extract_fix("walls", 0, 1, i) for i in range(VECTOR["SIZE"])]
        check = lambda name: self.lmp.numpy.extract_fix("criterion", 0, 1, CRITERION[name] - 1)  # noqa: E731
        block = lambda name: np.array(v[VECTOR[name] : VECTOR[name] + len(WALLS)])  # noqa: E731
        return {
            "position_m": block("POSITION"),
            "force_n": block("FORCE"),
            "stress_pa": block("STRESS"),
            "unbalanced_ratio": check("UNBALANCED"),
            "unbalanced_ratio_solid": check("UNBALANCED_SOLID"),
            "servo_error": v[VECTOR["SERVO_ERROR"]],
            "contacts": v[VECTOR["CONTACTS"]],
            "water_force_n": block("WATER_FORCE"),
            "wall_contacts": block("WALL_CONTACTS"),
            "target_pa": block("TARGET"),
            "cycle_time_s": v[VECTOR["CYCLE_TIME"]],
        }

    def fix_vector(self, fix_id: str, layout: dict[str, int]) -> dict[str, float]:
        """A fix's global vector by the names of its layout."""
        return {name: self.lmp.numpy.extract_fix(fix_id, 0, 1, index - 1) for name, index in layout.items()
                if name != "SIZE"}

    def compute_array(self, cid: str) -> np.ndarray:
        return np.array(self.lmp.numpy.extract_compute(cid, 0, 2), copy=True)

    # --- runs -----------------------------------------------------------------------
    def run_steps(self, label: str, steps: int, first: bool) -> None:
        """`run steps`, set up only when first (pre no post no after it: nothing changed but the
        state); a lost atom or a non-finite wall state stops it, naming the label."""
        try:
            self.lmp.command(f"run {steps}" if first else f"run {steps} pre no post no")
        except Exception as exc:
            raise InstabilityError(f"[{label}] LAMMPS failed during the run at step {self.step}: {_one_line(exc)}") from None
        state = self.walls()
        if not np.all(np.isfinite(np.concatenate([state["position_m"], state["stress_pa"]]))):
            raise InstabilityError(f"[{label}] the run blew up by step {self.step} (non-finite wall state)")

    def run_to_equilibrium(self, stage: str, max_steps: int) -> int:
        """Run until fix halt sees the unbalanced-force ratio and every servo within
        tolerance; raise EquilibriumError naming the stage if max_steps pass first."""
        start = self.step
        try:
            self.lmp.command(f"run {max_steps}")
        except Exception as exc:
            cause = (": a particle left the box, the run blew up; the time step is likely above the "
                     "stable limit of the stiffest contact (dem.timestep_safety, dem.timestep_s)"
                     if "Lost atoms" in str(exc) else "")
            cls = InstabilityError if cause else EngineError
            raise cls(f"[{stage}] LAMMPS failed during the run at step {self.step}: {_one_line(exc)}{cause}") from None
        steps = self.step - start
        state = self.walls()
        values = np.concatenate([state["position_m"], state["stress_pa"],
                                 [state["unbalanced_ratio"], state["servo_error"]]])
        if not np.all(np.isfinite(values)):
            raise InstabilityError(
                f"[{stage}] the run blew up by step {self.step} (non-finite wall state): "
                "the time step is likely above the stable limit of the stiffest contact")
        halted = self.lmp.extract_variable("equilibrium") == 1.0
        if not halted:
            raise EquilibriumError(
                f"[{stage}] no equilibrium within {steps} steps: unbalanced-force ratio "
                f"{state['unbalanced_ratio']:.3g} (of the solid wall force {state['unbalanced_ratio_solid']:.3g}), "
                f"servo error {state['servo_error']:.3g}; "
                "raise dem.max_steps or relax dem.unbalanced_ratio / dem.servo_tolerance")
        return steps
