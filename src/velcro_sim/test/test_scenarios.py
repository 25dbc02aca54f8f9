# Copyright 2026 Velcro peeling maintainers. Licensed under the Apache License 2.0.
"""Tests of velcro_sim.scenarios: shipped files, validation messages, round trip."""

import math
import pathlib

import pytest

from velcro_sim.scenarios import (
    ArcSegment, dump, LineSegment, load_scenario, load_scenarios, Scenario, ScenarioError,
)

REPO = pathlib.Path(__file__).resolve().parents[3]
SCENARIO_DIR = REPO / 'config' / 'scenarios'

GOOD = """
scenarios:
  - name: s_curve
    tilt_deg: 10.0
    strap_length: 0.60
    initial_peeled: 0.10
    segments:
      - {type: line, length: 0.15}
      - {type: arc, radius: 0.25, angle_deg: -40.0}
      - {type: arc, radius: 0.25, angle_deg: 40.0}
      - {type: line, length: 0.20}
"""


def _write(tmp_path, text, name='bad.yaml'):
    path = tmp_path / name
    path.write_text(text)
    return path


def test_brief_format_loads_exactly(tmp_path):
    (scenario,) = load_scenarios(_write(tmp_path, GOOD, 'good.yaml'))
    assert scenario.name == 's_curve'
    assert scenario.tilt == pytest.approx(math.radians(10.0))
    assert scenario.strap_length == 0.60 and scenario.initial_peeled == 0.10
    assert scenario.initial_phi == pytest.approx(math.pi / 2)
    assert scenario.segments == (LineSegment(0.15), ArcSegment(0.25, math.radians(-40.0)),
                                 ArcSegment(0.25, math.radians(40.0)), LineSegment(0.20))
    assert scenario.surface().length == pytest.approx(0.35 + 0.5 * math.radians(40.0))


def test_beyond_paper_file():
    scenarios = {sc.name: sc for sc in load_scenarios(SCENARIO_DIR / 'beyond_paper.yaml')}
    for name in ('s_curve', 'double_corner', 'concave_arc', 'cylinder_wrap', 'steep_tilt'):
        assert name in scenarios
    for sc in scenarios.values():
        assert sc.surface().length >= sc.strap_length
    corners = [seg for seg in scenarios['double_corner'].segments if isinstance(seg, ArcSegment)]
    assert len(corners) == 2
    assert all(seg.angle == pytest.approx(-math.pi / 2) for seg in corners)
    assert all(seg.angle > 0 for seg in scenarios['concave_arc'].segments
               if isinstance(seg, ArcSegment))
    wrap = [seg for seg in scenarios['cylinder_wrap'].segments if isinstance(seg, ArcSegment)]
    assert wrap and all(seg.angle < 0 and seg.radius <= 0.1 for seg in wrap)
    assert abs(scenarios['steep_tilt'].tilt) > math.radians(60.0)


def test_paper_examples_file():
    scenarios = {sc.name: sc for sc in load_scenarios(SCENARIO_DIR / 'paper_examples.yaml')}
    arc = [seg for seg in scenarios['paper_arc_r25'].segments if isinstance(seg, ArcSegment)]
    corner = [seg for seg in scenarios['paper_corner_r15'].segments
              if isinstance(seg, ArcSegment)]
    assert [seg.radius for seg in arc] == [0.25]
    assert [seg.radius for seg in corner] == [0.15]
    assert corner[0].angle == pytest.approx(-math.pi / 2)
    for sc in scenarios.values():
        assert sc.strap_length == 0.60 and sc.initial_peeled == 0.10
        assert sc.surface().length >= sc.strap_length
        assert sc.initial_phi == pytest.approx(math.pi / 2)
    assert load_scenario(SCENARIO_DIR / 'paper_examples.yaml', 'paper_arc_r25').name \
        == 'paper_arc_r25'


