# Copyright 2026 Velcro peeling maintainers. Licensed under the Apache License 2.0.
"""
``./velcro bench``: filter step timing, speed-up over a Python loop, eval wall time, RSS.

Measures, in one run:

* the filter step (predict + F1 weight + resample) at 1,000 and 10,000
  particles: median and p95 in milliseconds over many steps of a synthetic
  flat peel (the observation of each step comes from the estimator's own
  model, so the numbers do not depend on the simulator);
* the speed-up of the vectorized step over a straightforward per-particle
  Python loop of the same math (the estimator's
  ``velcro_estimator._reference_loop.reference_step_loop``), both timed here
  at 1,000 particles;
* the wall time of the full 600-episode evaluation (flat, arc and corner x
  200 configurations, both methods) with the worker count printed;
* the peak resident set size (``resource.getrusage``, this process and its
  worker processes).

Usage: ``python -m velcro_eval.bench [--json OUT] [--episodes 200] [--workers K]
[--skip-eval]``.  Figures are printed, never asserted.
"""

from __future__ import annotations

import argparse
from dataclasses import replace
import json
import math
import os
import resource
import sys
import time
from typing import Dict, List, Optional, Sequence

import numpy as np
from velcro_estimator.particle_filter import FilterConfig, ParticleFilter
from velcro_estimator.strap_model import Action, peel_transition, PHI, tip_position

from velcro_eval.episode import EpisodeConfig, METHODS
from velcro_eval.evaluate import (
    default_workers, estimator_params_from, PAPER_SHAPES, planner_config_from, run_evaluation)

SIZES = (1000, 10000)


def _synthetic_truth() -> np.ndarray:
    return np.array([0.10, 0.0, 0.0, math.pi / 2, 0.10])


def _percentiles(samples: Sequence[float]) -> Dict[str, float]:
    arr = np.asarray(samples, dtype=float) * 1e3
    return {'median': float(np.median(arr)), 'p95': float(np.percentile(arr, 95)),
            'mean': float(np.mean(arr)), 'samples': int(len(arr))}


def time_filter_step(num_particles: int, steps: int, seed: int = 0,
                     config: Optional[FilterConfig] = None) -> Dict[str, float]:
    """Time ``steps`` predict + F1 steps of the vectorized filter (ms statistics)."""
    base = config or FilterConfig()
    cfg = replace(base, num_particles=int(num_particles))
    rng = np.random.default_rng(seed)
    noise_rng = np.random.default_rng(seed + 1)
    samples: List[float] = []
    truth = pf = None
    action = Action(alpha=math.pi / 4, d=0.01, s=0, dphi=0.0)
    for k in range(steps):
        if k % 40 == 0:
            truth = _synthetic_truth()
            pf = ParticleFilter(cfg, rng)
            pf.initialize(tip_position(truth), truth[PHI] + math.pi)
        truth = peel_transition(truth, action.alpha, action.d)
        beta = truth[PHI] + math.pi + cfg.sigma_beta * noise_rng.standard_normal()
        t0 = time.perf_counter()
        pf.predict(action)
        pf.update_beta(beta)
        samples.append(time.perf_counter() - t0)
    return _percentiles(samples)


def time_reference_loop(num_particles: int, steps: int, seed: int = 0,
                        config: Optional[FilterConfig] = None) -> Optional[Dict[str, float]]:
    """Time the estimator's per-particle loop of the same step; None if not shipped."""
    try:
        from velcro_estimator._reference_loop import reference_step_loop
    except ImportError:
        return None
    base = config or FilterConfig()
    cfg = replace(base, num_particles=int(num_particles))
    rng = np.random.default_rng(seed)
    truth = _synthetic_truth()
    pf = ParticleFilter(cfg, np.random.default_rng(seed))
    pf.initialize(tip_position(truth), truth[PHI] + math.pi)
    particles = np.array(pf.particles)
    action = Action(alpha=math.pi / 4, d=0.01, s=0, dphi=0.0)
    samples = []
    for _ in range(steps):
        truth = peel_transition(truth, action.alpha, action.d)
        beta = float(truth[PHI] + math.pi)
        t0 = time.perf_counter()
        particles = np.asarray(reference_step_loop(particles, action, beta, cfg, rng))
        samples.append(time.perf_counter() - t0)
    return _percentiles(samples)


def peak_rss_mb() -> Dict[str, float]:
    """Peak RSS of this process and of its (finished) children, MB."""
    scale = 1024.0 if sys.platform != 'darwin' else 1024.0 * 1024.0
    me = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / scale
    kids = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / scale
    return {'self': me, 'children': kids, 'max': max(me, kids)}


