# Copyright 2026 Velcro peeling maintainers. Licensed under the Apache License 2.0.
"""
Scenario files: a named surface plus the strap's length and initial peel.

File format (YAML, SI units, angles in degrees with ``_deg`` keys)::

    description: optional free text
    scenarios:
      - name: s_curve             # required, unique in the file
        description: optional     # free text
        tilt_deg: 10.0            # optional, default 0: rotation of the whole
                                  # surface about the strap's start (CCW +)
        strap_length: 0.60        # optional, default 0.60 m
        initial_peeled: 0.10      # optional, default 0.10 m
        initial_phi_deg: 90.0     # optional, default 90: world angle of the
                                  # peeled part at the start (paper, Sec. IV-A)
        segments:                 # required, from the strap's start, in order
          - {type: line, length: 0.15}
          - {type: arc, radius: 0.25, angle_deg: -40.0}

An arc's ``angle_deg`` is its signed turning angle, counter-clockwise positive:
negative is convex (bends away from the free side +y), positive concave; it
must be non-zero and at most 360 in magnitude. Every other key is rejected.

Every rejection is a ``ScenarioError`` whose message names the file, the
scenario (by name, or by index when the name is unusable) and the field, e.g.
``beyond.yaml: scenario 's_curve' (index 0): field 'segments[1].radius': must
be > 0, got -0.25``.
"""

from dataclasses import dataclass, field
import math
import os
from typing import Any, Dict, Iterable, List, Optional, Sequence, Tuple, Union

import numpy as np
from velcro_sim.surface import ArcSegment, LineSegment, Segment, Surface
import yaml

DEFAULT_STRAP_LENGTH = 0.60
DEFAULT_INITIAL_PEELED = 0.10
DEFAULT_INITIAL_PHI = math.pi / 2.0
MAX_ARC_ANGLE_DEG = 360.0
# A strap may end exactly at the end of its surface; this absorbs rounding in the sum.
LENGTH_TOLERANCE = 1e-9

_TOP_KEYS = {'scenarios', 'description'}
_REQUIRED_KEYS = {'name', 'segments'}
_OPTIONAL_KEYS = {'description', 'tilt_deg', 'strap_length', 'initial_peeled',
                  'initial_phi_deg'}
_SEGMENT_KEYS = {'line': ('length',), 'arc': ('radius', 'angle_deg')}


class ScenarioError(ValueError):
    """A scenario file or scenario is invalid; the message names file, scenario and field."""


def _fail(source: str, label: str, field_name: Optional[str], message: str) -> None:
    """Raise a ScenarioError with the standard location prefix."""
    parts = [source]
    if label:
        parts.append(f'scenario {label}')
    if field_name:
        parts.append(f'field {field_name!r}')
    raise ScenarioError(': '.join(parts + [message]))


@dataclass(frozen=True)
class Scenario:
    """
    A named surface with a strap on it (SI units, angles in rad).

    The strap lies on the surface from arc length 0 to ``strap_length``; at
    the start the part from 0 to ``initial_peeled`` is peeled and straight,
    at world angle ``initial_phi`` from the hinge to the tip.
    """

    name: str
    segments: Tuple[Segment, ...]
    tilt: float = 0.0
    strap_length: float = DEFAULT_STRAP_LENGTH
    initial_peeled: float = DEFAULT_INITIAL_PEELED
    initial_phi: float = DEFAULT_INITIAL_PHI
    description: str = ''
    _surface: Surface = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        """Validate the fields (ScenarioError naming the field) and build the surface."""
        object.__setattr__(self, 'segments', tuple(self.segments))
        label = repr(self.name)

        def fail(field_name: str, message: str) -> None:
            _fail('<Scenario>', label, field_name, message)

        if not isinstance(self.name, str) or not self.name:
            fail('name', f'must be a non-empty string, got {self.name!r}')
        if not isinstance(self.description, str):
            fail('description', f'must be a string, got {self.description!r}')
        for name in ('tilt', 'strap_length', 'initial_peeled', 'initial_phi'):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float, np.number)):
                fail(name, f'must be a number, got {value!r}')
            if not math.isfinite(float(value)):
                fail(name, f'must be finite, got {value!r}')
            object.__setattr__(self, name, float(value))
        if not self.segments:
            fail('segments', 'must be a non-empty list')
        for i, seg in enumerate(self.segments):
            if not isinstance(seg, (LineSegment, ArcSegment)):
                fail(f'segments[{i}]', f'must be a LineSegment or ArcSegment, got {seg!r}')
        surface = Surface(self.segments, self.tilt)
        _check_strap(self.strap_length, self.initial_peeled, surface.length, fail)
        object.__setattr__(self, '_surface', surface)

    def surface(self) -> Surface:
        """Return the (tilted) surface of this scenario."""
        return self._surface

    def to_dict(self) -> Dict[str, Any]:
        """Return the scenario in the file format (degrees, plain Python types)."""
        return to_dict(self)


