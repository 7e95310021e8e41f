"""Contact stiffnesses of the PFC linear model (docs/method.md, section 1).

A scene gives a ball's and a wall's normal stiffness, as PFC does (Tables 1 and 3); a
contact joins two entities in series, so the contact stiffness is k_A k_B / (k_A + k_B):
K_ball / 2 between two balls, K_ball K_wall / (K_ball + K_wall) between a ball and a wall.
This module is the one place that derives them: the pair style, the wall fix, the time
step and the lattice's closed form all take their values from here."""
from __future__ import annotations

import math
from dataclasses import dataclass


def series(k_a: float, k_b: float) -> float:
    """Two springs in series (Eq 18's form); zero when either is zero."""
    return k_a * k_b / (k_a + k_b) if k_a > 0 and k_b > 0 else 0.0


@dataclass(frozen=True)
class ContactStiffness:
    ball_n_m: float  # K_ball, a ball's normal stiffness (PFC)
    wall_n_m: float  # K_wall
    stiffness_ratio: float = 1.0  # K_n / K_s of a ball
    wall_water: str = "rigid"  # "rigid": K_w,c = K_w at a wall; "series": Eq 18 with K_wall

    @classmethod
    def of_scene(cls, scene) -> "ContactStiffness":
        c = scene.contact
        return cls(c.ball_normal_stiffness_n_m, c.wall_normal_stiffness_n_m, c.ball_stiffness_ratio,
                   c.wall_water)

    @property
    def ball_ball_n_m(self) -> float:
        """Normal stiffness of a ball-ball contact: two equal balls in series."""
        return 0.5 * self.ball_n_m

    @property
    def ball_wall_n_m(self) -> float:
        """Normal stiffness of a ball-wall contact."""
        return self.ball_n_m * self.wall_n_m / (self.ball_n_m + self.wall_n_m)

    @property
    def tangential_n_m(self) -> float:
        """Tangential stiffness of a ball-ball contact: K_ball / ratio, halved in series."""
        return 0.5 * self.ball_n_m / self.stiffness_ratio

    def wall_water_n_m(self, k_w: float) -> float:
        """Water stiffness of a ball-wall contact for a ball of water stiffness K_w."""
        return series(k_w, self.wall_n_m) if self.wall_water == "series" else k_w

    def wall_water_option(self) -> str:
        """The `water` keyword of fix oedometer for this wall-water law."""
        return f"series {self.wall_n_m!r}" if self.wall_water == "series" else "rigid"

    def critical_timestep(self, mass_kg: float, k_w_max: float = 0.0) -> float:
        """min sqrt(m_eff / k) over the stiffest contacts, water included (Eq 18 between
        equal balls: K_w / 2): ball-ball (m/2), ball-wall (m) and tangential (m/2 reduced
        by rolling, 2/7 for solid spheres)."""
        return critical_timestep(mass_kg, self.ball_ball_n_m + 0.5 * k_w_max,
                                 self.ball_wall_n_m + self.wall_water_n_m(k_w_max), self.tangential_n_m)


def critical_timestep(mass_kg: float, k_ball_ball: float, k_ball_wall: float, k_tangential: float) -> float:
    """min sqrt(m_eff / k) over ball-ball (m/2), ball-wall (m) and tangential contacts
    (m/2 reduced by rolling, 2/7, for solid spheres), stiffnesses including water."""
    candidates = [math.sqrt(0.5 * mass_kg / k_ball_ball), math.sqrt(mass_kg / k_ball_wall)]
    if k_tangential > 0:
        candidates.append(math.sqrt(mass_kg / 7.0 / k_tangential))
    return min(candidates)
