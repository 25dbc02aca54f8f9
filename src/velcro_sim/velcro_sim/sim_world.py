# Copyright 2026 Velcro peeling maintainers. Licensed under the Apache License 2.0.
"""
The ROS simulator's world without ROS: arm, elastic strap and F/T sensor per tick.

One :meth:`SimWorld.tick` advances the arm (``arm_sim``), runs the
forward kinematics (``ArmModel.frame_pose``), projects the tip into the strap
plane, moves the elastic strap's tip there (``elastic_strap``) and samples the
sensor (``ft_sensor``) with the strap's pull, tension times the unit vector
from the tip to the hinge. ``velcro_sim.sim_node`` only adds the timer and
the messages, so this module is what the per-tick timing measures.

``SimNodeConfig`` holds the node's parameters (``config/sim.yaml``, section
``velcro_sim``); the geometry comes from ``GeometryConfig`` (``/**``). The
scenario is a named one of a scenario file, or the evaluation's generated
episode ``(shape, seed, index)`` (``generators.episode_scenario``). The start
configuration is ``velcro_controller.ik.seed_configuration`` for the strap's
initial tip with the tool at ``tool_rotation_rpy`` relative to the strap plane
(default: the tool axis normal to the plane, looking into it; e.g.
(pi/2, 0, 0) lays the tool axis in the plane, along its -y), or the explicit
``initial_joints``; either must put the tip within ``START_TOLERANCE`` of it.
With ``seed_from_initial_joints`` the IK starts from ``initial_joints`` instead
of its own postures, so that a particular arm posture (elbow, shoulder, wrist
family) can be chosen for the same tip and tool orientation.
"""

from __future__ import annotations

from dataclasses import dataclass
import math
import os
from typing import Optional, Tuple

import numpy as np
from velcro_estimator.arm_kinematics import ArmModel
from velcro_estimator.geometry import GeometryConfig, rpy_matrix
from velcro_estimator.params import check_ranges, param
from velcro_sim import generators
from velcro_sim.arm_sim import ArmSim, ArmSimConfig
from velcro_sim.elastic_strap import ElasticStrap, ElasticStrapConfig, StrapTick
from velcro_sim.ft_sensor import FTSensor, FTSensorConfig
from velcro_sim.scenarios import load_scenarios, Scenario

START_TOLERANCE = 1e-3       # m: start configuration's tip vs. the strap's initial tip
#: ``velcro_controller.ik.DEFAULT_TOOL_ROTATION`` (the tool axis into the plane) as rpy.
NORMAL_TOOL_RPY = (math.pi, 0.0, 0.0)


