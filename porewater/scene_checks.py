"""The scene's rules between sections (porewater.scene validates with them before any DEM step):
what a triaxial test and a consolidation each need of the other sections, contacts that stay
shallow under the largest load, and the warnings for models on samples they are known to fail
on (docs/method.md s.6, s.10, s.11)."""
from __future__ import annotations

import numpy as np

MAX_OVERLAP_RATIO = 0.05  # of the radius, at the full load


def scene_needs(scene: "Scene") -> None:
    """The rules between sections (ValueError naming the keys), checked before any DEM step: a
    triaxial test's (shear_needs), else a consolidation's."""
    if scene.shear is not None:
        shear_needs(scene)
        return
    for name in ("load.stress_increment_pa", "fluid.permeability_m_s"):
        section, field = name.split(".")
        if getattr(getattr(scene, section), field) is None:
            raise ValueError(f"{name}: missing value (required without [shear])")
    rows = scene.packing.rows
    if scene.fluid.grid:
        from .field_checks import check_grid

        check_grid(scene)
    elif scene.dissipation.layers > rows:
        raise ValueError(f"dissipation.layers = {scene.dissipation.layers} exceeds the {rows} particle rows")
    k = scene.fluid.permeability_m_s
    d = scene.dissipation
    if isinstance(k, list) and not scene.fluid.grid:
        if len(k) != d.layers:
            raise ValueError(f"fluid.permeability_m_s has {len(k)} values for dissipation.layers = {d.layers}: "
                             "give one value, or one per layer")
        if d.mode == "terzaghi" and len(set(k)) > 1:
            raise ValueError("fluid.permeability_m_s varies by layer, which Terzaghi's solution (dissipation.mode"
                             " = \"terzaghi\") cannot represent: use dissipation.mode = \"darcy\"")
    if d.mode == "darcy" and d.pore_pressure_measure != "vertical":
        raise ValueError("dissipation.pore_pressure_measure = \"mean\" in darcy mode: the water balance of 1D "
                         "flow needs the vertical water stress (\"vertical\")")
    _schedule_needs(scene)
    sigma = scene.load.seating_stress_pa + scene.load.stress_increment_pa
    load_keys = "load.seating_stress_pa + load.stress_increment_pa"
    if scene.load.schedule_pa and max(scene.load.schedule_pa) > sigma:
        sigma, load_keys = max(scene.load.schedule_pa), "the largest of load.schedule_pa"
    _shallow_contacts(scene, sigma, load_keys)
    mu_c = getattr(scene.packing, "compaction_friction", None)
    if mu_c is not None and mu_c > scene.contact.friction:
        raise ValueError(f"packing.compaction_friction = {mu_c} is above contact.friction = "
                         f"{scene.contact.friction}: the compaction friction reduces the scene's")


# measured on 600 spheres: 0.052 kept its skeleton under the springs, 0.08 began to slide,
# 0.112 collapsed (docs/validation.md)
LOOSE_COMPACTION_FRICTION = 0.06


def known_limits(scene: "Scene") -> list[str]:
    """What the scene asks of a model where it is known to fail, said before the first DEM step
    (docs/method.md s.6; docs/validation.md): the paper's springs on an irregular sample that
    is not the compaction protocol's dense packing."""
    p = scene.packing
    if scene.water.model != "springs" or p.kind == "lattice":
        return []
    if p.kind == "random" and p.generator == "compaction" and p.radius_distribution is None and (
            p.compaction_friction is None or p.compaction_friction <= LOOSE_COMPACTION_FRICTION):
        return []  # the paper's dense packings (a porosity target's friction is checked after packing)
    if p.kind == "data":
        sample = f"a data file ({p.data_file.name})"
    elif p.generator == "geometric":
        sample = "the geometric generator's packing"
    else:
        sample = f"a compaction at friction {p.compaction_friction}" + (" of several radii" if p.radius_distribution else "")
    return [f"warning: water.model = \"springs\" on {sample}: the paper's contact springs push on the grains of an "
            "irregular packing (docs/method.md s.6) and are validated only on the regular lattice and on the "
            f"compaction protocol's dense packings (compaction friction <= {LOOSE_COMPACTION_FRICTION}); on loose or "
            "poured samples they collapse or creep without equilibrium (docs/validation.md). water.model = "
            "\"pressure\", the default, carries the pore water as a field."]


