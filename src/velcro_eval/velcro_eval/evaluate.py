# Copyright 2026 Velcro peeling maintainers. Licensed under the Apache License 2.0.
r"""
``./velcro eval``: the paper's evaluation (Tables I and II) in closed loop.

Usage::

    python -m velcro_eval.evaluate --shapes flat,arc,corner --episodes 200 \\
        --seed 0 --noise-deg 1.0 [--scenario FILE] [--particles N] \\
        [--workers K] [--plot DIR] [--no-guard] [--paper-exact] \\
        [--oracle none|theta_f3|theta_all|hinge] --json OUT.json

For every shape (a generator of :mod:`velcro_sim.generators`, or with
``--scenario FILE`` every named scenario of the file) and every episode index,
both methods ('full_obs' and 'pf_heuristic') run on the same configuration
with the same sensor-noise stream (:func:`velcro_eval.episode.episode_seeds`).
The table reports, per shape and method, E (mean and std over successful
episodes, paper units), eta (success rate), the ratio of E to Full-Obs, the
RMSE of the hinge (cm) and theta (deg) against the truth, steps and failure
reasons; the JSON holds the same numbers.  ``--paper-exact`` switches every
addition beyond the paper off (planner and filter); ``--oracle`` is a
diagnostic only (marked ``diagnostic_only`` in the JSON) that hands the
filter part of the truth (:data:`velcro_eval.episode.ORACLES`).
"""

from __future__ import annotations

import argparse
from dataclasses import asdict, replace
import json
import math
import multiprocessing
import os
import sys
import time
from typing import Any, Dict, Iterable, List, Optional, Sequence, Tuple

import numpy as np
from velcro_controller.planner import load_planner_yaml, PlannerConfig
from velcro_estimator.strap_model import CostWeights

from velcro_eval.episode import (
    EpisodeConfig, EXECUTIONS, FAILURE_REASONS, make_rngs, METHODS, ORACLES, run_episode)

PAPER_SHAPES = ('flat', 'arc', 'corner')
DEFAULT_PLANNER_YAML = os.path.join('config', 'planner.yaml')
DEFAULT_ESTIMATOR_YAML = os.path.join('config', 'estimator.yaml')


class UsageError(ValueError):
    """Bad command-line input (reported with exit code 2)."""


# -- scenarios -------------------------------------------------------------------------
def load_scenario_file(path: str) -> Dict[str, Any]:
    """Return ``{name: Scenario}`` of a scenario file (velcro_sim.scenarios)."""
    from velcro_sim import scenarios as scen

    loader = getattr(scen, 'load_scenarios', None) or getattr(scen, 'load_file', None)
    if loader is None:
        raise UsageError('velcro_sim.scenarios has no loader')
    loaded = loader(path)
    if isinstance(loaded, dict):
        items = list(loaded.values())
    else:
        items = list(loaded)
    return {s.name: s for s in items}


def make_scenario(shape: str, seed: int, index: int, file_scenarios: Optional[dict] = None):
    """Return the scenario of episode ``index``: a generated one or a named one."""
    if file_scenarios is not None:
        return file_scenarios[shape]
    from velcro_sim import generators

    rng = make_rngs(seed, shape, index)['scenario']
    return generators.generate(shape, rng, name=f'{shape}_{index}')


# -- worker ---------------------------------------------------------------------------
_WORKER: Dict[str, Any] = {}


def _init_worker(config: EpisodeConfig, seed: int, file_scenarios: Optional[dict]) -> None:
    _WORKER['config'] = config
    _WORKER['seed'] = seed
    _WORKER['scenarios'] = file_scenarios


def _run_task(task: Tuple[str, str, int]) -> Dict[str, Any]:
    method, shape, index = task
    seed = _WORKER['seed']
    scenario = make_scenario(shape, seed, index, _WORKER['scenarios'])
    rngs = make_rngs(seed, shape, index)
    result = run_episode(scenario, method, rngs, _WORKER['config'], shape=shape, index=index)
    return result.summary()


