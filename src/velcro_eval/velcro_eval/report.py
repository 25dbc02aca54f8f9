# Copyright 2026 Velcro peeling maintainers. Licensed under the Apache License 2.0.
"""
``python -m velcro_eval.report``: generate docs/results.md from fresh runs.

One command runs

1. the paper's protocol: flat, arc and corner x 200 configurations at 1 deg
   beta noise, both methods, with and without the look-ahead guard;
2. the noise sweep 0.5, 2, 3 and 5 deg (with and without the guard);
3. the beyond-paper scenarios of ``config/scenarios/beyond_paper.yaml`` (each
   repeated with different noise seeds), with and without the guard;

and writes ``docs/results.md`` with the results next to the paper's Table I
(E) and Table II (eta).  Every number in the document comes from these runs.
"""

from __future__ import annotations

import argparse
from dataclasses import replace
import datetime
import json
import os
import platform
import sys
import time
from typing import Any, Dict, List, Optional, Sequence

from velcro_eval.episode import EpisodeConfig, METHODS
from velcro_eval.evaluate import (
    aggregate, default_workers, estimator_params_from, load_scenario_file, PAPER_SHAPES,
    planner_config_from, run_evaluation)

#: The paper's Table I (E) and Table II (eta, %), flat / arc / corner.
PAPER_E = {'full_obs': {'flat': 50.0, 'arc': 51.3, 'corner': 50.6},
           'pf_heuristic': {'flat': 67.4, 'arc': 85.1, 'corner': 103.7}}
PAPER_ETA = {'full_obs': {'flat': 100.0, 'arc': 100.0, 'corner': 100.0},
             'pf_heuristic': {'flat': 100.0, 'arc': 100.0, 'corner': 98.5}}
#: The issue's targets for the PF heuristic: ratio to Full-Obs and eta (%).
TARGET_RATIO = {'flat': 1.35, 'arc': 1.66, 'corner': 2.05}
TARGET_ETA = {'flat': 100.0, 'arc': 100.0, 'corner': 98.5}
SWEEP_NOISE = (0.5, 2.0, 3.0, 5.0)
BEYOND_FILE = os.path.join('config', 'scenarios', 'beyond_paper.yaml')
LABEL = {'full_obs': 'Full-Obs', 'pf_heuristic': 'Ours (PF heuristic)'}


def _f(value, spec='.1f') -> str:
    if value is None:
        return '-'
    return format(value, spec)


def run_block(shapes: Sequence[str], episodes: int, seed: int, config: EpisodeConfig,
              workers: int, scenarios: Optional[dict] = None, label: str = '') -> dict:
    """Run one evaluation block; return its aggregated results and wall time."""
    start = time.monotonic()
    rows = run_evaluation(shapes, episodes, seed, config, METHODS, workers, scenarios,
                          progress=True, label=label)
    wall = time.monotonic() - start
    return {'results': aggregate(rows, shapes, METHODS), 'wall_s': wall,
            'episodes': episodes, 'shapes': list(shapes),
            'noise_deg': config.noise_deg, 'guard': config.planner.guard_enabled}


