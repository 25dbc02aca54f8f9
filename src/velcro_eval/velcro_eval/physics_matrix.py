# Copyright 2026 Velcro peeling maintainers. Licensed under the Apache License 2.0.
"""
The graph's cores over straps the paper's model does not describe (issue 39).

``python -m velcro_eval.physics_matrix [--laws kendall,constant,table]
[--ea 1000,4000,20000,50000] [--variation 0,0.3] [--shapes flat,arc,corner]
[--planes horizontal,vertical,vertical_in_plane] [--configs N] [--seed S]
[--strap-ea-guess 4000] [--workers 2] [--json OUT] [--markdown OUT]`` runs
:class:`velcro_eval.loop_sim.GraphSim` (sim world, force loop, estimator,
planner on one simulated clock) for every cell of peel law x
axial stiffness EA x strength variation along the strap x shape x strap plane
(horizontal under a tool pointing down; vertical with the tool axis normal to
it or lying in it, placed by ``placement.fit_vertical_placement``), ``--configs``
generated configurations each, with 1 deg of per-sample force direction noise
on top of the sim's defaults.  The peeling nodes are told none of it: their
``strap_ea`` is ``--strap-ea-guess`` (the force loop measures the stiffness).
The truth judges every episode: eta, false successes (the planner claimed
success and the truth disagrees), E, rotations taut, lost tensions.
"""

from __future__ import annotations

import argparse
from concurrent.futures import ProcessPoolExecutor
import itertools
import json
from pathlib import Path
import sys
import tempfile
from typing import Any, Dict, List, Sequence

import numpy as np

#: The 'table' law's peel force factor f(psi): weaker at shallow peel angles than
#: Kendall's 1 / (1 + cos psi), stronger near 90 deg (a strap with a stiff backing).
TABLE_PSI_DEG = (30.0, 90.0, 150.0)
TABLE_FACTOR = (0.6, 1.0, 2.5)
#: Strap planes: GraphSim's placement, and the sim's start tool orientation (None: default).
PLANES = {'horizontal': ('fit', None), 'vertical': ('vertical', None),
          'vertical_in_plane': ('vertical', (1.5707963267948966, 0.0, 0.0))}


def cell_params(law: str, ea: float, variation: float, guess: float,
                plane: str = 'horizontal') -> str:
    """Return the parameter file text of one cell (the sim's strap and the nodes' guess)."""
    lines = ['velcro_sim:', '  ros__parameters:']
    tool = PLANES[plane][1]
    if tool is not None:
        lines += [f'    tool_rotation_rpy: {list(tool)}']
    lines += ['    strap:', f'      peel_law: {law}', f'      stiffness: {float(ea)}',
              f'      variation_amplitude: {float(variation)}']
    if law == 'table':
        lines += [f'      peel_table_psi_deg: {list(TABLE_PSI_DEG)}',
                  f'      peel_table_factor: {list(TABLE_FACTOR)}']
    lines += ['    sensor:', '      direction_noise_std_deg: 1.0']
    for node in ('velcro_force_loop', 'velcro_estimator'):
        lines += [f'{node}:', '  ros__parameters:', f'    strap_ea: {float(guess)}']
    return '\n'.join(lines) + '\n'


def _run(job: Dict[str, Any]) -> Dict[str, Any]:
    from velcro_eval.loop_sim import GraphSim

    with tempfile.NamedTemporaryFile('w', suffix='.yaml', delete=False) as stream:
        stream.write(cell_params(job['law'], job['ea'], job['variation'], job['guess'],
                                 job['plane']))
    try:
        sim = GraphSim(job['shape'], job['seed'], job['index'], [stream.name],
                       placement=PLANES[job['plane']][0])
    except ValueError as err:              # no placement of this plane reaches the path
        Path(stream.name).unlink()
        return {**job, 'unplaced': str(err)}
    try:
        row = sim.run()
    finally:
        Path(stream.name).unlink()
    return {**job, **row}


def summarize(rows: Sequence[Dict[str, Any]]) -> List[Dict[str, Any]]:
    """Return one summary per cell (law, EA, variation, shape, plane)."""
    keys = ('law', 'ea', 'variation', 'shape', 'plane')
    cells: Dict[tuple, List[Dict[str, Any]]] = {}
    for row in rows:
        cells.setdefault(tuple(row[k] for k in keys), []).append(row)
    out = []
    for key, everything in cells.items():
        mine = [r for r in everything if 'unplaced' not in r]
        if not mine:
            continue
        ok = [r for r in mine if r['success']]
        taut = [r['rotation_taut_fraction'] for r in mine
                if r['rotation_taut_fraction'] is not None]
        out.append({**dict(zip(keys, key)), 'episodes': len(mine),
                    'eta': len(ok) / len(mine),
                    'false_successes': sum(bool(r['false_success']) for r in mine),
                    'cost': float(np.mean([r['cost'] for r in ok])) if ok else None,
                    'rotations_taut': float(np.median(taut)) if taut else None,
                    'lost_tension': sum(r['lost_tension'] for r in mine),
                    'reasons': sorted({r['reason'] for r in mine if not r['success']})})
    return out


