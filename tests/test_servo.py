"""The PFC servo brings a small packing to the target stress within its tolerance; a fixed
wall stays put; the reported wall stress is the sum of its contact forces over its area."""
import numpy as np

from reference import jittered_packing
from small import K_BALL, K_WALL, RADIUS, system

K_BW = K_BALL * K_WALL / (K_BALL + K_WALL)


def test_servo_reaches_target_and_fixed_wall_stays():
    n_side = 4
    span = n_side * 2 * RADIUS * 0.995
    x = jittered_packing(n_side, RADIUS, spacing_ratio=1.02, seed=5)
    walls = (0.0, span + 0.05 * RADIUS, 0.0, span + 0.05 * RADIUS, 0.0, span + 0.05 * RADIUS)
    e = system(x, walls=walls, box=0.03)
    e.fragment("integrate", damping=0.7)
    e.fragment("equilibrium", unbalanced_ratio=1e-4, servo_tolerance=1e-4, check_every=25)
    target = 2e4
    e.command(f"fix_modify walls servo all {target}", "fix_modify walls fixed zlo", "timestep 2e-6")
    steps = e.run_to_equilibrium("servo test", 100000)
    state = e.walls()
    assert steps > 0
    servo = [0, 1, 2, 3, 5]
    assert np.all(np.abs(state["stress_pa"][servo] - target) <= 1e-4 * target)
    assert state["position_m"][4] == 0.0  # the fixed base never moved
    assert state["unbalanced_ratio"] < 1e-4
    # independent: solid wall forces from the positions (dry: no water)
    pos = e.gather("x", 3)
    w = state["position_m"]
    for k in range(6):
        axis, sign = k // 2, (1 if k % 2 == 0 else -1)
        overlap = RADIUS - sign * (pos[:, axis] - w[k])
        force = K_BW * overlap[overlap > 0].sum()
        assert np.isclose(force, state["force_n"][k], rtol=1e-10)
        others = [a for a in range(3) if a != axis]
        area = np.prod([w[2 * a + 1] - w[2 * a] for a in others])
        assert np.isclose(state["stress_pa"][k], force / area, rtol=1e-10)
