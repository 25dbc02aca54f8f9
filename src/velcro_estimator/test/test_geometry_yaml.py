# Copyright 2026 Velcro peeling maintainers. Licensed under the Apache License 2.0.
"""config/geometry.yaml holds exactly the defaults of GeometryConfig, in a /** section."""

from pathlib import Path

import pytest

from velcro_estimator import params
from velcro_estimator.geometry import GeometryConfig

YAML = Path(__file__).resolve().parents[1] / 'config' / 'geometry.yaml'


def test_geometry_yaml_equals_dataclass_defaults():
    yaml = pytest.importorskip('yaml')
    data = yaml.safe_load(YAML.read_text(encoding='utf-8'))
    assert list(data) == ['/**']
    values = data['/**']['ros__parameters']
    assert set(values) == set(params.to_params(GeometryConfig()))
    assert params.load(GeometryConfig, str(YAML), ['velcro_force_loop']) == GeometryConfig()
    assert params.to_params(GeometryConfig()) == {
        k: (list(v) if isinstance(v, tuple) else v) for k, v in values.items()}