@dataclass(frozen=True)
class SimNodeConfig:
    """Parameters of the ``velcro_sim`` node (SI units)."""

    rate: float = param(500.0, 'tick and publish rate of joint states and wrench [Hz]',
                        low=1.0, high=5000.0)
    state_rate: float = param(100.0, 'publish rate of /velcro/strap_state [Hz]',
                              low=0.1, high=5000.0)
    marker_rate: float = param(5.0, 'publish rate of /velcro/markers [Hz]', low=0.01,
                               high=100.0)
    max_dt: float = param(0.01, 'longest elapsed time integrated in one tick [s] (a slower '
                          'tick slows simulated time down)', low=1e-4, high=1.0)
    scenario_file: str = param('', 'scenario YAML file (absolute, or a name in the package '
                               "share's config/scenarios); empty: a generated shape")
    scenario_name: str = param('', 'scenario of scenario_file (empty: its only one)')
    shape: str = param('flat', 'generated shape: flat, arc or corner')
    seed: int = param(0, 'evaluation seed of the generated scenario', low=0, high=2 ** 62)
    index: int = param(0, 'episode index of the generated scenario', low=0, high=2 ** 62)
    noise_seed: int = param(0, 'seed of strap strength and sensor noise', low=0,
                            high=2 ** 62)
    use_initial_joints: bool = param(False, 'start at initial_joints instead of the IK seed')
    initial_joints: Tuple[float, ...] = param(
        (0.0, 0.0, 0.0, 0.0, 0.0, 0.0), 'start configuration [rad] (with use_initial_joints)')
    seed_from_initial_joints: bool = param(False, 'with use_initial_joints: start the IK '
                                           'from initial_joints (a posture) instead of '
                                           'taking them as they are')
    tool_rotation_rpy: Tuple[float, float, float] = param(
        NORMAL_TOOL_RPY, 'start tool orientation relative to the strap plane (fixed-axis '
        'rpy [rad]; (pi, 0, 0): tool axis normal, into the plane; (pi/2, 0, 0): in the '
        'plane, along -y)')
    strap: ElasticStrapConfig = param(default_factory=ElasticStrapConfig)
    sensor: FTSensorConfig = param(default_factory=FTSensorConfig)
    arm: ArmSimConfig = param(default_factory=ArmSimConfig)

    def __post_init__(self) -> None:
        """Validate rates, seeds and the scenario source."""
        check_ranges(self)
        if not self.scenario_file and self.shape not in generators.SHAPES:
            raise ValueError(f'SimNodeConfig.shape must be one of {generators.SHAPES}, '
                             f'got {self.shape!r}')
        joints = tuple(float(v) for v in self.initial_joints)
        if not all(math.isfinite(v) for v in joints):
            raise ValueError(f'SimNodeConfig.initial_joints must be finite, got {joints!r}')
        object.__setattr__(self, 'initial_joints', joints)
        rpy = tuple(float(v) for v in self.tool_rotation_rpy)
        if len(rpy) != 3 or not all(math.isfinite(v) for v in rpy):
            raise ValueError('SimNodeConfig.tool_rotation_rpy must be 3 finite numbers, '
                             f'got {self.tool_rotation_rpy!r}')
        object.__setattr__(self, 'tool_rotation_rpy', rpy)
        for name, cls in (('strap', ElasticStrapConfig), ('sensor', FTSensorConfig),
                          ('arm', ArmSimConfig)):
            if not isinstance(getattr(self, name), cls):
                raise ValueError(f'SimNodeConfig.{name} must be a {cls.__name__}')


def select_scenario(config: SimNodeConfig, share_dir: Optional[str] = None) -> Scenario:
    """Return the configured scenario (file + name, or the generated episode)."""
    if not config.scenario_file:
        return generators.episode_scenario(config.shape, config.seed, config.index)
    path = config.scenario_file
    if not os.path.isabs(path) and not os.path.isfile(path) and share_dir:
        path = os.path.join(share_dir, 'config', 'scenarios', path)
    if not os.path.isfile(path):
        raise ValueError(f'scenario_file {config.scenario_file!r} does not exist')
    found = load_scenarios(path)
    if not config.scenario_name:
        if len(found) != 1:
            raise ValueError(f'{path}: scenario_name is empty and the file has {len(found)} '
                             f'scenarios: {[s.name for s in found]}')
        return found[0]
    for scenario in found:
        if scenario.name == config.scenario_name:
            return scenario
    raise ValueError(f'{path}: no scenario {config.scenario_name!r}; '
                     f'known: {[s.name for s in found]}')


def start_configuration(arm: ArmModel, tip, config: SimNodeConfig) -> np.ndarray:
    """
    Return q0 whose tip is ``tip`` (2,): IK, or ``initial_joints``; checked by FK.

    The IK holds the tool at ``tool_rotation_rpy`` relative to the strap plane
    and starts from its own postures, or from ``initial_joints`` with
    ``seed_from_initial_joints``.
    """
    seeds = None
    if config.use_initial_joints:
        q0 = np.asarray(config.initial_joints, dtype=float)
        if q0.shape != (arm.dof,):
            raise ValueError(f'initial_joints has {q0.size} values, the arm {arm.dof} joints')
        seeds = (q0,)
    if not config.use_initial_joints or config.seed_from_initial_joints:
        try:
            from velcro_controller.ik import seed_configuration
        except ImportError as err:
            raise ValueError('velcro_controller.ik is not available; set use_initial_joints '
                             f'and initial_joints ({err})') from None
        rotation = None if config.tool_rotation_rpy == NORMAL_TOOL_RPY \
            else rpy_matrix(config.tool_rotation_rpy)     # None: ik's own, bit for bit
        q0 = np.asarray(seed_configuration(arm, np.asarray(tip, dtype=float), rotation,
                                           seeds=seeds), dtype=float)
    error = float(np.linalg.norm(arm.tip_plane(q0) - np.asarray(tip, dtype=float)))
    if not math.isfinite(error) or error > START_TOLERANCE:
        raise ValueError(f'start configuration {q0.tolist()} puts the tip {error:.4g} m from '
                         f"the strap's initial tip (tolerance {START_TOLERANCE} m)")
    return q0