class Progress:
    """A plain-text progress bar on stderr (no extra dependency)."""

    def __init__(self, total: int, label: str = 'eval', stream=None, enabled: bool = True):
        self.total = max(int(total), 1)
        self.label = label
        self.stream = stream if stream is not None else sys.stderr
        self.enabled = enabled
        self.done = 0
        self.start = time.monotonic()
        self._last = -1.0
        # On a terminal the bar redraws in place; in a log (CI, a pipe) it
        # prints a line every 10 % instead of thousands of carriage returns.
        isatty = getattr(self.stream, 'isatty', None)
        self._tty = bool(isatty and isatty())
        self._next_tenth = 1

    def update(self, n: int = 1) -> None:
        self.done += n
        if not self.enabled:
            return
        now = time.monotonic()
        if not self._tty:
            if self.done * 10 < self._next_tenth * self.total:
                return
            self._next_tenth = self.done * 10 // self.total + 1
        elif self.done < self.total and now - self._last < 0.2:
            return
        self._last = now
        frac = self.done / self.total
        width = 30
        bar = '#' * int(round(frac * width))
        elapsed = now - self.start
        eta = elapsed / frac - elapsed if frac > 0 else float('nan')
        self.stream.write(f'{chr(13) if self._tty else ""}{self.label} [{bar:<{width}}] '
                          f'{self.done}/{self.total} {elapsed:6.1f}s eta {eta:5.1f}s')
        if self.done >= self.total or not self._tty:
            self.stream.write('\n')
        self.stream.flush()


