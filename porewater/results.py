"""A finished run's results for a notebook or a script, without LAMMPS:

    import porewater
    run = porewater.load_run("runs/loose")
    run.stages[["time_s", "U_dem", "U_terzaghi"]]      # pandas DataFrames
    run.layers.query("layer == 1")
    run.summary["settlement_rms_error"], run.calibration["m_v_m2_n"]
"""
from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import pandas as pd

from .rundir import RunDirectory


class RunNotFinishedError(FileNotFoundError):
    """The directory holds no finished run (no summary.json)."""


@dataclass(frozen=True)
class Run:
    path: Path
    scene: dict  # the scene as resolved (scene.json)
    calibration: dict  # calibration.json
    stages: pd.DataFrame  # stages.csv, one row per stage
    layers: pd.DataFrame  # layers.csv, one row per layer and stage
    summary: dict  # summary.json

    @property
    def dumps(self) -> list[Path]:
        """The stage dumps (particles), in stage order; NAME.contacts.dump beside each."""
        return sorted(p for p in (self.path / "dumps").glob("stage_*.dump") if ".contacts." not in p.name)


def load_run(path) -> Run:
    """The outputs of a finished run directory (run.py ... --out DIR)."""
    run = RunDirectory(path)
    if not run.finished:
        raise RunNotFinishedError(f"{run.root} holds no finished run (no summary.json): run it or --resume it first")
    read = lambda name: json.loads((run.root / name).read_text())  # noqa: E731
    return Run(run.root, read("scene.json"), read("calibration.json"), pd.read_csv(run.root / "stages.csv"),
               pd.read_csv(run.root / "layers.csv"), run.summary())
