# Copyright 2026 Velcro peeling maintainers. Licensed under the Apache License 2.0.
"""
Configuration dataclasses as ROS 2 parameters, without ROS.

A config is a frozen dataclass that validates itself in ``__post_init__``.
Its fields carry their parameter description in ``metadata`` (made by
:func:`param`): a one-line reason to exist, an optional range, and whether
the parameter is given in degrees (the field stays in radians; the parameter
is named ``<field>_deg``).  A field whose type is itself such a dataclass
becomes a group of dotted parameters (``theta_fit.decay``), as ROS 2 maps a
nested YAML mapping.

This module turns a config class into parameter specs (name, default, doc,
range), and a flat mapping of parameter values back into a validated config;
:mod:`velcro_estimator.ros_params` declares the specs on a node.  The YAML
files in ``config/`` are ROS 2 parameter files (``node: ros__parameters:``,
or ``/**:`` for values every node reads).
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields, is_dataclass, MISSING
import math
import numbers
from typing import Any, Dict, Iterable, List, Mapping, Optional, Sequence, Tuple

DEG_SUFFIX = '_deg'


def param(default: Any = MISSING, doc: str = '', *, low: Optional[float] = None,
          high: Optional[float] = None, deg: bool = False, default_factory: Any = MISSING):
    """Return a dataclass field with its parameter description (range in field units)."""
    meta = {'doc': doc, 'low': low, 'high': high, 'deg': deg}
    if default_factory is not MISSING:
        return field(default_factory=default_factory, metadata=meta)
    return field(default=default, metadata=meta)


def check_ranges(config) -> None:
    """
    Validate every field of a config dataclass that :func:`param` gave a range.

    The one range check of every config's ``__post_init__``: such a field must
    be a finite real number (not a bool) in [low, high] (field units; a
    ``deg`` field's message gives degrees too), and an integer when its
    default is an int.  The value is stored as ``int`` or ``float`` (also on
    frozen dataclasses).  Raises ``ValueError`` naming ``Class.field``, the
    range and the value.  Fields without a range and cross-field rules are
    left to the caller.
    """
    for f in fields(config):
        meta = f.metadata or {}
        low, high = meta.get('low'), meta.get('high')
        if low is None and high is None:
            continue
        value = getattr(config, f.name)
        where = f'{type(config).__name__}.{f.name}'
        span = f'[{"-inf" if low is None else low}, {"inf" if high is None else high}]'
        if meta.get('deg'):
            span += (f' rad ([{"-inf" if low is None else f"{math.degrees(low):g}"}, '
                     f'{"inf" if high is None else f"{math.degrees(high):g}"}] deg)')
        default = _default(f)
        integer = isinstance(default, int) and not isinstance(default, bool)
        kind = 'an integer' if integer else 'a number'
        if isinstance(value, bool) or not isinstance(value, numbers.Real):
            raise ValueError(f'{where} must be {kind} in {span}, got {value!r}')
        number = float(value)
        if not math.isfinite(number) or (low is not None and value < low) \
                or (high is not None and value > high) \
                or (integer and not number.is_integer()):
            raise ValueError(f'{where} must be {kind} in {span}, got {value!r}')
        object.__setattr__(config, f.name, int(value) if integer else number)


@dataclass(frozen=True)
class ParamSpec:
    """One ROS parameter of a config field; default and range in parameter units."""

    name: str
    path: Tuple[str, ...]
    default: Any
    doc: str
    low: Optional[float] = None
    high: Optional[float] = None
    deg: bool = False

    def to_field(self, value: Any) -> Any:
        """Convert a parameter value to the field's units (degrees -> radians, lists -> tuples)."""
        if self.deg:
            if isinstance(value, (list, tuple)):
                return tuple(math.radians(float(v)) for v in value)
            return math.radians(float(value))
        if isinstance(value, (list, tuple)):
            floats = bool(self.default) and all(isinstance(d, float) for d in self.default)
            return tuple(float(v) for v in value) if floats else tuple(value)
        if isinstance(self.default, float) and isinstance(value, int) \
                and not isinstance(value, bool):
            return float(value)
        return value


def _default(f) -> Any:
    if f.default is not MISSING:
        return f.default
    if f.default_factory is not MISSING:
        return f.default_factory()
    raise TypeError(f'field {f.name} has no default')


def _to_param_units(value: Any, deg: bool) -> Any:
    if deg:
        if isinstance(value, (list, tuple)):
            return [math.degrees(float(v)) for v in value]
        return math.degrees(float(value))
    if isinstance(value, tuple):
        return list(value)
    return value


def specs(cls, prefix: str = '', path: Tuple[str, ...] = ()) -> List[ParamSpec]:
    """Return the parameter specs of a config class (nested dataclasses flattened)."""
    out: List[ParamSpec] = []
    for f in fields(cls):
        meta = f.metadata or {}
        default = _default(f)
        if is_dataclass(default):
            out.extend(specs(type(default), prefix + f.name + '.', path + (f.name,)))
            continue
        deg = bool(meta.get('deg', False))
        name = prefix + f.name + (DEG_SUFFIX if deg else '')
        low, high = meta.get('low'), meta.get('high')
        if deg:
            low = None if low is None else math.degrees(low)
            high = None if high is None else math.degrees(high)
        out.append(ParamSpec(name=name, path=path + (f.name,),
                             default=_to_param_units(default, deg),
                             doc=meta.get('doc') or f'{cls.__name__}.{f.name}',
                             low=low, high=high, deg=deg))
    return out


def to_params(config) -> Dict[str, Any]:
    """Return ``{parameter name: value}`` of a config instance (parameter units)."""
    out = {}
    for spec in specs(type(config)):
        value = config
        for part in spec.path:
            value = getattr(value, part)
        out[spec.name] = _to_param_units(value, spec.deg)
    return out


def from_params(cls, values: Mapping[str, Any], source: str = 'parameters',
                base: Any = None):
    """
    Build a validated ``cls`` from ``{parameter name: value}`` (missing: the default).

    ``base`` (an instance) supplies the values not given.  Unknown names and
    invalid values raise ``ValueError`` naming ``source`` and the parameter.
    """
    by_name = {s.name: s for s in specs(cls)}
    unknown = sorted(set(values) - set(by_name))
    if unknown:
        raise ValueError(f'{source}: unknown parameter(s) {unknown} for {cls.__name__}; '
                         f'known: {sorted(by_name)}')
    tree: Dict[str, Any] = {}
    for name, value in values.items():
        spec = by_name[name]
        node = tree
        for part in spec.path[:-1]:
            node = node.setdefault(part, {})
        node[spec.path[-1]] = spec.to_field(value)
    try:
        return _build(cls, tree, base)
    except (TypeError, ValueError) as err:
        raise ValueError(f'{source}: {err}') from None


def _build(cls, tree: Mapping[str, Any], base: Any):
    kwargs = {}
    for f in fields(cls):
        current = getattr(base, f.name) if base is not None else _default(f)
        if f.name not in tree:
            continue
        if is_dataclass(current):
            kwargs[f.name] = _build(type(current), tree[f.name], current)
        else:
            kwargs[f.name] = tree[f.name]
    if base is not None:
        from dataclasses import replace
        return replace(base, **kwargs)
    return cls(**kwargs)


def flatten(mapping: Mapping[str, Any], prefix: str = '') -> Dict[str, Any]:
    """Flatten nested parameter mappings to dotted names (ROS 2's convention)."""
    out: Dict[str, Any] = {}
    for key, value in mapping.items():
        if isinstance(value, Mapping):
            out.update(flatten(value, prefix + str(key) + '.'))
        else:
            out[prefix + str(key)] = value
    return out


def read_params_file(path: str, node_names: Sequence[str]) -> Dict[str, Any]:
    """
    Return the flat parameters of a ROS 2 parameter file for a node.

    Sections ``/**`` (every node) and each of ``node_names`` (later wins) are
    merged, as ``--params-file`` does.
    """
    import yaml

    with open(path, 'r', encoding='utf-8') as stream:
        data = yaml.safe_load(stream) or {}
    if not isinstance(data, Mapping):
        raise ValueError(f'{path}: expected a mapping of node names')
    out: Dict[str, Any] = {}
    found = False
    for section in ('/**',) + tuple(node_names):
        for key in (section, '/' + section.lstrip('/')):
            entry = data.get(key)
            if entry is None:
                continue
            if not isinstance(entry, Mapping) or 'ros__parameters' not in entry:
                raise ValueError(f'{path}: section {key!r} needs a ros__parameters mapping')
            out.update(flatten(entry['ros__parameters'] or {}))
            found = True
            break
    if not found:
        raise ValueError(f'{path}: no section for {list(node_names)} or /**')
    return out


def read_params_files(paths: Sequence[str], node: str) -> Dict[str, Any]:
    """Return ``node``'s flat parameters over ``paths`` (later wins, as --params-file)."""
    values: Dict[str, Any] = {}
    for path in paths:
        try:
            values.update(read_params_file(str(path), [node]))
        except ValueError as err:
            if 'no section' not in str(err):
                raise
    return values


def load_files(cls, paths: Sequence[str], node: str, **fixed):
    """Return ``cls`` as ``node`` reads it from ``paths``, ``fixed`` over them; others skipped."""
    values = read_params_files(paths, node)
    values.update(fixed)
    names = set(to_params(cls()))
    return from_params(cls, {k: v for k, v in values.items() if k in names})


def load(cls, path: str, node_names: Iterable[str], only_known: bool = True):
    """Read ``cls`` from a parameter file; keys of other configs (in ``/**``) are skipped."""
    values = read_params_file(path, tuple(node_names))
    if only_known:
        known = {s.name for s in specs(cls)}
        values = {k: v for k, v in values.items() if k in known}
    return from_params(cls, values, source=path)