def table_paper(block_guard: dict, block_noguard: dict) -> List[str]:
    """Return Tables I and II side by side with the paper's numbers."""
    lines = ['### Table I: total cost E per episode (mean +- std over successful episodes)', '',
             '| shape | Full-Obs (paper) | Full-Obs (ours) | Full-Obs dev. | '
             'Ours (paper) | Ours, guard | Ours, no guard | ratio paper | ratio guard | '
             'ratio no guard | ratio target |',
             '|---|---|---|---|---|---|---|---|---|---|---|']
    for shape in PAPER_SHAPES:
        fo = block_guard['results']['full_obs'][shape]
        pg = block_guard['results']['pf_heuristic'][shape]
        pn = block_noguard['results']['pf_heuristic'][shape]
        dev = None if fo['mean_cost'] is None else \
            100.0 * (fo['mean_cost'] / PAPER_E['full_obs'][shape] - 1.0)
        paper_ratio = PAPER_E['pf_heuristic'][shape] / PAPER_E['full_obs'][shape]
        lines.append(
            f'| {shape} | {PAPER_E["full_obs"][shape]:.1f} | '
            f'{_f(fo["mean_cost"])} +- {_f(fo["std_cost"])} | {_f(dev, "+.1f")} % | '
            f'{PAPER_E["pf_heuristic"][shape]:.1f} | '
            f'{_f(pg["mean_cost"])} +- {_f(pg["std_cost"])} | '
            f'{_f(pn["mean_cost"])} +- {_f(pn["std_cost"])} | {paper_ratio:.2f} | '
            f'{_f(pg["ratio_to_full_obs"], ".2f")} | {_f(pn["ratio_to_full_obs"], ".2f")} | '
            f'<= {TARGET_RATIO[shape]:.2f} |')
    lines += ['', '### Table II: success rate eta (%)', '',
              '| shape | Full-Obs (paper) | Full-Obs (ours) | Ours (paper) | Ours, guard | '
              'Ours, no guard | target | failures (guard) | failures (no guard) |',
              '|---|---|---|---|---|---|---|---|---|']
    for shape in PAPER_SHAPES:
        fo = block_guard['results']['full_obs'][shape]
        pg = block_guard['results']['pf_heuristic'][shape]
        pn = block_noguard['results']['pf_heuristic'][shape]
        lines.append(
            f'| {shape} | {PAPER_ETA["full_obs"][shape]:.0f} | '
            f'{100 * fo["success_rate"]:.1f} | {PAPER_ETA["pf_heuristic"][shape]:.1f} | '
            f'{100 * pg["success_rate"]:.1f} | {100 * pn["success_rate"]:.1f} | '
            f'>= {TARGET_ETA[shape]:.1f} | {_failures(pg)} | {_failures(pn)} |')
    return lines


def _failures(entry: dict) -> str:
    items = [f'{k} {v}' for k, v in entry['failures'].items() if v]
    return ', '.join(items) if items else 'none'


def table_detail(block: dict, title: str) -> List[str]:
    """Return every per-shape, per-method figure of a block."""
    lines = [f'#### {title}', '',
             '| shape | method | episodes | eta % | eta % (detach ok) | E mean | E std | '
             'E median | ratio | '
             'hinge RMSE cm | theta RMSE deg | steps | peel | non-peel | explorations | '
             'guard acts | failures |',
             '|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|']
    for shape in block['shapes']:
        for method in METHODS:
            e = block['results'][method][shape]
            lines.append(
                f'| {shape} | {method} | {e["episodes"]} | {100 * e["success_rate"]:.1f} | '
                f'{100 * e.get("success_rate_detach_ok", e["success_rate"]):.1f} | '
                f'{_f(e["mean_cost"])} | {_f(e["std_cost"])} | {_f(e["median_cost"])} | '
                f'{_f(e.get("ratio_to_full_obs"), ".2f")} | {_f(e["rmse_hinge_cm"], ".2f")} | '
                f'{_f(e["rmse_theta_deg"], ".2f")} | {_f(e["mean_steps"], ".0f")} | '
                f'{_f(e["mean_peel_actions"], ".0f")} | {_f(e["mean_nonpeel_actions"], ".0f")} | '
                f'{_f(e["mean_explorations"], ".1f")} | {e["guard_interventions"]} | '
                f'{_failures(e)} |')
    lines.append('')
    lines.append(f'Wall time {block["wall_s"]:.1f} s.')
    return lines


