"""examples/undrained.lmp under the wheel's own `lmp` (1 rank) and `mpirun -np 2 lmp`: the
printed water share and settlement against the spring chain of a simple-cubic column, written
out here (not postproc.chain), and the three ways the deck finds the plugin."""
import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parent.parent
DECK = ROOT / "examples" / "undrained.lmp"
BIN = Path(sys.executable).parent
LMP, MPIRUN = BIN / "lmp", BIN / "mpirun"
PLUGIN = ROOT / "build" / "fixwaterplugin.so"  # the deck's default, relative to the repository root

# The run's inputs, passed to the deck explicitly (its defaults are the same).
NX, NY, NZ = 4, 4, 5
RADIUS, DENSITY, GRAVITY = 1.5e-3, 2650.0, 9.8
K_BALL, K_WALL = 1.4e5, 7.0e5
SEATING, LOADED = 1.0e4, 1.1e5
INPUTS = dict(nx=NX, ny=NY, nz=NZ, radius=RADIUS, density=DENSITY, gravity=GRAVITY, k_ball=K_BALL,
              k_wall=K_WALL, seating=SEATING, loaded=LOADED)
# The deck's equilibrium criterion (unbalanced-force ratio and servo error); its equilibria
# carry the increment to about this fraction of the total stress.
TOL = 1e-6


