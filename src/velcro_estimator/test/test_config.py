# Copyright 2026 Velcro peeling maintainers. Licensed under the Apache License 2.0.
"""config/estimator.yaml holds exactly the defaults of FilterConfig."""

from pathlib import Path

import pytest

from velcro_estimator import params
from velcro_estimator.particle_filter import FilterConfig

YAML = Path(__file__).resolve().parents[1] / 'config' / 'estimator.yaml'


def test_yaml_defaults_match_dataclass():
    yaml = pytest.importorskip('yaml')
    data = yaml.safe_load(YAML.read_text(encoding='utf-8'))
    values = params.flatten(data['velcro_estimator']['ros__parameters'])
    assert set(values) == {s.name for s in params.specs(FilterConfig)}
    assert values == params.to_params(FilterConfig())
    assert FilterConfig.from_yaml(str(YAML)) == FilterConfig()
    assert params.load(FilterConfig, str(YAML), ['velcro_estimator']) == FilterConfig()


def test_every_field_has_a_reason():
    for spec in params.specs(FilterConfig):
        assert spec.doc and not spec.doc.startswith('FilterConfig.'), spec.name


def test_yaml_errors_name_the_file(tmp_path):
    pytest.importorskip('yaml')
    bad = tmp_path / 'bad.yaml'
    bad.write_text('velcro_estimator:\n  ros__parameters:\n    sigma_bta: 0.1\n')
    with pytest.raises(ValueError, match='bad.yaml'):
        FilterConfig.from_yaml(str(bad))
    bad.write_text('velcro_estimator:\n  ros__parameters:\n    sigma_tip: -1.0\n')
    with pytest.raises(ValueError, match='bad.yaml'):
        FilterConfig.from_yaml(str(bad))
    bad.write_text('other_node: {}\n')
    with pytest.raises(ValueError, match='no section'):
        FilterConfig.from_yaml(str(bad))