def test_dump_round_trip(tmp_path):
    scenarios = load_scenarios(SCENARIO_DIR / 'beyond_paper.yaml')
    path = tmp_path / 'round.yaml'
    dump(scenarios, path, description='round trip')
    again = load_scenarios(path)
    assert [sc.name for sc in again] == [sc.name for sc in scenarios]
    for a, b in zip(scenarios, again):
        assert b.tilt == pytest.approx(a.tilt, abs=1e-12)
        assert b.initial_phi == pytest.approx(a.initial_phi, abs=1e-12)
        assert (b.strap_length, b.initial_peeled) == (a.strap_length, a.initial_peeled)
        for sa, sb in zip(a.segments, b.segments):
            assert type(sa) is type(sb)
            if isinstance(sa, ArcSegment):
                assert sb.radius == sa.radius
                assert sb.angle == pytest.approx(sa.angle, abs=1e-12)
            else:
                assert sb.length == sa.length
    assert a.to_dict()['segments'][0]['type'] == 'line'


def _scenario(body, name='demo'):
    """Return a file text with one scenario named ``name`` and the YAML ``body`` lines."""
    return 'scenarios:\n  - name: %s\n' % name + ''.join('    %s\n' % line for line in body)


SEGS = ['segments:', '  - {type: line, length: 0.65}']

# (file text, expected field, expected scenario label)
BAD_SCENARIOS = {
    'unknown_segment_type': (_scenario(['segments:', '  - {type: spline, length: 0.7}']),
                             'segments[0].type', "'demo'"),
    'segment_type_missing': (_scenario(['segments:', '  - {length: 0.7}']),
                             'segments[0].type', "'demo'"),
    'segment_not_mapping': (_scenario(['segments:', '  - 0.7']), 'segments[0]', "'demo'"),
    'unknown_segment_key': (_scenario(['segments:', '  - {type: line, length: 0.7, width: 1}']),
                            'segments[0].width', "'demo'"),
    'arc_missing_radius': (_scenario(['segments:', '  - {type: line, length: 0.7}',
                                      '  - {type: arc, angle_deg: 10}']),
                           'segments[1].radius', "'demo'"),
    'arc_angle_in_rad_key': (_scenario(['segments:', '  - {type: arc, radius: 1, angle: 1}']),
                             'segments[0].angle', "'demo'"),
    'negative_length': (_scenario(['segments:', '  - {type: line, length: -0.7}']),
                        'segments[0].length', "'demo'"),
    'zero_length': (_scenario(['segments:', '  - {type: line, length: 0.0}', SEGS[1]]),
                    'segments[0].length', "'demo'"),
    'negative_radius': (_scenario(SEGS + ['  - {type: arc, radius: -0.2, angle_deg: 10}']),
                        'segments[1].radius', "'demo'"),
    'zero_radius': (_scenario(SEGS + ['  - {type: arc, radius: 0, angle_deg: 10}']),
                    'segments[1].radius', "'demo'"),
    'zero_arc_angle': (_scenario(SEGS + ['  - {type: arc, radius: 0.2, angle_deg: 0}']),
                       'segments[1].angle_deg', "'demo'"),
    'nan_length': (_scenario(['segments:', '  - {type: line, length: .nan}']),
                   'segments[0].length', "'demo'"),
    'inf_radius': (_scenario(SEGS + ['  - {type: arc, radius: .inf, angle_deg: 10}']),
                   'segments[1].radius', "'demo'"),
    'nan_angle': (_scenario(SEGS + ['  - {type: arc, radius: 0.2, angle_deg: .nan}']),
                  'segments[1].angle_deg', "'demo'"),
    'nan_tilt': (_scenario(['tilt_deg: .nan'] + SEGS), 'tilt_deg', "'demo'"),
    'inf_strap_length': (_scenario(['strap_length: .inf'] + SEGS), 'strap_length', "'demo'"),
    'nan_initial_peeled': (_scenario(['initial_peeled: .nan'] + SEGS), 'initial_peeled',
                           "'demo'"),
    'nan_initial_phi': (_scenario(['initial_phi_deg: -.inf'] + SEGS), 'initial_phi_deg',
                        "'demo'"),
    'string_length': (_scenario(['segments:', '  - {type: line, length: long}']),
                      'segments[0].length', "'demo'"),
    'exponent_without_dot': (_scenario(['segments:', '  - {type: line, length: 65e-2}']),
                             'segments[0].length', "'demo'"),
    'bool_tilt': (_scenario(['tilt_deg: true'] + SEGS), 'tilt_deg', "'demo'"),
    'list_strap_length': (_scenario(['strap_length: [0.6]'] + SEGS), 'strap_length', "'demo'"),
    'unknown_scenario_key': (_scenario(['tilt: 0.1'] + SEGS), 'tilt', "'demo'"),
    'missing_segments': (_scenario(['tilt_deg: 1.0']), 'segments', "'demo'"),
    'empty_segments': (_scenario(['segments: []']), 'segments', "'demo'"),
    'segments_not_list': (_scenario(['segments: {type: line, length: 0.7}']), 'segments',
                          "'demo'"),
    'missing_name': ('scenarios:\n  - segments:\n    - {type: line, length: 0.7}\n',
                     'name', '#0'),
    'numeric_name': ('scenarios:\n  - name: 3\n    segments:\n    - {type: line, length: 0.7}\n',
                     'name', '#0'),
    'initial_peeled_zero': (_scenario(['initial_peeled: 0.0'] + SEGS), 'initial_peeled',
                            "'demo'"),
    'initial_peeled_negative': (_scenario(['initial_peeled: -0.1'] + SEGS), 'initial_peeled',
                                "'demo'"),
    'initial_peeled_equal_strap': (_scenario(['initial_peeled: 0.6'] + SEGS), 'initial_peeled',
                                   "'demo'"),
    'initial_peeled_above_strap': (_scenario(['initial_peeled: 0.7'] + SEGS), 'initial_peeled',
                                   "'demo'"),
    'strap_zero': (_scenario(['strap_length: 0.0'] + SEGS), 'strap_length', "'demo'"),
    'strap_longer_than_surface': (_scenario(['strap_length: 0.66'] + SEGS), 'strap_length',
                                  "'demo'"),
    'duplicate_names': (_scenario(SEGS) + '  - name: demo\n' + ''.join(
        '    %s\n' % line for line in SEGS), 'name', "'demo' (index 1)"),
    'second_scenario_bad': (_scenario(SEGS, 'first') + '  - name: second\n    segments:\n'
                            '    - {type: line, length: -1}\n', 'segments[0].length',
                            "'second' (index 1)"),
}