def table_sweep(blocks: Dict[str, Dict[bool, dict]]) -> List[str]:
    """Return the noise-sweep table: eta and E of both methods per noise level."""
    lines = ['| noise (deg) | shape | Full-Obs E | Ours E (guard) | ratio (guard) | '
             'eta % (guard) | Ours E (no guard) | ratio (no guard) | eta % (no guard) | '
             'theta RMSE deg (guard) |',
             '|---|---|---|---|---|---|---|---|---|---|']
    for noise in sorted(blocks, key=float):
        for shape in PAPER_SHAPES:
            g = blocks[noise][True]['results']
            n = blocks[noise].get(False, blocks[noise][True])['results']
            lines.append(
                f'| {float(noise):g} | {shape} | {_f(g["full_obs"][shape]["mean_cost"])} | '
                f'{_f(g["pf_heuristic"][shape]["mean_cost"])} | '
                f'{_f(g["pf_heuristic"][shape]["ratio_to_full_obs"], ".2f")} | '
                f'{100 * g["pf_heuristic"][shape]["success_rate"]:.1f} | '
                f'{_f(n["pf_heuristic"][shape]["mean_cost"])} | '
                f'{_f(n["pf_heuristic"][shape]["ratio_to_full_obs"], ".2f")} | '
                f'{100 * n["pf_heuristic"][shape]["success_rate"]:.1f} | '
                f'{_f(g["pf_heuristic"][shape]["rmse_theta_deg"], ".1f")} |')
    return lines


def table_beyond(guard: dict, noguard: dict) -> List[str]:
    """Return the table of the beyond-paper scenarios, with and without the guard."""
    lines = ['| scenario | Full-Obs E | Full-Obs eta % | Ours E (guard) | ratio | eta % (guard) '
             '| failures (guard) | Ours E (no guard) | eta % (no guard) | failures (no guard) |',
             '|---|---|---|---|---|---|---|---|---|---|']
    for shape in guard['shapes']:
        fo = guard['results']['full_obs'][shape]
        g = guard['results']['pf_heuristic'][shape]
        n = noguard['results']['pf_heuristic'][shape]
        lines.append(
            f'| {shape} | {_f(fo["mean_cost"])} | {100 * fo["success_rate"]:.1f} | '
            f'{_f(g["mean_cost"])} | {_f(g["ratio_to_full_obs"], ".2f")} | '
            f'{100 * g["success_rate"]:.1f} | {_failures(g)} | {_f(n["mean_cost"])} | '
            f'{100 * n["success_rate"]:.1f} | {_failures(n)} |')
    return lines


def table_failures(blocks: Dict[str, dict]) -> List[str]:
    """Return where the PF heuristic failed, and how often from a near-zone start."""
    lines = ['| shape | guard | failures | at the first peels | in between | on the detaching '
             'peel | failed with phi - theta > 150 deg at the start | episodes starting '
             'there |',
             '|---|---|---|---|---|---|---|---|']
    for label, block in blocks.items():
        for shape in block['shapes']:
            e = block['results']['pf_heuristic'][shape]
            stages = e.get('failure_stages', {})
            total = sum(e['failures'].values())
            lines.append(
                f'| {shape} | {label} | {total} | {stages.get("start", 0)} | '
                f'{stages.get("middle", 0)} | {stages.get("detach", 0)} | '
                f'{e.get("failures_initial_angle_above_150", 0)} | '
                f'{e.get("episodes_initial_angle_above_150", 0)} |')
    return lines


def verdict(block: dict) -> List[str]:
    """Return the target check lines of the paper-protocol block."""
    out = []
    for shape in PAPER_SHAPES:
        fo = block['results']['full_obs'][shape]
        pf = block['results']['pf_heuristic'][shape]
        dev = abs(fo['mean_cost'] / PAPER_E['full_obs'][shape] - 1.0) if fo['mean_cost'] \
            else None
        ok_fo = dev is not None and dev <= 0.05 and fo['success_rate'] == 1.0
        ratio = pf['ratio_to_full_obs']
        ok_ratio = ratio is not None and ratio <= TARGET_RATIO[shape]
        ok_eta = 100 * pf['success_rate'] >= TARGET_ETA[shape]
        out.append(f'- {shape}: Full-Obs within 5 % of the paper and eta 100 %: '
                   f'{"met" if ok_fo else "NOT met"}; PF ratio {_f(ratio, ".2f")} <= '
                   f'{TARGET_RATIO[shape]:.2f}: {"met" if ok_ratio else "NOT met"}; PF eta '
                   f'{100 * pf["success_rate"]:.1f} % >= {TARGET_ETA[shape]:.1f} %: '
                   f'{"met" if ok_eta else "NOT met"}.')
    return out