def run_bench(episodes: int = 200, workers: Optional[int] = None, skip_eval: bool = False,
              quiet: bool = False) -> dict:
    """Run every measurement; return the JSON document."""
    params = estimator_params_from(None)
    fcfg = FilterConfig.from_mapping(params)
    out: dict = {'pf_step_ms': {}}
    for n, steps in zip(SIZES, (400, 200)):
        time_filter_step(n, 20, config=fcfg)  # warm-up
        out['pf_step_ms'][str(n)] = time_filter_step(n, steps, config=fcfg)
    out['pf_speedup_vs_loop'] = None
    for n, steps in zip(SIZES, (15, 4)):
        loop = time_reference_loop(n, steps, config=fcfg)
        if loop is None:
            break
        out.setdefault('loop_step_ms', {})[str(n)] = loop
        out.setdefault('pf_speedup_vs_loop_by_n', {})[str(n)] = (
            loop['median'] / out['pf_step_ms'][str(n)]['median'])
    if out.get('pf_speedup_vs_loop_by_n'):
        # The headline figure is at 1,000 particles (the smaller, harder case).
        out['pf_speedup_vs_loop'] = out['pf_speedup_vs_loop_by_n'][str(SIZES[0])]
    workers = workers or default_workers()
    out['workers'] = workers
    if not skip_eval:
        config = EpisodeConfig(planner=planner_config_from(None),
                               filter_overrides=params)
        start = time.monotonic()
        summaries = run_evaluation(PAPER_SHAPES, episodes, 0, config, METHODS, workers,
                                   progress=not quiet, label='bench eval')
        out['eval_600_wall_s'] = time.monotonic() - start
        out['eval_episodes'] = len(summaries)
        out['eval_configurations'] = len(PAPER_SHAPES) * episodes
    else:
        out['eval_600_wall_s'] = None
    rss = peak_rss_mb()
    out['peak_rss_mb'] = rss['max']
    out['peak_rss_mb_detail'] = rss
    out['cpu_count'] = os.cpu_count()
    # Other processes on the machine slow every figure down; record how busy it was.
    out['load_average_1min'] = os.getloadavg()[0]
    return out


def format_bench(doc: dict) -> str:
    """Return the printed summary."""
    lines = []
    for n, stats in doc['pf_step_ms'].items():
        lines.append(f'filter step (predict + F1 + resample), N = {int(n):>6}: '
                     f'median {stats["median"]:.3f} ms, p95 {stats["p95"]:.3f} ms')
    if doc.get('loop_step_ms'):
        by_n = doc.get('pf_speedup_vs_loop_by_n', {})
        for n, stats in doc['loop_step_ms'].items():
            speed = by_n.get(n)
            extra = f' (vectorized {speed:.0f}x faster)' if speed else ''
            lines.append(f'per-particle Python loop,               N = {int(n):>6}: '
                         f'median {stats["median"]:.3f} ms{extra}')
        lines.append(f'speed-up of the vectorized step at N = 1000: '
                     f'{doc["pf_speedup_vs_loop"]:.0f}x')
    if doc.get('eval_600_wall_s') is not None:
        lines.append(f'evaluation of {doc["eval_configurations"]} configurations x 2 methods '
                     f'({doc["eval_episodes"]} episodes): {doc["eval_600_wall_s"]:.1f} s wall '
                     f'with {doc["workers"]} workers')
    lines.append(f'peak RSS: {doc["peak_rss_mb"]:.0f} MB')
    if doc.get('load_average_1min') is not None:
        lines.append(f'load average (1 min) at the end: {doc["load_average_1min"]:.2f} '
                     f'on {doc.get("cpu_count")} cores')
    return '\n'.join(lines)


def main(argv: Optional[Sequence[str]] = None) -> int:
    """Entry point of ``python -m velcro_eval.bench``."""
    p = argparse.ArgumentParser(prog='velcro bench', description=__doc__.split('\n')[0])
    p.add_argument('--json', metavar='OUT', help='write the figures as JSON')
    p.add_argument('--episodes', type=int, default=200,
                   help='configurations per shape of the timed evaluation (default 200)')
    p.add_argument('--workers', type=int, help='worker processes (default: cores)')
    p.add_argument('--skip-eval', action='store_true', help='skip the timed evaluation')
    p.add_argument('--quiet', action='store_true', help='no progress bar')
    p.add_argument('--skip-graph', action='store_true',
                   help='skip the node-graph benchmarks (force loop, DDS latency, RSS, demo)')
    p.add_argument('--skip-demo', action='store_true', help='skip the timed demo episode')
    args = p.parse_args(argv)
    if args.episodes < 1:
        p.error('--episodes must be >= 1')
    if args.workers is not None and args.workers < 1:
        p.error('--workers must be >= 1')
    doc = run_bench(args.episodes, args.workers, args.skip_eval, args.quiet)
    print(format_bench(doc))
    if not args.skip_graph:
        from velcro_eval.bench_graph_node import format_graph_bench, run_graph_bench
        doc['graph'] = run_graph_bench(demo=not args.skip_demo)
        print(format_graph_bench(doc['graph']))
    if args.json:
        with open(args.json, 'w', encoding='utf-8') as stream:
            json.dump(doc, stream, indent=2)
            stream.write('\n')
        print(f'wrote {args.json}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