def _shallow_contacts(scene: "Scene", sigma: float, load_keys: str) -> None:
    """A contact's overlap under the full load, about sigma d^2 / k (Hooke; Hertz: the overlap
    that carries sigma d^2), must stay a small fraction of the radius: the DEM's contacts are
    soft, not deep (a run that ignores this ends in lost atoms and a misleading time-step message)."""
    r = float(np.min(scene.packing.radii()))
    c = scene.contact
    if c.law == "hooke":
        overlap = sigma * (2 * r) ** 2 / (0.5 * c.ball_normal_stiffness_n_m)
        stiffness = f"contact.ball_normal_stiffness_n_m = {c.ball_normal_stiffness_n_m:.4g} N/m"
    else:  # F = (4/3) E* sqrt(R*) delta^(3/2), two equal spheres (docs/method.md s.10)
        e_star = c.youngs_modulus_pa / (2 * (1 - c.poisson_ratio**2))
        overlap = (sigma * (2 * r) ** 2 / (4 / 3 * e_star * (r / 2) ** 0.5)) ** (2 / 3)
        stiffness = f"contact.youngs_modulus_pa = {c.youngs_modulus_pa:.4g} Pa"
    if overlap > MAX_OVERLAP_RATIO * r:
        raise ValueError(
            f"the contacts would overlap by about {overlap / r:.3g} radii under the full load ({overlap:.3g} m "
            f"at a contact force sigma d^2 for {load_keys} = {sigma:.4g} Pa, packing.radius_m (the smallest) = "
            f"{r:.4g} m, {stiffness}); at most {MAX_OVERLAP_RATIO} radii: lower the load or stiffen the contacts")


def shear_needs(scene: "Scene") -> None:
    """What a triaxial test needs of the scene (docs/method.md s.11), checked before any DEM step:
    the field's water (its sealed cell), no schedule, a rate or period inside the quasi-static
    limit, a cyclic amplitude below the static strength, contacts that stay shallow."""
    from postproc import triaxial as tx

    sh, p = scene.shear, scene.packing
    _shallow_contacts(scene, 3.0 * sh.confining_pa, "3 x shear.confining_pa (sigma_1 at a friction angle of 30 degrees)")
    if scene.load.schedule_pa is not None:
        raise ValueError("load.schedule_pa and [shear] are two protocols: give one")
    if scene.water.model != "pressure":
        raise ValueError("[shear] needs water.model = \"pressure\": the sealed cell's uniform pressure carries the "
                         "water (the paper's springs push on grains)")
    d = 2.0 * p.mean_radius_m
    try:
        if sh.mode == "monotonic":
            tx.check_axial_strain_rate(sh.axial_strain_rate_per_s, d, p.density_kg_m3, sh.confining_pa,
                                       sh.inertial_number_max)
        else:
            tx.check_cyclic_period(sh.cyclic_period_s, CYCLIC_STRAIN_FLOOR, d, p.density_kg_m3, sh.confining_pa,
                                   sh.inertial_number_max)
    except tx.QuasiStaticError as exc:
        key_name = "shear.axial_strain_rate_per_s" if sh.mode == "monotonic" else "shear.cyclic_period_s"
        raise ValueError(f"{key_name}: {exc}") from None
    if sh.mode == "cyclic":
        m_bound = static_strength_bound(scene)
        if sh.cyclic_deviator_pa >= m_bound * sh.confining_pa:
            raise ValueError(f"shear.cyclic_deviator_pa = {sh.cyclic_deviator_pa:g} Pa is above the sample's static "
                             f"strength in extension, M_e p'_0 = {m_bound:.3g} x {sh.confining_pa:g} Pa (M_e of a "
                             "Mohr-Coulomb angle atan(contact.friction + contact.rolling_friction), an upper bound): "
                             "every cycle would fail it")


# a cyclic test's axial strain amplitude before it liquefies is at least this (the quasi-static
# check of its period, docs/method.md s.11)
CYCLIC_STRAIN_FLOOR = 1e-3


def static_strength_bound(scene: "Scene") -> float:
    """An upper bound on the stress ratio q/p' a cycle can reach: its extension half fails first,
    at M_e = 6 sin phi / (3 + sin phi), phi a Mohr-Coulomb angle of atan(mu + mu_r), the contacts'
    own friction and rolling resistance (an assembly's friction angle is below its contacts';
    docs/method.md s.11)."""
    from postproc import triaxial as tx

    c = scene.contact
    phi = np.degrees(np.arctan(c.friction + c.rolling_friction))
    return float(tx.stress_ratio_from_friction_angle(phi, "extension"))


def _schedule_needs(scene: "Scene") -> None:
    """What a load schedule (docs/method.md s.10) and Hertz contacts need of the other sections."""
    d, schedule = scene.dissipation, scene.load.schedule_pa
    if schedule is None:
        if d.times_s is None:
            raise ValueError("dissipation.times_s: missing value (required without load.schedule_pa)")
    else:
        if scene.water.model != "pressure":
            raise ValueError("load.schedule_pa needs water.model = \"pressure\": a drained spring layer has lost "
                             "its stiffness (K_w cut by Eq 35), so a new undrained step would not load its water")
        if d.mode != "darcy":
            raise ValueError("load.schedule_pa needs dissipation.mode = \"darcy\": each step is consolidated by "
                             "Darcy flow over its own times")
        if d.times_s is not None:
            raise ValueError("dissipation.times_s is not used with load.schedule_pa: each step takes its own times "
                             "(load.step_stages, load.step_first_time_factor, load.step_final_degree)")
    if scene.contact.law == "hertz" and scene.water.model != "pressure":
        raise ValueError("contact.law = \"hertz\" needs water.model = \"pressure\": the water springs' calibration "
                         "(Eqs 21, 35) is written for linear contacts")