def _check_strap(strap_length: float, initial_peeled: float, surface_length: float,
                 fail) -> None:
    """Check the strap's lengths against each other and the surface."""
    if strap_length <= 0.0:
        fail('strap_length', f'must be > 0, got {strap_length!r}')
    if initial_peeled <= 0.0 or initial_peeled >= strap_length:
        fail('initial_peeled',
             f'must be in (0, strap_length = {strap_length!r}), got {initial_peeled!r}')
    if strap_length > surface_length + LENGTH_TOLERANCE:
        fail('strap_length', f'{strap_length!r} m is longer than its surface '
             f'({surface_length!r} m, the sum of the segment lengths)')


def to_dict(scenario: Scenario) -> Dict[str, Any]:
    """Return ``scenario`` as a dict in the file format (degrees, plain Python types)."""
    segments: List[Dict[str, Any]] = []
    for seg in scenario.segments:
        if isinstance(seg, LineSegment):
            segments.append({'type': 'line', 'length': float(seg.length)})
        else:
            segments.append({'type': 'arc', 'radius': float(seg.radius),
                             'angle_deg': float(math.degrees(seg.angle))})
    out: Dict[str, Any] = {'name': scenario.name}
    if scenario.description:
        out['description'] = scenario.description
    out.update({
        'tilt_deg': float(math.degrees(scenario.tilt)),
        'strap_length': float(scenario.strap_length),
        'initial_peeled': float(scenario.initial_peeled),
        'initial_phi_deg': float(math.degrees(scenario.initial_phi)),
        'segments': segments,
    })
    return out


def dumps(scenarios: Iterable[Scenario], description: str = '') -> str:
    """Return YAML text for ``scenarios`` in the file format."""
    data: Dict[str, Any] = {}
    if description:
        data['description'] = description
    data['scenarios'] = [to_dict(sc) for sc in scenarios]
    return yaml.safe_dump(data, sort_keys=False, default_flow_style=None)


def dump(scenarios: Iterable[Scenario], path: Union[str, os.PathLike],
         description: str = '') -> None:
    """Write ``scenarios`` to the YAML file ``path`` (loadable by ``load_scenarios``)."""
    text = dumps(scenarios, description)
    with open(path, 'w', encoding='utf-8') as handle:
        handle.write(text)


def _number(value: Any, fail, field_name: str) -> float:
    """Return a finite float, or fail naming ``field_name``."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        hint = ''
        if isinstance(value, str):
            try:
                float(value)
                hint = ' (YAML 1.1 reads exponents without a dot as text: write 1.0e-3)'
            except ValueError:
                pass
        fail(field_name, f'must be a number, got {value!r}{hint}')
    value = float(value)
    if not math.isfinite(value):
        fail(field_name, f'must be finite, got {value!r}')
    return value


def _parse_segment(raw: Any, index: int, fail) -> Segment:
    """Build one segment from its mapping, failing with the field's name."""
    where = f'segments[{index}]'
    if not isinstance(raw, dict):
        fail(where, f'must be a mapping with a type, got {raw!r}')
    if 'type' not in raw:
        fail(f'{where}.type', 'missing (line or arc)')
    seg_type = raw['type']
    if seg_type not in _SEGMENT_KEYS:
        fail(f'{where}.type', f'unknown segment type {seg_type!r} (expected line or arc)')
    expected = _SEGMENT_KEYS[seg_type]
    for key in raw:
        if key != 'type' and key not in expected:
            fail(f'{where}.{key}', f'unknown key for type {seg_type} '
                 f'(expected type, {", ".join(expected)})')
    for key in expected:
        if key not in raw:
            fail(f'{where}.{key}', f'missing (required for type {seg_type})')
    if seg_type == 'line':
        length = _number(raw['length'], fail, f'{where}.length')
        if length <= 0.0:
            fail(f'{where}.length', f'must be > 0, got {length!r}')
        return LineSegment(length)
    radius = _number(raw['radius'], fail, f'{where}.radius')
    angle_deg = _number(raw['angle_deg'], fail, f'{where}.angle_deg')
    if radius <= 0.0:
        fail(f'{where}.radius', f'must be > 0, got {radius!r}')
    if angle_deg == 0.0 or abs(angle_deg) > MAX_ARC_ANGLE_DEG:
        fail(f'{where}.angle_deg',
             f'must be non-zero and within +-{MAX_ARC_ANGLE_DEG:g}, got {angle_deg!r}')
    return ArcSegment(radius, math.radians(angle_deg))


