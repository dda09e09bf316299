"""The Drake diagram of :class:`~cct_drake.dynamics.drake_quadrotor.DrakeQuadrotor`: plant,
propellers, rotor lag, and the simulator that advances it one plan step at a time."""

from __future__ import annotations

from functools import lru_cache

import numpy as np
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.plant import MultibodyPlant, Propeller, PropellerInfo
from pydrake.multibody.tree import PlanarJoint, RotationalInertia, SpatialInertia
from pydrake.systems.analysis import ResetIntegratorFromFlags, Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import LinearSystem

from cct_drake.dynamics.drake_quadrotor_params import DrakeQuadrotorParams
from cct_drake.dynamics.quadrotor import QuadrotorParams


class Simulation:
    """A built diagram with its simulator; :meth:`reset` then :meth:`advance` per step."""

    def __init__(self, diagram, plant, lag, base: QuadrotorParams):
        self.diagram, self.plant, self.lag, self.base = diagram, plant, lag, base
        self.simulator = Simulator(diagram)
        self.context = self.simulator.get_mutable_context()
        self.plant_context = plant.GetMyMutableContextFromRoot(self.context)
        self.command = diagram.get_input_port(0)
        self.force = diagram.get_input_port(1)

    def reset(self, x0: np.ndarray) -> None:
        """Time 0, the vehicle at ``x0`` (positions, then velocities), rotors at hover."""
        self.context.SetTime(0.0)
        self.plant.SetPositionsAndVelocities(self.plant_context, np.asarray(x0, dtype=float))
        if self.lag is not None:
            hover = 0.5 * self.base.mass * self.base.gravity
            lag_context = self.lag.GetMyMutableContextFromRoot(self.context)
            lag_context.SetContinuousState(np.full(2, hover))
        self.simulator.Initialize()

    def advance(self, command: np.ndarray, force: np.ndarray, time: float) -> np.ndarray:
        """Hold the propellers' ``command`` (2,) and the generalized ``force`` (3,) until
        ``time``; the vehicle's state ``(x, y, θ, v_x, v_y, ω)`` then."""
        self.command.FixValue(self.context, command)
        self.force.FixValue(self.context, force)
        self.simulator.AdvanceTo(time)
        return self.plant.GetPositionsAndVelocities(self.plant_context).copy()


@lru_cache(maxsize=4)
def build_simulation(base: QuadrotorParams, params: DrakeQuadrotorParams) -> Simulation:
    """The vehicle of the module docstring of :mod:`cct_drake.dynamics.drake_quadrotor`."""
    builder = DiagramBuilder()
    plant = builder.AddSystem(MultibodyPlant(0.0))
    inertia = RotationalInertia(base.inertia, base.inertia, base.inertia)
    body = plant.AddRigidBody("quadrotor", SpatialInertia.MakeFromCentralInertia(
        base.mass, np.zeros(3), inertia))
    plant.AddJoint(PlanarJoint("plane", plant.world_frame(), body.body_frame(),
                               np.array([params.linear_drag, params.linear_drag,
                                         params.angular_drag])))
    plant.mutable_gravity_field().set_gravity_vector([0.0, -base.gravity, 0.0])
    plant.Finalize()
    up = RotationMatrix.MakeXRotation(-np.pi / 2)  # the propeller's z-axis along body +y
    propellers = builder.AddSystem(Propeller([
        PropellerInfo(body.index(), RigidTransform(up, [side * params.arm_length, 0.0, 0.0]))
        for side in (-1.0, 1.0)]))
    builder.Connect(propellers.get_spatial_forces_output_port(),
                    plant.get_applied_spatial_force_input_port())
    builder.Connect(plant.get_body_poses_output_port(), propellers.get_body_poses_input_port())
    lag = None
    if params.rotor_time_constant > 0:
        rate = 1.0 / params.rotor_time_constant
        lag = builder.AddSystem(LinearSystem(-rate * np.eye(2), rate * np.eye(2), np.eye(2),
                                             np.zeros((2, 2))))
        builder.Connect(lag.get_output_port(), propellers.get_command_input_port())
        builder.ExportInput(lag.get_input_port(), "command")
    else:
        builder.ExportInput(propellers.get_command_input_port(), "command")
    builder.ExportInput(plant.get_applied_generalized_force_input_port(), "force")
    simulation = Simulation(builder.Build(), plant, lag, base)
    ResetIntegratorFromFlags(simulation.simulator, "runge_kutta2", base.dt / params.substeps)
    simulation.simulator.get_mutable_integrator().set_fixed_step_mode(True)
    return simulation
