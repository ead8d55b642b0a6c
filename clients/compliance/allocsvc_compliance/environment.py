"""The environment of the ``wall`` scenario: a frictionless unilateral spring-damper wall."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .spatial import FloatArray, cross3


@dataclass(frozen=True)
class Wall:
    """A plane ``normal · x = offset`` that pushes back on one contact point of the load.

    Attributes
    ----------
    normal_in_task
        Unit normal pointing *into* the wall: the direction of the force the load exerts on it.
    offset_m
        Plane position along the normal [m].
    contact_point_in_load
        The load's point that touches the wall, load frame [m].
    stiffness_n_per_m
        Contact stiffness k_e [N/m].
    damping_ns_per_m
        Contact damping c_e [N s/m] (only while in contact, never pulls).
    """

    normal_in_task: FloatArray
    offset_m: float
    contact_point_in_load: FloatArray
    stiffness_n_per_m: float = 2.0e4
    damping_ns_per_m: float = 100.0

    def contact_force_n(
        self, point_in_task: FloatArray, point_velocity_in_task: FloatArray
    ) -> float:
        """Normal force the load exerts on the wall [N] (≥ 0) for the contact point's state."""
        depth = float(self.normal_in_task @ point_in_task) - self.offset_m
        if depth <= 0.0:
            return 0.0
        rate = float(self.normal_in_task @ point_velocity_in_task)
        return max(0.0, self.stiffness_n_per_m * depth + self.damping_ns_per_m * rate)

    def reaction_on_load(
        self, force_n: float, point_in_task: FloatArray, com_in_task: FloatArray
    ) -> tuple[FloatArray, FloatArray]:
        """The wall's force on the load [N] and its torque about the CoM [N m], task axes."""
        force = -force_n * np.asarray(self.normal_in_task)
        return force, cross3(point_in_task - com_in_task, force)