def _parse_scenario(raw: Any, index: int, source: str) -> Scenario:
    """Build one scenario from its mapping, failing with file, scenario and field."""
    label = f'#{index}'

    def fail(field_name: Optional[str], message: str) -> None:
        _fail(source, label, field_name, message)

    if not isinstance(raw, dict):
        fail(None, f'must be a mapping, got {type(raw).__name__}')
    name = raw.get('name')
    if isinstance(name, str) and name:
        label = f'{name!r} (index {index})'
    for key in raw:
        if key not in _REQUIRED_KEYS and key not in _OPTIONAL_KEYS:
            fail(str(key), 'unknown key (expected one of '
                 f'{", ".join(sorted(_REQUIRED_KEYS | _OPTIONAL_KEYS))})')
    for key in sorted(_REQUIRED_KEYS):
        if key not in raw:
            fail(key, 'missing')
    if not isinstance(name, str) or not name:
        fail('name', f'must be a non-empty string, got {name!r}')
    description = raw.get('description', '')
    if not isinstance(description, str):
        fail('description', f'must be a string, got {description!r}')
    tilt = math.radians(_number(raw.get('tilt_deg', 0.0), fail, 'tilt_deg'))
    strap_length = _number(raw.get('strap_length', DEFAULT_STRAP_LENGTH), fail, 'strap_length')
    initial_peeled = _number(raw.get('initial_peeled', DEFAULT_INITIAL_PEELED), fail,
                             'initial_peeled')
    initial_phi = math.radians(_number(raw.get('initial_phi_deg', 90.0), fail,
                                       'initial_phi_deg'))
    raw_segments = raw['segments']
    if not isinstance(raw_segments, list) or not raw_segments:
        fail('segments', f'must be a non-empty list, got {raw_segments!r}')
    segments = tuple(_parse_segment(item, i, fail) for i, item in enumerate(raw_segments))
    surface_length = sum(seg.arc_length for seg in segments)
    _check_strap(strap_length, initial_peeled, surface_length, fail)
    try:
        return Scenario(name=name, segments=segments, tilt=tilt, strap_length=strap_length,
                        initial_peeled=initial_peeled, initial_phi=initial_phi,
                        description=description)
    except ValueError as exc:  # Not expected after the checks above; keep the location.
        fail(None, str(exc))
    raise AssertionError('unreachable')


def scenarios_from_data(data: Any, source: str = '<data>') -> List[Scenario]:
    """
    Validate parsed YAML ``data`` (a mapping with ``scenarios``) and build the scenarios.

    ``source`` names the origin (usually the file) in error messages.
    """
    if not isinstance(data, dict):
        _fail(source, '', None, 'top level must be a mapping with a "scenarios" list, '
              f'got {type(data).__name__}')
    for key in data:
        if key not in _TOP_KEYS:
            _fail(source, '', str(key), 'unknown top-level key (expected scenarios, description)')
    if 'scenarios' not in data:
        _fail(source, '', 'scenarios', 'missing')
    items = data['scenarios']
    if not isinstance(items, list) or not items:
        _fail(source, '', 'scenarios', f'must be a non-empty list, got {items!r}')
    scenarios: List[Scenario] = []
    seen: Dict[str, int] = {}
    for index, raw in enumerate(items):
        scenario = _parse_scenario(raw, index, source)
        if scenario.name in seen:
            _fail(source, f'{scenario.name!r} (index {index})', 'name',
                  f'duplicate name (already used by index {seen[scenario.name]})')
        seen[scenario.name] = index
        scenarios.append(scenario)
    return scenarios


def loads(text: str, source: str = '<string>') -> List[Scenario]:
    """Parse YAML ``text`` and build its scenarios (see ``scenarios_from_data``)."""
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        _fail(source, '', None, f'not valid YAML: {exc}')
    return scenarios_from_data(data, source)


def load_scenarios(path: Union[str, os.PathLike]) -> List[Scenario]:
    """Load and validate every scenario of the YAML file ``path``."""
    source = os.fspath(path)
    try:
        with open(source, 'r', encoding='utf-8') as handle:
            text = handle.read()
    except OSError as exc:
        _fail(source, '', None, f'cannot read: {exc}')
    return loads(text, source)


def load_scenario(path: Union[str, os.PathLike], name: str) -> Scenario:
    """Return the scenario called ``name`` from the file ``path``."""
    for scenario in load_scenarios(path):
        if scenario.name == name:
            return scenario
    _fail(os.fspath(path), repr(name), 'name', 'no scenario with this name in the file')
    raise AssertionError('unreachable')


def scenarios_by_name(scenarios: Sequence[Scenario]) -> Dict[str, Scenario]:
    """Return a name -> scenario dict, preserving order."""
    return {sc.name: sc for sc in scenarios}