def build_markdown(doc: dict) -> str:
    """Return the text of docs/results.md from the report document."""
    main_g = doc['paper'][True]
    main_n = doc['paper'][False]
    cfg = doc['config']
    lines = [
        '# Results',
        '',
        '<!-- Generated by `python -m velcro_eval.report`; do not edit by hand. -->',
        '',
        f'Generated {doc["generated"]} on {doc["machine"]} with {cfg["workers"]} workers '
        f'(total {doc["total_wall_s"]:.0f} s). Seed {cfg["seed"]}; '
        f'{cfg["episodes"]} configurations per shape from `velcro_sim.generators`; beta noise '
        "1 deg unless stated; E in the paper's units (c1 = 1 per cm, c2 = 1 per rad, "
        'integrated along the true motion path); ideal execution of actions.',
        'Both methods run on the same configurations and sensor-noise streams. E statistics '
        'are over successful episodes (a failed episode stops early). "Guard" is the '
        'beyond-paper part of `velcro_controller.planner` (on by default): the look-ahead '
        'guard (eq. 3 on the particles, widened by a curvature bound; shortened steps or '
        'an exploration instead of a risky peel) and its bend compensation (theta offset '
        'from the peel gain that F2 reports). "No guard" is Algorithm 1 as written.',
        '',
        "## The paper's protocol (200 configurations per shape, 1 deg noise)",
        '',
    ]
    lines += table_paper(main_g, main_n)
    lines += ['', '### Targets (guard on)', '']
    lines += verdict(main_g)
    lines += ['', '### Targets (guard off)', '']
    lines += verdict(main_n)
    lines += ['', '### Where the PF heuristic fails', '',
              'Stages: the first two peels (the filter still holds its theta prior), the '
              "peel that detaches the strap's end (a run-away peel once phi - theta nears "
              '180 deg), or in between; the last two columns count the episodes that start '
              'with phi - theta above 150 deg (velcro_sim.generators sets the start). '
              'A detaching peel ending in the zone counts as a failure here; the column '
              '"eta % (detach ok)" below counts it as a success instead.', '']
    lines += table_failures({'on': main_g, 'off': main_n})
    lines += ['', '### All figures', '']
    lines += table_detail(main_g, 'Guard on')
    lines += ['']
    lines += table_detail(main_n, 'Guard off (Algorithm 1 as written)')
    if doc.get('ablation'):
        lines += ['']
        lines += table_detail(doc['ablation'], 'Guard on without its bend compensation '
                                               '(look-ahead only)')
    lines += ['', '## Noise sweep (200 configurations per shape)', '']
    sweep = dict(doc['sweep'])
    sweep['1.0'] = doc['paper']
    lines += table_sweep(sweep)
    if doc.get('beyond'):
        lines += ['', f'## Beyond-paper scenarios (`{doc["beyond_file"]}`, '
                  f'{doc["beyond"][True]["episodes"]} noise seeds each, 1 deg noise)', '']
        lines += table_beyond(doc['beyond'][True], doc['beyond'][False])
    lines += ['', '## Configuration', '', '```json',
              json.dumps(cfg, indent=2, sort_keys=True), '```', '']
    return '\n'.join(lines)


def source_digest() -> Dict[str, str]:
    """Return a short SHA-256 of each core package's sources (which code made the numbers)."""
    import hashlib
    import importlib

    out = {}
    for name in ('velcro_sim', 'velcro_estimator', 'velcro_controller', 'velcro_eval'):
        pkg = importlib.import_module(name)
        root = os.path.dirname(os.path.abspath(pkg.__file__))
        digest = hashlib.sha256()
        for fname in sorted(os.listdir(root)):
            if fname.endswith('.py'):
                with open(os.path.join(root, fname), 'rb') as stream:
                    digest.update(fname.encode() + stream.read())
        out[name] = digest.hexdigest()[:12]
    return out