@pytest.mark.parametrize('case', sorted(BAD_SCENARIOS))
def test_bad_scenario_rejected_with_file_scenario_and_field(tmp_path, case):
    text, field, label = BAD_SCENARIOS[case]
    path = _write(tmp_path, text, f'{case}.yaml')
    with pytest.raises(ScenarioError) as info:
        load_scenarios(path)
    message = str(info.value)
    assert str(path) in message
    assert f'scenario {label}' in message
    assert f"field '{field}'" in message


BAD_FILES = {
    'empty_file': ('', None),
    'top_level_list': ('- name: demo\n', None),
    'top_level_scalar': ('42\n', None),
    'no_scenarios_key': ('description: nothing\n', 'scenarios'),
    'unknown_top_key': ('scenario:\n  - name: demo\n', 'scenario'),
    'scenarios_not_list': ('scenarios: {name: demo}\n', 'scenarios'),
    'scenarios_empty': ('scenarios: []\n', 'scenarios'),
    'scenario_not_mapping': ('scenarios:\n  - demo\n', None),
    'invalid_yaml': ('scenarios: [\n', None),
}


@pytest.mark.parametrize('case', sorted(BAD_FILES))
def test_bad_top_level_structure_rejected(tmp_path, case):
    text, field = BAD_FILES[case]
    path = _write(tmp_path, text, f'{case}.yaml')
    with pytest.raises(ScenarioError) as info:
        load_scenarios(path)
    assert str(path) in str(info.value)
    if field is not None:
        assert f"field '{field}'" in str(info.value)


def test_missing_file_is_a_scenario_error(tmp_path):
    with pytest.raises(ScenarioError, match='cannot read'):
        load_scenarios(tmp_path / 'nope.yaml')


def test_scenario_constructor_validates():
    with pytest.raises(ScenarioError, match="'strap_length'"):
        Scenario('long', (LineSegment(0.5),), strap_length=0.6)
    with pytest.raises(ScenarioError, match="'initial_peeled'"):
        Scenario('peel', (LineSegment(0.7),), initial_peeled=0.6)
    with pytest.raises(ScenarioError, match="'tilt'"):
        Scenario('nan', (LineSegment(0.7),), tilt=float('nan'))
    with pytest.raises(ScenarioError, match="'segments'"):
        Scenario('empty', ())
    assert isinstance(ScenarioError('x'), ValueError)
