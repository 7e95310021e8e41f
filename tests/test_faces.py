"""The faces of fix oedometer beyond fixed and servo (face_motion.h), and the sealed cell of fix
water/undrained, on small systems, each against a calculation written here: a rate face's
position after n steps, a cyclic face's target on its clock, the constant-volume faces' volume
and their equal stresses, the cell's pressure from the box's volume change and its face loads,
and the coupled servo closing a stiff fluid's pressure in one step."""
import numpy as np
import pytest

from porewater.engine import UNDRAINED, VECTOR
from reference import jittered_packing
from small import RADIUS, criterion, system

pytestmark = pytest.mark.lammps  # builds LAMMPS systems: needs the plugin

DT = 2e-6


def _packing(damping=0.7):
    n_side = 4
    span = n_side * 2 * RADIUS * 0.995
    x = jittered_packing(n_side, RADIUS, spacing_ratio=1.02, seed=5)
    walls = (0.0, span + 0.05 * RADIUS, 0.0, span + 0.05 * RADIUS, 0.0, span + 0.05 * RADIUS)
    e = system(x, walls=walls, box=0.03)
    e.fragment("integrate", damping=damping)
    criterion(e, 1e-4, 1e-4)
    e.command(f"timestep {DT}", "fix_modify walls servo all 2e4", "fix_modify walls fixed zlo")
    e.run_to_equilibrium("seat", 100000)
    return e


def _sealable_cell(e, compressibility_1_pa):
    """A fix water/undrained cell, then the walls again after it (the cell must come first), all
    of them fixed where they are; returns their positions."""
    e.command("run 0")
    w0 = e.walls()["position_m"]
    e.command(f"fix cell all water/undrained walls walls compressibility {compressibility_1_pa}", "unfix walls",
              "unfix criterion")
    e.fragment("walls", **dict(zip(("xlo", "xhi", "ylo", "yhi", "zlo", "zhi"), w0)), kn_contact=1e5,
               wall_water="rigid", gain=0.5, vmax=1.0, check_every=25)
    return w0


def _vector(e, name, k=0):
    return e.lmp.numpy.extract_fix("walls", 0, 1, VECTOR[name] + k - 1)


def _box(w):
    return (w[1] - w[0]) * (w[3] - w[2]) * (w[5] - w[4])


def test_a_rate_face_moves_at_its_speed_and_a_cyclic_target_follows_its_clock():
    e = _packing()
    try:
        e.command("run 0")  # the walls' reported positions are then the ones they move from
        z0 = e.walls()["position_m"][5]
        speed, n = 0.02, 400
        e.command("unfix equilibrium", f"fix_modify walls rate zhi {speed}",
                  "fix_modify walls cyclic xhi 2e4 5e3 1e-3 2.5e-4")  # mean, amplitude, period, clock
        e.command(f"run {n}")
        # the plate: the position the last forces were computed at, n - 1 steps of motion in
        assert e.walls()["position_m"][5] == pytest.approx(z0 - speed * DT * (n - 1), rel=0, abs=1e-15)
        t = 2.5e-4 + n * DT  # the clock started at 2.5e-4 s and advanced one dt a step
        assert _vector(e, "CYCLE_TIME") == pytest.approx(t, rel=1e-12)
        assert _vector(e, "TARGET", 1) == pytest.approx(2e4 + 5e3 * np.sin(2 * np.pi * t / 1e-3), rel=1e-12)
        assert _vector(e, "TARGET", 5) == 0.0  # a rate face has no target
    finally:
        e.close()


def test_constant_volume_faces_hold_the_volume_and_share_one_stress():
    """The plate moves in, then stops: the box keeps its volume throughout, and once the plate
    rests the four lateral stresses settle on one value (their target less the multiplier)."""
    e = _packing()
    try:
        e.command("run 0")
        w0 = e.walls()["position_m"]
        v0 = _box(w0)
        e.command("unfix equilibrium", "fix_modify walls rate zhi 0.005",
                  *(f"fix_modify walls constant_volume {w} 2e4" for w in ("xlo", "xhi", "ylo", "yhi")))
        e.command("run 1000")
        moving = e.walls()["position_m"]
        assert _box(moving) == pytest.approx(v0, rel=1e-9) and moving[5] < w0[5] - 1e-6
        e.command("fix_modify walls fixed zhi", "run 20000")
        w = e.walls()
        assert _box(w["position_m"]) == pytest.approx(v0, rel=1e-9)
        lateral = w["stress_pa"][:4]
        assert np.ptp(lateral) <= 1e-3 * np.mean(lateral)
    finally:
        e.close()


def test_the_sealed_cell_is_the_volume_change_over_the_water_s_storage():
    e = _packing(damping=0.9)
    try:
        w0 = _sealable_cell(e, 1e-7)
        e.command("run 0", "fix_modify cell seal")  # then a plate moved
        radii = e.gather("radius", 1)
        v_pore = _box(w0) - np.sum(4 / 3 * np.pi * radii**3)
        cell = e.fix_vector("cell", UNDRAINED)
        assert cell["PORE_VOLUME"] == pytest.approx(v_pore, rel=1e-12) and cell["PRESSURE"] == 0.0
        e.command("fix_modify walls rate zhi 0.01", "run 100")
        w = e.walls()
        cell = e.fix_vector("cell", UNDRAINED)
        expected = -(_box(w["position_m"]) - _box(w0)) / (v_pore * 1e-7)
        assert cell["PRESSURE"] == pytest.approx(expected, rel=1e-6)
        area_z = (w["position_m"][1] - w["position_m"][0]) * (w["position_m"][3] - w["position_m"][2])
        assert w["water_force_n"][5] == pytest.approx(cell["PRESSURE"] * area_z, rel=1e-6)
    finally:
        e.close()


def test_the_coupled_servo_closes_a_stiff_fluid_in_one_step():
    """An undrained isotropic increment with real water (C_f 4.6e-10): the five servoed faces'
    total stress is at the target after the first step (the explicit servo took hundreds)."""
    e = _packing()
    try:
        _sealable_cell(e, 4.6e-10)
        e.command("run 0", "fix_modify cell seal", "fix_modify walls servo all 2.2e4", "fix_modify walls fixed zlo",
                  "run 2")
        stress = e.walls()["stress_pa"][[0, 1, 2, 3, 5]]
        np.testing.assert_allclose(stress, 2.2e4, rtol=2e-3)
        assert e.fix_vector("cell", UNDRAINED)["PRESSURE"] > 1e3  # the water took most of the increment
    finally:
        e.close()
