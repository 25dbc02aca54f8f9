# Copyright 2026 Velcro peeling maintainers. Licensed under the Apache License 2.0.
"""
Declare a config dataclass as a node's ROS 2 parameters, and keep it validated.

The one helper every node uses (the specs come from
:mod:`velcro_estimator.params`): each field becomes a parameter with a
descriptor (description, range), its default the dataclass default, its name
the YAML key, so ``--params-file config/<node>.yaml`` works unchanged.  The
values are validated through the dataclass at start-up (an invalid value
raises ``ValueError`` naming the parameter) and on every change (the change is
rejected with the reason).  It needs a node object but imports only
``rcl_interfaces``, never rclpy.
"""

from __future__ import annotations

import sys
from typing import Any, Callable, Optional

from rcl_interfaces.msg import (
    FloatingPointRange, IntegerRange, ParameterDescriptor, SetParametersResult)

from velcro_estimator import params

_BIG = sys.float_info.max
_BIG_INT = 2 ** 62


def _descriptor(spec: params.ParamSpec) -> ParameterDescriptor:
    text = spec.doc + (' [deg]' if spec.deg else '')
    descriptor = ParameterDescriptor(description=text)
    if spec.low is None and spec.high is None:
        return descriptor
    if isinstance(spec.default, bool):
        return descriptor
    if isinstance(spec.default, int):
        descriptor.integer_range = [IntegerRange(
            from_value=int(spec.low) if spec.low is not None else -_BIG_INT,
            to_value=int(spec.high) if spec.high is not None else _BIG_INT, step=0)]
    elif isinstance(spec.default, float):
        descriptor.floating_point_range = [FloatingPointRange(
            from_value=float(spec.low) if spec.low is not None else -_BIG,
            to_value=float(spec.high) if spec.high is not None else _BIG, step=0.0)]
    return descriptor


def declare_config(node, cls, on_change: Optional[Callable[[Any], None]] = None):
    """
    Declare every parameter of ``cls`` on ``node`` and return the validated config.

    ``on_change(new_config)`` is called on a valid runtime change and may refuse
    it by raising ``ValueError``; invalid or refused changes are rejected
    (``SetParametersResult.successful = False`` with the reason) and leave the
    config as it was.
    """
    specs = params.specs(cls)
    for spec in specs:
        node.declare_parameter(spec.name, spec.default, _descriptor(spec))
    values = {spec.name: node.get_parameter(spec.name).value for spec in specs}
    config = params.from_params(cls, values, source=f'node {node.get_name()}')
    state = {'config': config}
    names = {spec.name for spec in specs}

    def check(changes) -> SetParametersResult:
        mine = {p.name: p.value for p in changes if p.name in names}
        if not mine:
            return SetParametersResult(successful=True)
        try:
            new = params.from_params(cls, mine, source='parameter change', base=state['config'])
            if on_change is not None:
                on_change(new)     # may refuse with ValueError (e.g. while moving)
        except ValueError as err:
            return SetParametersResult(successful=False, reason=str(err))
        state['config'] = new
        return SetParametersResult(successful=True)

    node.add_on_set_parameters_callback(check)
    return config