def run_deck(cmd, cwd, plugin_path=None, **var):
    """Run the deck; return (the printed results, the whole stdout)."""
    env = {k: v for k, v in os.environ.items() if k != "LAMMPS_PLUGIN_PATH"}
    if plugin_path is not None:
        env["LAMMPS_PLUGIN_PATH"] = str(plugin_path)
    args = [str(a) for k, v in {**INPUTS, **var}.items() for a in ("-var", k, v)]
    r = subprocess.run([*map(str, cmd), "-in", str(DECK), "-log", "none", "-nocite", *args], cwd=cwd, env=env,
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
    block = r.stdout.split("undrained step:", 1)[1]
    values = {k: float(v) for k, v in re.findall(r"^\s+(\w+)\s+=\s+(\S+)\s*$", block, re.M)}
    return values, r.stdout


def chain(kw_ratio, increment_pa, area_m2):
    """A column of NZ balls between two walls: at each contact the solid and the water spring
    in parallel (solid K_ball/2 between balls and K_ball K_wall/(K_ball + K_wall) at a wall;
    water K_w/2 between two balls of K_w (Eq 18) and K_w at a rigid wall). Each contact takes
    the same force increment dF = increment x the column's area, so the column shortens by
    dF / k_series and the water at a contact carries k_w,c / (k_w,c + k_solid) of dF.
    The sample's Eq 36 pore pressure u = (1 - n)/V_p sum zz / N with n = 1 - N V_p / (A H) is
    sum zz / (A H); per column the zz sums are, over its contacts, the branch lengths times
    the water force (d - overlap between balls, the two halves; r - overlap at a wall). To
    first order share = ((NZ - 1) s_ball + s_wall) / NZ; the branch lengths shift it by
    ~2e-6 at K_w = K_ball."""
    kw = kw_ratio * K_BALL
    k_ball_wall = K_BALL * K_WALL / (K_BALL + K_WALL)
    wall = np.zeros(NZ + 1, bool)
    wall[[0, -1]] = True  # contact 0 is at the top wall, contact NZ at the base
    k_solid = np.where(wall, k_ball_wall, 0.5 * K_BALL)
    k_water = np.where(wall, kw, 0.5 * kw)
    column_area = area_m2 / (NX * NY)
    d_force = increment_pa * column_area
    compression = d_force / (k_solid + k_water)
    weight = DENSITY * 4.0 / 3.0 * np.pi * RADIUS**3 * GRAVITY
    seated_force = SEATING * column_area + weight * np.arange(NZ + 1)  # the top wall holds SEATING
    overlap = seated_force / k_solid + compression
    branch = np.where(wall, RADIUS - overlap, 2 * RADIUS - overlap)
    zz = np.sum(branch * k_water * compression)
    height = NZ * 2 * RADIUS - overlap.sum()
    return {"share": zz / (d_force * height), "settlement_m": compression.sum(), "height_m": height,
            "share_ball": k_water[1] / (k_water[1] + k_solid[1]), "share_wall": k_water[0] / (k_water[0] + k_solid[0])}


@pytest.fixture(scope="module")
def serial():
    """1 rank, from the repository root: the deck's default plugin path."""
    return run_deck([LMP], ROOT, kw_ratio=600)


@pytest.fixture(scope="module")
def soft_water(tmp_path_factory):
    """K_w = K_ball (the wall contacts' share visibly above the interior's), from elsewhere with
    -var plugin."""
    return run_deck([LMP], tmp_path_factory.mktemp("soft"), kw_ratio=1, plugin=PLUGIN)


@pytest.fixture(scope="module")
def two_ranks(tmp_path_factory):
    """2 ranks, from elsewhere: the styles from LAMMPS_PLUGIN_PATH."""
    return run_deck([MPIRUN, "-np", 2, LMP], tmp_path_factory.mktemp("np2"), plugin_path=PLUGIN.parent,
                    kw_ratio=600)


def check_against_chain(values, kw_ratio):
    expected = chain(kw_ratio, values["increment_pa"], values["area_m2"])
    assert values["increment_pa"] == pytest.approx(LOADED - SEATING, rel=2 * TOL)
    assert values["kw_n_m"] == pytest.approx(kw_ratio * K_BALL, rel=1e-9)
    assert values["height_m"] == pytest.approx(expected["height_m"], rel=1e-7)
    assert abs(values["share"] - expected["share"]) <= TOL
    assert values["settlement_m"] == pytest.approx(expected["settlement_m"], rel=10 * TOL)


def test_stiff_water_matches_the_chain(serial):
    values, stdout = serial
    assert "Loading plugin: six servo-controlled oedometer walls" in stdout
    check_against_chain(values, 600)
    # the solid keeps ~1.6e-3 of the increment; TOL resolves it to < 0.1 %
    assert 1.0 - values["share"] == pytest.approx(1.0 - chain(600, values["increment_pa"], values["area_m2"])["share"],
                                                  rel=1e-3)


def test_soft_water_matches_the_chain(soft_water):
    values, stdout = soft_water
    assert "Loading plugin:" in stdout
    check_against_chain(values, 1)
    expected = chain(1, values["increment_pa"], values["area_m2"])
    # the wall contacts, stiffer in the water (K_w, not K_w/2), lift the share above the interior's
    assert expected["share_ball"] == pytest.approx(0.5)
    assert values["share"] - expected["share_ball"] > 0.008


@pytest.mark.slow  # a multi-rank run
def test_two_ranks_match_the_chain_and_one_rank(serial, two_ranks):
    values, stdout = two_ranks
    assert "1 by 1 by 2 MPI processor grid" in stdout
    assert "Loaded 1 plugins from" in stdout and "taking the styles from LAMMPS_PLUGIN_PATH" in stdout
    check_against_chain(values, 600)
    one = serial[0]
    assert abs(values["share"] - one["share"]) <= TOL
    assert values["settlement_m"] == pytest.approx(one["settlement_m"], rel=10 * TOL)
    assert values["increment_pa"] == pytest.approx(one["increment_pa"], rel=2 * TOL)


def test_without_the_plugin_the_deck_says_where_it_looked(tmp_path):
    env = {k: v for k, v in os.environ.items() if k != "LAMMPS_PLUGIN_PATH"}
    r = subprocess.run([str(LMP), "-in", str(DECK), "-log", "none", "-nocite"], cwd=tmp_path, env=env,
                       capture_output=True, text=True, timeout=60)
    assert r.returncode != 0
    assert "no build/fixwaterplugin.so here" in r.stdout
    # and LAMMPS stops at the first style of the plugin (hybrid/overlay reads `water` as an
    # argument of gran/hooke/history: "Illegal pair_style command")
    assert "ERROR" in r.stdout and "Last input line: pair_style hybrid/overlay" in r.stdout
