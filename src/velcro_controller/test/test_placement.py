# Copyright 2026 Velcro peeling maintainers. Licensed under the Apache License 2.0.
"""
The default placement keeps the generated episodes' tips reachable by the IK.

Every tip of Full-Obs episodes of the paper's generators (10 configurations
per shape, seed 0) is solved with the default tool orientation.  The UR5
cannot reach them all: the tips span about 1.4 m x 1.9 m, its annulus of
reach with the tool pointing down is 0.11 .. 0.91 m about the base axis.  The
test pins the measured coverage (fractions of tips and of whole episodes,
with margins) so that a worse placement fails, and checks that every tip
inside the annulus with margins is solved by the IK.
"""

import math

import numpy as np
import pytest

from velcro_controller.ik import IKSolver, seed_configuration
from velcro_estimator.arm_kinematics import ArmModel
from velcro_estimator.geometry import GeometryConfig

pytest.importorskip('velcro_eval')
pytest.importorskip('velcro_sim')

from velcro_eval.episode import EpisodeConfig, make_rngs, run_episode  # noqa: E402
from velcro_sim import generators  # noqa: E402

PER_SHAPE = 10


def _episode_tips(shape: str, index: int) -> np.ndarray:
    rngs = make_rngs(0, shape, index)
    scenario = generators.generate(shape, rngs['scenario'])
    result = run_episode(scenario, 'full_obs', rngs, EpisodeConfig(record_trace=True),
                         shape, index)
    true = result.trace['true']
    return true[:, 0:2] + true[:, 4:5] * np.stack([np.cos(true[:, 3]), np.sin(true[:, 3])], 1)


def _reachable(arm, solver, rotation, tips, distance):
    out, q = [], None
    for xy, dist in zip(tips, distance):
        result = solver.solve_plane(xy, rotation, q) if q is not None else None
        if result is not None and result.success:
            q = result.q
            out.append(True)
            continue
        if not 0.09 <= dist <= 0.93:
            # Far outside the measured annulus: the warm-started solve failed;
            # skip the (slow) multi-seed search.
            out.append(False)
            continue
        try:
            q = seed_configuration(arm, xy, solver=solver)
            out.append(True)
        except ValueError:
            out.append(False)
    return np.array(out)


@pytest.mark.parametrize('shape', generators.SHAPES)
def test_generated_tips_are_reachable(shape):
    arm = ArmModel(GeometryConfig())
    solver = IKSolver(arm)
    rotation = solver.tool_rotation_base()
    centre = arm.plane.to_plane(np.zeros(3))
    reached, episodes_ok = [], 0
    for index in range(PER_SHAPE):
        tips = _episode_tips(shape, index)
        distance = np.hypot(*(tips - centre).T)
        ok = _reachable(arm, solver, rotation, tips, distance)
        inside = (distance >= 0.12) & (distance <= 0.89)
        assert np.all(ok[inside]), f'{shape} {index}: a tip inside the annulus failed'
        reached.append(ok)
        episodes_ok += bool(ok.all())
    fraction = float(np.mean(np.concatenate(reached)))
    print(f'{shape}: {fraction:.3f} of tips reachable, {episodes_ok}/{PER_SHAPE} episodes')
    # Measured with the default placement: flat 0.856 / 2, arc 0.940 / 7, corner 0.972 / 8
    # (of 10 episodes; over 40 per shape: flat 21, arc 25, corner 35 fully reachable).
    assert fraction >= {'flat': 0.84, 'arc': 0.93, 'corner': 0.96}[shape]
    assert episodes_ok >= {'flat': 2, 'arc': 7, 'corner': 8}[shape]
    assert math.isfinite(fraction)