def main(argv: Optional[Sequence[str]] = None) -> int:
    """Entry point of ``python -m velcro_eval.report``."""
    p = argparse.ArgumentParser(prog='velcro report', description=__doc__.split('\n')[0])
    p.add_argument('--episodes', type=int, default=200, help='configurations per shape')
    p.add_argument('--beyond-episodes', type=int, default=50,
                   help='noise seeds per beyond-paper scenario (default 50)')
    p.add_argument('--seed', type=int, default=0)
    p.add_argument('--workers', type=int, help='worker processes (default: cores)')
    p.add_argument('--out', default=os.path.join('docs', 'results.md'))
    p.add_argument('--json', help='also write the raw report document as JSON')
    p.add_argument('--no-sweep', action='store_true', help='skip the noise sweep')
    p.add_argument('--beyond-file', default=BEYOND_FILE)
    args = p.parse_args(argv)
    if args.episodes < 1 or args.beyond_episodes < 1:
        p.error('--episodes and --beyond-episodes must be >= 1')
    if args.workers is not None and args.workers < 1:
        p.error('--workers must be >= 1')
    workers = args.workers or default_workers()
    from velcro_eval import episode as _episode
    _episode._sim_modules()
    _episode._filter_module()
    digest = source_digest()
    planner = planner_config_from(None)
    base = EpisodeConfig(planner=planner, filter_overrides=estimator_params_from(None))
    start = time.monotonic()

    def cfg(noise: float, guard: bool) -> EpisodeConfig:
        return replace(base, noise_deg=noise, planner=replace(planner, guard_enabled=guard))

    doc: Dict[str, Any] = {'paper': {}, 'sweep': {}, 'beyond': {}}
    for guard in (True, False):
        doc['paper'][guard] = run_block(PAPER_SHAPES, args.episodes, args.seed,
                                        cfg(1.0, guard), workers,
                                        label=f'1 deg guard={guard}')
    ablation = replace(cfg(1.0, True), planner=replace(planner, guard_enabled=True,
                                                       bend_compensation=False))
    doc['ablation'] = run_block(PAPER_SHAPES, args.episodes, args.seed, ablation, workers,
                                label='1 deg guard without bend compensation')
    if not args.no_sweep:
        for noise in SWEEP_NOISE:
            doc['sweep'][str(noise)] = {}
            for guard in (True, False):
                doc['sweep'][str(noise)][guard] = run_block(
                    PAPER_SHAPES, args.episodes, args.seed, cfg(noise, guard), workers,
                    label=f'{noise:g} deg guard={guard}')
    if os.path.isfile(args.beyond_file):
        scenarios = load_scenario_file(args.beyond_file)
        for guard in (True, False):
            doc['beyond'][guard] = run_block(list(scenarios), args.beyond_episodes, args.seed,
                                             cfg(1.0, guard), workers, scenarios,
                                             label=f'beyond guard={guard}')
        doc['beyond_file'] = args.beyond_file
    doc['total_wall_s'] = time.monotonic() - start
    doc['generated'] = datetime.datetime.now(datetime.timezone.utc).strftime(
        '%Y-%m-%d %H:%M UTC')
    doc['machine'] = f'{platform.machine()} ({os.cpu_count()} cores), Python ' \
                     f'{platform.python_version()}'
    doc['config'] = {'episodes': args.episodes, 'beyond_episodes': args.beyond_episodes,
                     'seed': args.seed, 'workers': workers,
                     'planner': planner.__dict__, 'filter_overrides': base.filter_overrides,
                     'source_sha256': digest}
    text = build_markdown(doc)
    os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
    with open(args.out, 'w', encoding='utf-8') as stream:
        stream.write(text)
    print(f'wrote {args.out}')
    if args.json:
        with open(args.json, 'w', encoding='utf-8') as stream:
            json.dump(doc, stream, indent=2, default=str)
    return 0


if __name__ == '__main__':
    sys.exit(main())