def run_evaluation(shapes: Sequence[str], episodes: int, seed: int, config: EpisodeConfig,
                   methods: Sequence[str] = METHODS, workers: Optional[int] = None,
                   file_scenarios: Optional[dict] = None, progress: bool = True,
                   label: str = 'eval') -> List[Dict[str, Any]]:
    """Run every (method, shape, episode) and return the episode summaries in order."""
    tasks = [(m, s, i) for s in shapes for i in range(episodes) for m in methods]
    workers = default_workers() if workers is None else int(workers)
    # Import the cores before forking so that every worker runs the same code.
    from velcro_eval import episode as _episode
    _episode._sim_modules()
    _episode._filter_module()
    from velcro_sim import generators  # noqa: F401
    bar = Progress(len(tasks), label, enabled=progress)
    out: List[Dict[str, Any]] = []
    if workers <= 1 or len(tasks) <= 1:
        _init_worker(config, seed, file_scenarios)
        for task in tasks:
            out.append(_run_task(task))
            bar.update()
    else:
        ctx = multiprocessing.get_context('fork' if 'fork' in
                                          multiprocessing.get_all_start_methods() else None)
        chunk = max(1, min(8, len(tasks) // (workers * 8)))
        with ctx.Pool(workers, _init_worker, (config, seed, file_scenarios)) as pool:
            for summary in pool.imap_unordered(_run_task, tasks, chunksize=chunk):
                out.append(summary)
                bar.update()
    order = {t: k for k, t in enumerate(tasks)}
    out.sort(key=lambda r: order[(r['method'], r['shape'], r['index'])])
    return out


def default_workers() -> int:
    """Return the worker count: the cores this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


# -- aggregation ------------------------------------------------------------------------
def _mean(values: Iterable[Optional[float]]) -> Optional[float]:
    vals = [v for v in values if v is not None and math.isfinite(v)]
    return float(np.mean(vals)) if vals else None


def aggregate(summaries: Sequence[Dict[str, Any]], shapes: Sequence[str],
              methods: Sequence[str] = METHODS) -> Dict[str, Dict[str, Dict[str, Any]]]:
    """
    Per method and shape: eta, E mean/std, ratio to Full-Obs, RMSE, steps, failures.

    ``mean_cost``/``std_cost`` are over successful episodes (a failed episode
    stops early, so its partial E is not comparable); ``mean_cost_all`` is
    over every episode.
    """
    results: Dict[str, Dict[str, Dict[str, Any]]] = {}
    for method in methods:
        results[method] = {}
        for shape in shapes:
            rows = [r for r in summaries if r['method'] == method and r['shape'] == shape]
            ok = [r for r in rows if r['success']]
            costs = np.array([r['cost'] for r in ok], dtype=float)
            failures = dict.fromkeys(FAILURE_REASONS, 0)
            for r in rows:
                if not r['success']:
                    failures[r['reason']] = failures.get(r['reason'], 0) + 1
            entry = {
                'episodes': len(rows),
                'successes': len(ok),
                'success_rate': len(ok) / len(rows) if rows else 0.0,
                # eta if a run-away peel that detaches the strap's end in the
                # forbidden zone counted as a success (the paper's wording,
                # "after the peeling action", leaves the last action open).
                'success_rate_detach_ok': (
                    (len(ok) + sum(1 for r in rows if r.get('failure_stage') == 'detach'))
                    / len(rows) if rows else 0.0),
                'mean_cost': float(costs.mean()) if len(costs) else None,
                'std_cost': float(costs.std()) if len(costs) else None,
                'median_cost': float(np.median(costs)) if len(costs) else None,
                'max_cost': float(costs.max()) if len(costs) else None,
                'mean_cost_all': _mean(r['cost'] for r in rows),
                'failures': failures,
                'mean_steps': _mean(r['steps'] for r in rows),
                'mean_peel_actions': _mean(r['peel_actions'] for r in rows),
                'mean_nonpeel_actions': _mean(r['nonpeel_actions'] for r in rows),
                'mean_explorations': _mean(r['explorations'] for r in rows),
                'mean_tension_rises': _mean(r.get('tension_rises', 0) for r in rows),
                'guard_interventions': int(sum(r['guard_interventions'] for r in rows)),
                'rmse_hinge_cm': _mean(r['rmse_hinge_cm'] for r in rows),
                'rmse_theta_deg': _mean(r['rmse_theta_deg'] for r in rows),
                'rmse_theta_peeled_deg': _mean(r['rmse_theta_peeled_deg'] for r in rows),
                'rmse_phi_deg': _mean(r['rmse_phi_deg'] for r in rows),
                'min_angle_deg': _min(r['min_angle_deg'] for r in rows),
                'max_angle_deg': _max(r['max_angle_deg'] for r in rows),
                'failure_stages': _count(r.get('failure_stage') for r in rows
                                         if not r['success']),
                'failures_initial_angle_above_150': sum(
                    1 for r in rows if not r['success']
                    and (r.get('initial_angle_deg') or 0.0) > 150.0),
                'episodes_initial_angle_above_150': sum(
                    1 for r in rows if (r.get('initial_angle_deg') or 0.0) > 150.0),
                'failed_episodes': [r['index'] for r in rows if not r['success']][:50],
            }
            results[method][shape] = entry
    if 'full_obs' in results:
        for method in methods:
            for shape in shapes:
                base = results['full_obs'][shape]['mean_cost']
                mine = results[method][shape]['mean_cost']
                results[method][shape]['ratio_to_full_obs'] = (
                    mine / base if base and mine is not None else None)
    return results


def _count(values) -> Dict[str, int]:
    out: Dict[str, int] = {}
    for v in values:
        out[v or 'unknown'] = out.get(v or 'unknown', 0) + 1
    return out


def _min(values):
    vals = [v for v in values if v is not None and math.isfinite(v)]
    return float(min(vals)) if vals else None


def _max(values):
    vals = [v for v in values if v is not None and math.isfinite(v)]
    return float(max(vals)) if vals else None


def _fmt(value, spec: str = '.1f', none: str = '-') -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return none
    return format(value, spec)


def format_table(results: Dict[str, Dict[str, Dict[str, Any]]], shapes: Sequence[str]) -> str:
    """Return a plain-text table like the paper's Tables I and II."""
    w = max([14] + [len(s) + 1 for s in shapes])
    head = (f'{"shape":<{w}} {"method":<13} {"E mean":>7} {"E std":>6} {"eta %":>6} '
            f'{"ratio":>6} {"hinge cm":>8} {"theta deg":>9} {"steps":>6} {"explore":>7} '
            f' failures')
    lines = [head, '-' * len(head)]
    for shape in shapes:
        for method, per_shape in results.items():
            e = per_shape[shape]
            fails = ', '.join(f'{k}={v}' for k, v in e['failures'].items() if v) or 'none'
            lines.append(
                f'{shape:<{w}} {method:<13} {_fmt(e["mean_cost"]):>7} '
                f'{_fmt(e["std_cost"]):>6} {_fmt(100.0 * e["success_rate"]):>6} '
                f'{_fmt(e.get("ratio_to_full_obs"), ".2f"):>6} '
                f'{_fmt(e["rmse_hinge_cm"], ".2f"):>8} {_fmt(e["rmse_theta_deg"], ".2f"):>9} '
                f'{_fmt(e["mean_steps"], ".0f"):>6} {_fmt(e["mean_explorations"]):>7}  {fails}')
    return '\n'.join(lines)


# -- command line ------------------------------------------------------------------------
def _int_at_least(low: int, what: str):
    """Return an argparse type: an int >= ``low``, else an error naming ``what``."""
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            value = low - 1
        if value < low:
            raise argparse.ArgumentTypeError(f'expected {what}, got {text!r}')
        return value
    return parse


_positive_int = _int_at_least(1, 'a positive integer')
_nonneg_int = _int_at_least(0, 'an integer >= 0')


def _noise(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f'expected a number of degrees, got {text!r}') from None
    if not math.isfinite(value) or value < 0.0 or value > 45.0:
        raise argparse.ArgumentTypeError(f'noise must be in [0, 45] deg, got {text!r}')
    return value


def _weight(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f'expected a number, got {text!r}') from None
    if not math.isfinite(value) or value < 0.0:
        raise argparse.ArgumentTypeError(f'expected a finite number >= 0, got {text!r}')
    return value


def build_parser() -> argparse.ArgumentParser:
    """Return the argument parser of ``./velcro eval``."""
    p = argparse.ArgumentParser(
        prog='velcro eval',
        description='Closed-loop evaluation of Full-Obs and the PF heuristic (Tables I/II).')
    p.add_argument('--shapes', default=None,
                   help='comma-separated shapes (flat,arc,corner) or, with --scenario, '
                        'scenario names (default: flat,arc,corner, or all of the file)')
    p.add_argument('--episodes', type=_positive_int, default=200,
                   help='episodes per shape (default 200)')
    p.add_argument('--seed', type=_nonneg_int, default=0, help='root seed (default 0)')
    p.add_argument('--noise-deg', type=_noise, default=1.0,
                   help='std of the beta noise in degrees (default 1.0)')
    p.add_argument('--scenario', metavar='FILE', help='YAML scenario file')
    p.add_argument('--particles', type=_positive_int, help='particles of the filter')
    p.add_argument('--workers', type=_positive_int, help='worker processes (default: cores)')
    p.add_argument('--plot', metavar='DIR', help='write Fig. 5-like PNGs into DIR')
    p.add_argument('--plot-episodes', default='0', metavar='I,J',
                   help='episode indices to plot per shape (default 0)')
    p.add_argument('--no-guard', action='store_true', help='switch the look-ahead guard off')
    p.add_argument('--paper-exact', action='store_true',
                   help="the paper's Algorithm 1 and filter only: every addition beyond the "
                        'paper off, in the planner and the filter')
    p.add_argument('--oracle', choices=ORACLES, default='none',
                   help='diagnostic only: give the filter part of the truth (theta where F3 '
                        'runs, theta after every action, or the hinge); default none')
    p.add_argument('--execution', choices=EXECUTIONS, default='ideal',
                   help='rotations about the true hinge (ideal, the paper), or about the '
                        'estimated hinge with the strap kept taut, as the force loop does '
                        '(estimated_hinge)')
    p.add_argument('--tension', action='store_true',
                   help="beyond the paper's protocol: peels report their end tension (Kendall's "
                        'law), and a peel whose tension rose explores (tension_rise)')
    p.add_argument('--methods', default=','.join(METHODS),
                   help='comma-separated methods (default full_obs,pf_heuristic)')
    p.add_argument('--planner-config', metavar='FILE',
                   help='ROS 2 parameter file of the planner (default config/planner.yaml '
                        'when present)')
    p.add_argument('--estimator-config', metavar='FILE',
                   help='ROS 2 parameter file of the filter (default config/estimator.yaml '
                        'when present)')
    p.add_argument('--c1', type=_weight, default=1.0, help='cost weight per cm (default 1)')
    p.add_argument('--c2', type=_weight, default=1.0, help='cost weight per rad (default 1)')
    p.add_argument('--max-steps', type=_positive_int, default=600,
                   help='actions per episode before failing (default 600)')
    p.add_argument('--json', metavar='OUT.json', help='write the results as JSON')
    p.add_argument('--quiet', action='store_true', help='no progress bar')
    return p


def _split(text: str, what: str) -> List[str]:
    items = [t.strip() for t in text.split(',') if t.strip()]
    if not items:
        raise UsageError(f'--{what}: empty list')
    if len(set(items)) != len(items):
        raise UsageError(f'--{what}: duplicate entries in {text!r}')
    return items


def planner_config_from(path: Optional[str]) -> PlannerConfig:
    """Load the planner parameters (explicit file, else config/planner.yaml if any)."""
    if path is None:
        if os.path.isfile(DEFAULT_PLANNER_YAML):
            return load_planner_yaml(DEFAULT_PLANNER_YAML)
        return PlannerConfig()
    if not os.path.isfile(path):
        raise UsageError(f'--planner-config: no such file {path!r}')
    try:
        return load_planner_yaml(path)
    except (ValueError, TypeError) as err:
        raise UsageError(f'--planner-config: {err}') from None


def estimator_params_from(path: Optional[str]) -> Dict[str, Any]:
    """
    Return the filter parameters (explicit file, else config/estimator.yaml if any).

    ROS parameter names (``_deg`` keys, dotted groups); validated by building a
    ``FilterConfig`` from them.
    """
    from velcro_estimator import params as params_mod
    from velcro_estimator.particle_filter import FilterConfig

    if path is None:
        if not os.path.isfile(DEFAULT_ESTIMATOR_YAML):
            return {}
        path = DEFAULT_ESTIMATOR_YAML
    elif not os.path.isfile(path):
        raise UsageError(f'--estimator-config: no such file {path!r}')
    try:
        values = params_mod.read_params_file(path, ['velcro_estimator'])
        FilterConfig.from_mapping(values, source=path)
    except Exception as err:  # yaml errors, a missing section, invalid values
        raise UsageError(f'--estimator-config: {err}') from None
    return values


def paper_exact_configs(planner: PlannerConfig,
                        filter_params: Dict[str, Any]) -> Tuple[PlannerConfig, Dict[str, Any]]:
    """Return the planner and filter parameters with every beyond-paper addition off."""
    from velcro_estimator import params as params_mod
    from velcro_estimator.particle_filter import FilterConfig

    fcfg = FilterConfig.from_mapping(filter_params, source='filter parameters').paper_exact()
    return planner.paper_exact(), params_mod.to_params(fcfg)


def resolve(args: argparse.Namespace) -> Dict[str, Any]:
    """Validate the parsed arguments; return shapes, methods, scenarios and config."""
    methods = _split(args.methods, 'methods')
    for m in methods:
        if m not in METHODS:
            raise UsageError(f'--methods: unknown method {m!r}; expected {", ".join(METHODS)}')
    file_scenarios = None
    if args.scenario is not None:
        if not os.path.isfile(args.scenario):
            raise UsageError(f'--scenario: no such file {args.scenario!r}')
        try:
            file_scenarios = load_scenario_file(args.scenario)
        except (ValueError, TypeError, OSError) as err:
            raise UsageError(f'--scenario: {err}') from None
        if not file_scenarios:
            raise UsageError(f'--scenario: {args.scenario!r} holds no scenario')
        shapes = _split(args.shapes, 'shapes') if args.shapes else list(file_scenarios)
        for s in shapes:
            if s not in file_scenarios:
                raise UsageError(f'--shapes: scenario {s!r} is not in {args.scenario!r} '
                                 f'(has {", ".join(file_scenarios)})')
    else:
        shapes = _split(args.shapes or ','.join(PAPER_SHAPES), 'shapes')
        for s in shapes:
            if s not in PAPER_SHAPES:
                raise UsageError(f'--shapes: unknown shape {s!r}; expected flat, arc, corner '
                                 f'(or use --scenario FILE)')
    try:
        plot_eps = [int(t) for t in _split(args.plot_episodes, 'plot-episodes')]
    except ValueError:
        raise UsageError(f'--plot-episodes: expected integers, got {args.plot_episodes!r}') \
            from None
    if any(i < 0 or i >= args.episodes for i in plot_eps):
        raise UsageError(f'--plot-episodes: indices must be in [0, {args.episodes})')
    planner = planner_config_from(args.planner_config)
    if args.no_guard:
        planner = replace(planner, guard_enabled=False)
    filter_params = estimator_params_from(args.estimator_config)
    if getattr(args, 'paper_exact', False):
        planner, filter_params = paper_exact_configs(planner, filter_params)
    config = EpisodeConfig(noise_deg=args.noise_deg, num_particles=args.particles,
                           planner=planner, weights=CostWeights(args.c1, args.c2),
                           max_steps=args.max_steps, filter_overrides=filter_params,
                           oracle=args.oracle, execution=args.execution,
                           tension=bool(getattr(args, 'tension', False)))
    return {'shapes': shapes, 'methods': methods, 'scenarios': file_scenarios,
            'config': config, 'plot_episodes': plot_eps}


def config_dict(args: argparse.Namespace, resolved: Dict[str, Any], workers: int) -> dict:
    """Return the JSON ``config`` block."""
    cfg = resolved['config']
    return {
        'shapes': list(resolved['shapes']), 'methods': list(resolved['methods']),
        'episodes': args.episodes, 'seed': args.seed, 'noise_deg': args.noise_deg,
        'scenario_file': args.scenario, 'particles': args.particles, 'workers': workers,
        'guard': cfg.planner.guard_enabled, 'max_steps': cfg.max_steps,
        'paper_exact': bool(getattr(args, 'paper_exact', False)),
        'weights': asdict(cfg.weights), 'planner': asdict(cfg.planner),
        'filter_overrides': dict(cfg.filter_overrides),
        'oracle': cfg.oracle,
        'execution': cfg.execution,
        'tension': cfg.tension,
        'diagnostic_only': cfg.oracle != 'none',
    }


def evaluate(args: argparse.Namespace, resolved: Optional[Dict[str, Any]] = None) -> dict:
    """Run the evaluation described by ``args``; return the JSON document."""
    resolved = resolved or resolve(args)
    workers = args.workers or default_workers()
    start = time.monotonic()
    summaries = run_evaluation(resolved['shapes'], args.episodes, args.seed,
                               resolved['config'], resolved['methods'], workers,
                               resolved['scenarios'], progress=not args.quiet)
    wall = time.monotonic() - start
    results = aggregate(summaries, resolved['shapes'], resolved['methods'])
    doc = {'config': config_dict(args, resolved, workers), 'results': results,
           'wall_time_s': wall}
    return doc


def main(argv: Optional[Sequence[str]] = None) -> int:
    """Entry point of ``python -m velcro_eval.evaluate``; returns the exit code."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        resolved = resolve(args)
    except UsageError as err:
        parser.print_usage(sys.stderr)
        print(f'velcro eval: error: {err}', file=sys.stderr)
        return 2
    if args.json:
        out_dir = os.path.dirname(os.path.abspath(args.json))
        if not os.path.isdir(out_dir):
            print(f'velcro eval: error: --json: directory {out_dir!r} does not exist',
                  file=sys.stderr)
            return 2
    doc = evaluate(args, resolved)
    print(format_table(doc['results'], resolved['shapes']))
    print(f'wall time {doc["wall_time_s"]:.1f} s with {doc["config"]["workers"]} workers')
    if args.plot:
        from velcro_eval.plots import plot_episodes

        written = plot_episodes(args.plot, resolved['shapes'], resolved['plot_episodes'],
                                args.seed, resolved['config'], resolved['scenarios'])
        doc['plots'] = written
        for path in written:
            print(f'wrote {path}')
    if args.json:
        with open(args.json, 'w', encoding='utf-8') as stream:
            json.dump(doc, stream, indent=2, sort_keys=False)
            stream.write('\n')
        print(f'wrote {args.json}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