@dataclass(frozen=True, eq=False)
class WorldTick:
    """One tick's outputs: joints, tip, tool pose, wrench (tool frame) and the strap's tick."""

    q: np.ndarray
    qd: np.ndarray
    tip: np.ndarray
    tool_rotation: np.ndarray
    force: np.ndarray
    torque: np.ndarray
    strap: StrapTick
    dt: float


class SimWorld:
    """Arm + elastic strap + F/T sensor (see the module docstring)."""

    def __init__(self, config: SimNodeConfig, geometry: GeometryConfig,
                 scenario: Scenario, arm: Optional[ArmModel] = None,
                 q0: Optional[np.ndarray] = None) -> None:
        """Build the world; ``q0`` (else :func:`start_configuration`) starts the arm."""
        self.config = config
        self.geometry = geometry
        self.scenario = scenario
        self.arm_model = arm if arm is not None else ArmModel(geometry)
        strap_seq, sensor_seq = np.random.SeedSequence(config.noise_seed).spawn(2)
        self.strap = ElasticStrap(scenario, config.strap, np.random.default_rng(strap_seq))
        self.sensor = FTSensor(config.sensor, geometry, np.random.default_rng(sensor_seq))
        if q0 is None:
            q0 = start_configuration(self.arm_model, self.strap.tip, config)
        self.arm = ArmSim(self.arm_model, config.arm, q0)
        self._offset = np.asarray(geometry.tool_offset, dtype=float)
        self._tip = self.arm_model.tip_plane(self.arm.q)
        self.time = 0.0
        self.ticks = 0

    @property
    def tip(self) -> np.ndarray:
        """Return the arm's tip in the strap plane (2,) [m]."""
        return self._tip.copy()

    def strap_force(self) -> np.ndarray:
        """Return the strap's true in-plane pull on the tip (2,) [N]: T times tip -> hinge."""
        tension = self.strap.tension
        if tension <= 0.0:
            return np.zeros(2)
        direction = self.strap.hinge - self.strap.tip
        norm = float(np.hypot(direction[0], direction[1]))
        return tension * direction / norm

    def tick(self, dt: float) -> WorldTick:
        """Advance ``dt`` seconds (> 0) and return the outputs of this tick."""
        q = self.arm.step(dt)
        rotation, position = self.arm_model.frame_pose(q)
        tip = self.arm_model.plane.to_plane(position + rotation @ self._offset)
        speed = float(np.hypot(*(tip - self._tip))) / dt
        self._tip = tip
        strap_tick = self.strap.step(tip)
        force, torque = self.sensor.sample(self.strap_force(), rotation, speed, dt)
        self.time += dt
        self.ticks += 1
        return WorldTick(q=q, qd=self.arm.qd, tip=tip, tool_rotation=rotation, force=force,
                         torque=torque, strap=strap_tick, dt=dt)

    def surface_points(self, spacing: float = 0.005) -> np.ndarray:
        """Return the surface under the strap, (N, 3) in base_frame, for markers."""
        count = max(2, int(math.ceil(self.strap.strap_length / spacing)) + 1)
        s = np.linspace(0.0, self.strap.strap_length, count)
        return self._to_base(self.strap.surface.point(s))

    def attached_points(self, spacing: float = 0.005) -> np.ndarray:
        """Return the still-attached strap C([s_h, L]), (N, 3) in base_frame."""
        s0, s1 = self.strap.hinge_s, self.strap.strap_length
        count = max(2, int(math.ceil((s1 - s0) / spacing)) + 1)
        return self._to_base(self.strap.surface.point(np.linspace(s0, s1, count)))

    def peeled_points(self) -> np.ndarray:
        """Return hinge and tip, (2, 3) in base_frame (the peeled part, drawn straight)."""
        return self._to_base(np.stack([self.strap.hinge, self.strap.tip]))

    def _to_base(self, xy: np.ndarray) -> np.ndarray:
        plane = self.arm_model.plane
        return plane.origin + xy[:, :1] * plane.rotation[:, 0] + xy[:, 1:2] * plane.rotation[:, 1]