def markdown(cells: Sequence[Dict[str, Any]]) -> str:
    """Return the summary as a Markdown table."""
    lines = ['| law | EA [N] | variation | shape | plane | episodes | eta | false successes | '
             'E | rotations taut (median) | lost tensions | failures |',
             '|---|---|---|---|---|---|---|---|---|---|---|---|']
    for c in cells:
        cost = '-' if c['cost'] is None else f"{c['cost']:.1f}"
        taut = '-' if c['rotations_taut'] is None else f"{c['rotations_taut']:.3f}"
        lines.append(f"| {c['law']} | {c['ea']:.0f} | {c['variation']:.1f} | {c['shape']} | "
                     f"{c['plane']} | {c['episodes']} | {100 * c['eta']:.0f} % | "
                     f"{c['false_successes']} | "
                     f"{cost} | {taut} | {c['lost_tension']} | "
                     f"{', '.join(c['reasons']) or '-'} |")
    return '\n'.join(lines) + '\n'


def parse_args(argv=None) -> argparse.Namespace:
    """Parse the command line (see the module docstring)."""
    p = argparse.ArgumentParser(prog='python -m velcro_eval.physics_matrix',
                                description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument('--laws', default='kendall,constant,table', help='sim peel laws')
    p.add_argument('--ea', default='1000,4000,20000,50000', help='sim axial stiffness EA [N]')
    p.add_argument('--variation', default='0,0.3', help='strength variation along the strap')
    p.add_argument('--shapes', default='flat,arc,corner', help='paper shapes')
    p.add_argument('--planes', default='horizontal,vertical',
                   help=f'strap planes: {", ".join(PLANES)}')
    p.add_argument('--configs', type=int, default=10, help='configurations per cell')
    p.add_argument('--seed', type=int, default=3939, help='root seed of the configurations')
    p.add_argument('--strap-ea-guess', type=float, default=4000.0,
                   help="the peeling nodes' strap_ea [N]")
    p.add_argument('--workers', type=int, default=2, help='worker processes')
    p.add_argument('--json', metavar='OUT', help='write every episode here')
    p.add_argument('--markdown', metavar='OUT', help='write the cell table here')
    return p.parse_args(argv)


def main(argv=None) -> int:
    """Run the matrix; print one line per episode and the cell table."""
    args = parse_args(argv)
    planes = args.planes.split(',')
    unknown = sorted(set(planes) - set(PLANES))
    if unknown:
        print(f'--planes: unknown {unknown}; choose from {list(PLANES)}', file=sys.stderr)
        return 2
    jobs = [{'law': law, 'ea': float(ea), 'variation': float(var), 'shape': shape,
             'plane': plane, 'seed': args.seed, 'index': index, 'guess': args.strap_ea_guess}
            for law, ea, var, shape, plane, index in itertools.product(
                args.laws.split(','), args.ea.split(','), args.variation.split(','),
                args.shapes.split(','), planes, range(args.configs))]
    rows = []
    with ProcessPoolExecutor(max_workers=max(1, args.workers)) as pool:
        for row in pool.map(_run, jobs):
            if 'unplaced' in row:
                print(f"{row['law']:8s} {row['shape']} {row['plane']} {row['index']}: "
                      f"skipped, {row['unplaced']}", flush=True)
                continue
            rows.append(row)
            print(f"{row['law']:8s} EA {row['ea']:7.0f} var {row['variation']:.1f} "
                  f"{row['shape']:6s} {row['plane']:17s} {row['index']:2d}: "
                  f"{'ok  ' if row['success'] else 'FAIL'} {row['reason']:14s} "
                  f"E {row['cost']:6.1f} taut {row['rotation_taut_fraction'] or 0:.3f} "
                  f"lost {row['lost_tension']}"
                  f"{' FALSE SUCCESS' if row['false_success'] else ''}", flush=True)
    table = markdown(summarize(rows))
    print(table)
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=1), encoding='utf-8')
        print(f'wrote {args.json}')
    if args.markdown:
        Path(args.markdown).write_text(table, encoding='utf-8')
        print(f'wrote {args.markdown}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
