# Copyright 2026 Velcro peeling maintainers. Licensed under the Apache License 2.0.
"""Config dataclasses <-> ROS parameters: names, degrees, nesting, files, validation."""

from dataclasses import dataclass
import math

import pytest

from velcro_estimator import params
from velcro_estimator.params import param


@dataclass(frozen=True)
class Inner:
    decay: float = param(0.8, 'decay of old points', low=0.0, high=1.0)

    def __post_init__(self):
        if not 0.0 <= self.decay <= 1.0:
            raise ValueError(f'decay must be in [0, 1], got {self.decay!r}')


@dataclass(frozen=True)
class Outer:
    angle: float = param(math.pi / 4, 'an angle', low=0.0, high=math.pi / 2, deg=True)
    count: int = param(3, 'a count', low=1, high=10)
    name: str = param('x', 'a name')
    vector: tuple = param((0.0, 1.0), 'a vector')
    inner: Inner = param(default_factory=Inner)


def test_specs_flatten_nested_and_convert_degrees():
    by_name = {s.name: s for s in params.specs(Outer)}
    assert set(by_name) == {'angle_deg', 'count', 'name', 'vector', 'inner.decay'}
    assert by_name['angle_deg'].default == pytest.approx(45.0)
    assert by_name['angle_deg'].high == pytest.approx(90.0)
    assert by_name['vector'].default == [0.0, 1.0]
    assert by_name['inner.decay'].doc == 'decay of old points'


def test_round_trip_through_parameters():
    config = Outer(angle=0.3, count=5, name='y', vector=(2.0, 3.0), inner=Inner(0.5))
    values = params.to_params(config)
    assert values['angle_deg'] == pytest.approx(math.degrees(0.3))
    assert params.from_params(Outer, values) == config


def test_unknown_and_invalid_values_name_the_parameter():
    with pytest.raises(ValueError, match='unknown parameter.*angel_deg'):
        params.from_params(Outer, {'angel_deg': 10.0})
    with pytest.raises(ValueError, match='decay must be in'):
        params.from_params(Outer, {'inner.decay': 2.0}, source='test')


def test_runtime_change_keeps_other_values():
    base = Outer(count=7)
    changed = params.from_params(Outer, {'angle_deg': 10}, base=base)
    assert changed.count == 7 and changed.angle == pytest.approx(math.radians(10.0))


def test_parameter_file_merges_wildcard_and_node_sections(tmp_path):
    path = tmp_path / 'p.yaml'
    path.write_text('/**:\n  ros__parameters:\n    count: 2\n    other: 1\n'
                    'node_a:\n  ros__parameters:\n    count: 4\n    inner:\n      decay: 0.25\n')
    config = params.load(Outer, str(path), ['node_a'])
    assert config.count == 4 and config.inner.decay == 0.25
    assert params.load(Outer, str(path), ['node_b']).count == 2
    path.write_text('node_c: {}\n')
    with pytest.raises(ValueError, match='ros__parameters'):
        params.read_params_file(str(path), ['node_c'])


@dataclass(frozen=True)
class Ranged:
    angle: float = param(0.5, 'an angle', low=0.0, high=math.pi / 2, deg=True)
    count: int = param(3, 'a count', low=1, high=10)
    gain: float = param(1.0, 'a gain', low=0.0)
    name: str = param('x', 'no range: not checked')

    def __post_init__(self):
        params.check_ranges(self)


def test_check_ranges_names_field_range_and_value():
    with pytest.raises(ValueError, match=r'Ranged\.count must be an integer in \[1, 10\], '
                                         r'got 11'):
        Ranged(count=11)
    with pytest.raises(ValueError, match=r'Ranged\.angle must be a number in '
                                         r'\[0\.0, 1\.5707963267948966\] rad \(\[0, 90\] deg\), '
                                         r'got -0\.1'):
        Ranged(angle=-0.1)
    with pytest.raises(ValueError, match=r'Ranged\.gain must be a number in \[0\.0, inf\]'):
        Ranged(gain=-1.0)
    for bad in (math.nan, math.inf, True, '1.0', None):
        with pytest.raises(ValueError, match=r'Ranged\.gain must be a number'):
            Ranged(gain=bad)
    with pytest.raises(ValueError, match=r'Ranged\.count must be an integer'):
        Ranged(count=2.5)


def test_check_ranges_stores_int_and_float():
    config = Ranged(angle=1, count=4.0, gain=2)
    assert type(config.angle) is float and type(config.gain) is float and config.gain == 2.0
    assert type(config.count) is int and config.count == 4
    assert Ranged(name=None).name is None
    assert Ranged(gain=1e300).gain == 1e300


def test_load_files_merges_later_wins_and_skips_files_without_the_node(tmp_path):
    from velcro_estimator.params import load_files, read_params_files
    from velcro_estimator.geometry import GeometryConfig

    first = tmp_path / 'a.yaml'
    first.write_text('/**:\n  ros__parameters:\n    initial_peeled: 0.12\n'
                     '    force_sign: -1.0\n    not_a_geometry_key: 3\n')
    other = tmp_path / 'b.yaml'
    other.write_text('someone_else:\n  ros__parameters:\n    initial_peeled: 0.5\n')
    last = tmp_path / 'c.yaml'
    last.write_text('velcro_sim:\n  ros__parameters:\n    initial_peeled: 0.15\n')
    files = [str(first), str(other), str(last)]
    assert read_params_files(files, 'velcro_sim')['initial_peeled'] == 0.15
    geometry = load_files(GeometryConfig, files, 'velcro_sim', force_sign=1.0)
    assert geometry.initial_peeled == 0.15 and geometry.force_sign == 1.0
    assert load_files(GeometryConfig, files[:2], 'velcro_sim').force_sign == -1.0
