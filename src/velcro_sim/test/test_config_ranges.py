# Copyright 2026 Velcro peeling maintainers. Licensed under the Apache License 2.0.
"""Every ranged field of the configs that use params.check_ranges rejects out-of-range values."""

from dataclasses import fields

import pytest
from velcro_controller.force_loop import ForceLoopConfig
from velcro_estimator.estimator_core import EstimatorNodeConfig
from velcro_estimator.geometry import GeometryConfig
from velcro_sim.arm_sim import ArmSimConfig
from velcro_sim.elastic_strap import ElasticStrapConfig
from velcro_sim.ft_sensor import FTSensorConfig
from velcro_sim.sim_world import SimNodeConfig

CONFIGS = (ForceLoopConfig, EstimatorNodeConfig, GeometryConfig, ArmSimConfig,
           ElasticStrapConfig, FTSensorConfig, SimNodeConfig)


def _bad_values(f):
    low, high = f.metadata.get('low'), f.metadata.get('high')
    if low is not None:
        yield low - max(1.0, abs(low))
    if high is not None:
        yield high + max(1.0, abs(high))
    yield float('nan')


@pytest.mark.parametrize('cls', CONFIGS, ids=lambda c: c.__name__)
def test_ranged_fields_reject_values_outside(cls):
    ranged = [f for f in fields(cls) if f.metadata.get('low') is not None
              or f.metadata.get('high') is not None]
    assert ranged, f'{cls.__name__} has no ranged field'
    cls()  # the defaults are valid
    for f in ranged:
        for value in _bad_values(f):
            with pytest.raises(ValueError, match=rf'{cls.__name__}\.{f.name} must be'):
                cls(**{f.name: value})
