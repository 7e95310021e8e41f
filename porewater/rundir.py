"""A run directory: where a run's checkpoints, records and outputs live, and what it holds.

    DIR/scene.json            the scene as resolved (a resume must match it)
    DIR/state/NAME.json       a phase's record, {"record": ...}: seated, calibrated,
                              undrained, stage_001, ... (porewater.records)
    DIR/state/NAME.restart    the LAMMPS checkpoint a phase ends in, with NAME.system.json
                              (the system's own state; porewater.system)
    DIR/OUTPUTS               written once by the report step; summary.json last
    DIR/steps/                a schedule's per-step curves and figures

Only rank 0 writes; every rank reads."""
from __future__ import annotations

import json
import shutil
from pathlib import Path

from postproc.report import write_json

from .records import Record
from .scene import Scene

# the report step's files, summary.json last: its presence marks a finished run
OUTPUTS = ("calibration.json", "stages.csv", "layers.csv", "settlement.png", "pore_pressure.png", "isochrones.png",
           "steps.csv", "steps_check.csv", "compression.png", "summary.json")
STEP_CURVES = "steps"  # a schedule's per-step settlement curves and figures (porewater.oedometer_report)


class RunExistsError(RuntimeError):
    """The directory holds a run that this call may not overwrite or continue."""


# keys a --resume may change: they bound the work of what is still to compute, or shape only
# its outputs, and change nothing already computed
RESUMABLE_KEYS = ("description", "dem.max_steps", "dissipation.max_iterations", "undrained.max_iterations",
                  "output.dump")


def scene_data(scene: Scene) -> dict:
    """The scene as resolved, as plain JSON data (what scene.json holds)."""
    return json.loads(scene.model_dump_json())


def _flat(data: dict, prefix: str = "") -> dict:
    out = {}
    for name, value in data.items():
        if isinstance(value, dict):
            out.update(_flat(value, f"{prefix}{name}."))
        else:
            out[prefix + name] = value
    return out


class RunDirectory:
    def __init__(self, root: Path):
        self.root = Path(root)
        self.state = self.root / "state"
        self.dumps = self.root / "dumps"
        self.log_file = self.root / "lammps.log"

    # --- what it holds ------------------------------------------------------------------
    @property
    def finished(self) -> bool:
        return (self.root / "summary.json").exists()

    @property
    def started(self) -> bool:
        return self.state.exists()

    def same_scene(self, scene: Scene) -> bool:
        stored = self.root / "scene.json"
        return stored.exists() and json.loads(stored.read_text()) == scene_data(scene)

    def scene_changes(self, scene: Scene) -> list[tuple[str, object, object]]:
        """(key, stored value, new value) for every key in which scene differs from the one the
        run was started with (every key when there is none)."""
        stored = self.root / "scene.json"
        old = _flat(json.loads(stored.read_text())) if stored.exists() else {}
        new = _flat(scene_data(scene))
        return [(k, old.get(k), new.get(k)) for k in sorted(set(old) | set(new)) if old.get(k) != new.get(k)]

    def check_resumable(self, scene: Scene) -> None:
        """A --resume may change only RESUMABLE_KEYS; any other change is refused, listed."""
        refused = [c for c in self.scene_changes(scene) if c[0] not in RESUMABLE_KEYS]
        if refused:
            listed = "; ".join(f"{k}: {old!r} -> {new!r}" for k, old, new in refused)
            raise RunExistsError(f"--resume: the scene differs from the one {self.root} was started with in "
                                 f"keys that change what is already computed ({listed}); only "
                                 f"{', '.join(RESUMABLE_KEYS)} may change (or pass --force, or another --out)")

    def summary(self) -> dict:
        return json.loads((self.root / "summary.json").read_text())

    def record(self, name: str, cls: type[Record]):
        """The record phase NAME wrote, or None."""
        path = self.state / f"{name}.json"
        return cls.from_dict(json.loads(path.read_text())["record"]) if path.exists() else None

    def dump_path(self, stage: int) -> Path:
        return self.dumps / f"stage_{stage:03d}.dump"

    # --- writing (rank 0) ---------------------------------------------------------------
    def prepare(self, scene: Scene, resume: bool, force: bool) -> None:
        """Refuse to overwrite a finished run or to restart an unfinished one without being
        asked; --force clears the directory; then record the scene."""
        if force:
            self.clear()
        elif self.finished:
            raise RunExistsError(f"{self.root} holds a finished run: choose another --out or pass --force")
        elif self.started and not resume:
            raise RunExistsError(f"{self.root} holds an unfinished run: pass --resume to continue it or "
                                 "--force to restart")
        elif resume and self.started:
            self.check_resumable(scene)
        self.root.mkdir(parents=True, exist_ok=True)
        write_json(self.root / "scene.json", scene_data(scene))

    def clear(self) -> None:
        for path in (self.state, self.dumps, self.root / STEP_CURVES):
            shutil.rmtree(path, ignore_errors=True)
        for name in (*OUTPUTS, "scene.json"):
            (self.root / name).unlink(missing_ok=True)

    def save(self, name: str, record: Record) -> None:
        self.state.mkdir(parents=True, exist_ok=True)
        write_json(self.state / f"{name}.json", {"record": record.to_dict()})
