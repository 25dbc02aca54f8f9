# Copyright 2026 Velcro peeling maintainers. Licensed under the Apache License 2.0.
"""
The ROS graph against the core evaluation, configuration by configuration.

``python -m velcro_eval.graph_vs_core --graph DIR [--loop-sim FILE] [--out FILE]``
reads the ``./velcro demo --json`` results ``DIR/<shape>_<index>.json`` (paper
configurations of ``--seed``), runs the core episodes of the same
configurations -- rotations executed ideally (the paper's action, about the
true hinge) and about the estimated hinge as the force loop executes them --
and writes a Markdown table beside the in-process graph
(:mod:`velcro_eval.loop_sim` ``--json``) when given.  The graph's E is the
demo's true E (eq. 9 between the true states at the estimates).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
import sys
from typing import Any, Dict, List, Optional

import numpy as np

SHAPES = ('flat', 'arc', 'corner')
COLUMNS = (('full_obs', 'Full-Obs'), ('ideal', 'core, ideal rotations'),
           ('estimated_hinge', 'core, rotations about the estimate'),
           ('loop_sim', 'graph cores, one clock'), ('graph', 'ROS graph'))


def core_results(shape: str, seed: int, index: int) -> Dict[str, Dict[str, Any]]:
    """Return the core evaluation's outcome of one configuration, per execution."""
    from dataclasses import replace

    from velcro_eval.episode import EpisodeConfig, make_rngs, run_episode
    from velcro_eval.evaluate import estimator_params_from, make_scenario, planner_config_from

    base = EpisodeConfig(planner=planner_config_from(None),
                         filter_overrides=estimator_params_from(None))
    scenario = make_scenario(shape, seed, index)
    out = {}
    for key, method, execution in (('full_obs', 'full_obs', 'ideal'),
                                   ('ideal', 'pf_heuristic', 'ideal'),
                                   ('estimated_hinge', 'pf_heuristic', 'estimated_hinge')):
        result = run_episode(scenario, method, make_rngs(seed, shape, index),
                             replace(base, execution=execution), shape, index)
        out[key] = {'success': bool(result.success), 'cost': float(result.cost),
                    'reason': result.reason or 'success'}
    return out


def _cell(row: Optional[Dict[str, Any]]) -> str:
    if row is None:
        return '-'
    if row['success']:
        return f"{row['cost']:.1f}"
    return f"fail ({row['reason']})"


def table(rows: List[Dict[str, Any]]) -> str:
    """Return the Markdown tables: per configuration, then per shape."""
    lines = ['| shape | index | ' + ' | '.join(name for _, name in COLUMNS) + ' |',
             '|---|---|' + '---|' * len(COLUMNS)]
    for row in rows:
        lines.append(f"| {row['shape']} | {row['index']} | "
                     + ' | '.join(_cell(row.get(key)) for key, _ in COLUMNS) + ' |')
    lines += ['', '| shape | column | configurations | eta % | E mean (successes) '
              '| E ratio to the core (both succeeded) |', '|---|---|---|---|---|---|']
    for shape in SHAPES:
        mine = [r for r in rows if r['shape'] == shape]
        if not mine:
            continue
        for key, name in COLUMNS:
            have = [r[key] for r in mine if r.get(key) is not None]
            if not have:
                continue
            ok = [h['cost'] for h in have if h['success']]
            both = [(r[key]['cost'], r['ideal']['cost']) for r in mine
                    if r.get(key) and r[key]['success'] and r['ideal']['success']]
            ratio = np.mean([a / b for a, b in both]) if both else float('nan')
            lines.append(f'| {shape} | {name} | {len(have)} | '
                         f'{100.0 * len(ok) / len(have):.0f} | '
                         f"{np.mean(ok) if ok else float('nan'):.1f} | {ratio:.2f} |")
    return '\n'.join(lines) + '\n'


def main(argv=None) -> int:
    """Build the rows and print (or write) the tables."""
    p = argparse.ArgumentParser(prog='python -m velcro_eval.graph_vs_core', description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument('--graph', required=True, help='folder of demo JSONs <shape>_<index>.json')
    p.add_argument('--loop-sim', help='velcro_eval.loop_sim --json output')
    p.add_argument('--seed', type=int, default=0, help='seed of the configurations')
    p.add_argument('--out', help='write the Markdown here (default: print)')
    args = p.parse_args(argv)
    loop_rows = {}
    if args.loop_sim:
        for entry in json.loads(Path(args.loop_sim).read_text()):
            loop_rows[(entry['shape'], int(entry['index']))] = entry
    rows = []
    for path in sorted(Path(args.graph).glob('*_*.json')):
        shape, index = path.stem.rsplit('_', 1)
        if shape not in SHAPES or not index.isdigit():
            continue
        graph = json.loads(path.read_text())
        row = {'shape': shape, 'index': int(index), 'graph': graph,
               'loop_sim': loop_rows.get((shape, int(index)))}
        row.update(core_results(shape, args.seed, int(index)))
        rows.append(row)
    rows.sort(key=lambda r: (SHAPES.index(r['shape']), r['index']))
    text = table(rows)
    if args.out:
        Path(args.out).write_text(text, encoding='utf-8')
    else:
        sys.stdout.write(text)
    return 0


if __name__ == '__main__':
    sys.exit(main())
