# Copyright 2026 Velcro peeling maintainers. Licensed under the Apache License 2.0.
"""
``python -m velcro_eval.report``: generate docs/results.md from fresh runs.

One command runs

1. the paper's protocol: flat, arc and corner x 200 configurations at 1 deg
   beta noise, both methods, with the shipped configuration ("improved"), with
   every addition beyond the paper off ("paper-exact", ``--paper-exact``) and
   with the configuration before issue 7 ("guard, before issue 7");
2. the ablation: the improved method with each kept lever switched off;
3. the oracle ladder on corners (diagnostic: theta or the hinge from the truth);
4. the noise sweep (3 and 5 deg; improved and paper-exact);
5. the beyond-paper scenarios of ``config/scenarios/beyond_paper.yaml`` (each
   repeated with different noise seeds), improved and paper-exact;
6. the exploration schedules against each other (:data:`SCHEDULES`): the E
   ratios and corner theta at 1 deg, corners at 3 deg, and those corners again
   with the true theta where F3 runs (the oracle ladder's second rung), which
   tells a loss the theta estimate causes from one the schedule does;
7. the tension channel, beyond the paper's protocol (``--tension``: peels
   report their end tension, and a peel whose tension rose explores): the
   shipped configuration and the sparser schedule it allows
   (:data:`TENSION_SCHEDULE`), at 1, 3 and 5 deg noise, and the beyond-paper
   scenarios;
8. Fig. 5-like plots of one arc and one corner episode;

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

from velcro_estimator import params as params_mod
from velcro_estimator.particle_filter import FilterConfig
from velcro_eval.episode import EpisodeConfig, METHODS
from velcro_eval.evaluate import (
    aggregate, default_workers, estimator_params_from, load_scenario_file, paper_exact_configs,
    PAPER_SHAPES, planner_config_from, run_evaluation)

#: The levers of issue 7 the ablation switches off one at a time (planner and
#: filter parameter changes applied to the shipped configuration).
ABLATION = (
    ('paper decomposition (F1/F2/F3 columns)', {}, {'decomposition': 'paper'}),
    ('no rotation-geometry update', {}, {'rotation_update': False}),
    ("theta from the paper's line/arc fit", {}, {'theta_source': 'fit'}),
    ('no exploration schedule (z only)', {'explore_spacing': 0.0, 'explore_until_theta': False},
     {}),
    ('no initial triangulation', {'explore_until_theta': False}, {}),
    ('no blind probes (blind peels of the guarded step_length, as before them)',
     {'blind_step': 0.0, 'guard_enabled': True}, {}),
    ("explorations to Algorithm 1's side (-30 deg, then -20 deg)",
     {'explore_dphi_deg': -30.0, 'explore_dphi_measured_deg': -20.0}, {}),
    ('blind-start explorations of +20 deg too (rejected: they lose arcs when rotations turn '
     'about the estimated hinge)', {'explore_dphi_deg': 20.0}, {}),
    ('explorations of +30 deg once theta is measured too', {'explore_dphi_measured_deg': 30.0},
     {}),
    ('no theta-drift trigger', {'explore_drift_deg': 0.0}, {}),
    ('track of hinges to 3 mm only (round 1)', {}, {'track_max_std': 0.003}),
    ('unresolved hinges not fused', {}, {'track.resolve_sigmas': 0.0}),
    ('track curvature prior 10 /m (round 1)', {}, {'track.curvature_std': 10.0}),
    ('no curvature feed-forward', {}, {'theta_curvature_feedforward': False}),
    ("no theta jumps (eq. 7's Gaussian walk of the same variance per metre)", {},
     {'process_theta_jump_rate': 0.0,
      'process_theta_per_sqrt_m': FilterConfig().paper_exact().process_theta_per_sqrt_m}),
    ('with the look-ahead guard (off in the shipped configuration)', {'guard_enabled': True},
     {}),
    ('no convex margin (phi - theta = 90 deg)', {'convex_margin_deg': 0.0}, {}),
    ("reorientations in full (Algorithm 1's correction)", {'reorient_gain': 1.0}, {}),
    ("peels of 1 cm (Algorithm 1's d)", {'step_length': 0.01}, {}),
    ("Algorithm 1's health-index explorations", {'explore_on_health': True}, {}),
)
ORACLE_LADDER = ('none', 'theta_f3', 'theta_all', 'hinge')
#: With the tension channel, a run-away peel shows in the tension, so the schedule may be
#: sparser: one exploration every 10 cm (chosen on seed 31337).
TENSION_SCHEDULE = ('sparser schedule (explore_spacing 10 cm)', {'explore_spacing': 0.10})
#: Exploration schedules of the direction-only method (planner changes to the shipped one):
#: the flat-strap E is mostly explorations, and corners under noise need them.
_AT_30 = {'explore_dphi_measured_deg': 30.0, 'explore_drift_deg': 0.0}
SCHEDULES = (
    ('shipped: +20 deg every 7 cm or 10 deg of theta drift, 5 mm peels', {}),
    ('+30 deg every 7 cm, 5 mm peels (shipped before the drift trigger)', _AT_30),
    ('+30 deg every 5 cm, 5 mm peels (shipped before the theta jumps)',
     {**_AT_30, 'explore_spacing': 0.05}),
    ('shipped without the initial triangulation', {'explore_until_theta': False}),
    ('before: +30 deg every 5 cm, health-index explorations, 1 cm peels',
     {**_AT_30, 'step_length': 0.01, 'explore_on_health': True, 'explore_spacing': 0.05}),
    ('+20 deg every 4.5 cm, 1 cm peels',
     {**_AT_30, 'explore_dphi_deg': 20.0, 'explore_dphi_measured_deg': 20.0,
      'explore_spacing': 0.045, 'step_length': 0.01}),
    ('shipped, every 10 cm', TENSION_SCHEDULE[1]),
    ('+45 deg every 5 cm, 5 mm peels',
     {**_AT_30, 'explore_dphi_deg': 45.0, 'explore_dphi_measured_deg': 45.0,
      'explore_spacing': 0.05}),
)
SCHEDULE_NOISE = 3.0

#: The paper's Table I (E) and Table II (eta, %), flat / arc / corner.
PAPER_E = {'full_obs': {'flat': 50.0, 'arc': 51.3, 'corner': 50.6},
           'pf_heuristic': {'flat': 67.4, 'arc': 85.1, 'corner': 103.7}}
PAPER_ETA = {'full_obs': {'flat': 100.0, 'arc': 100.0, 'corner': 100.0},
             'pf_heuristic': {'flat': 100.0, 'arc': 100.0, 'corner': 98.5}}
#: The issue's targets for the PF heuristic: ratio to Full-Obs and eta (%).
TARGET_RATIO = {'flat': 1.35, 'arc': 1.66, 'corner': 2.05}
TARGET_ETA = {'flat': 100.0, 'arc': 100.0, 'corner': 98.5}
SWEEP_NOISE = (3.0, 5.0)
BEYOND_FILE = os.path.join('config', 'scenarios', 'beyond_paper.yaml')
LABEL = {'full_obs': 'Full-Obs', 'pf_heuristic': 'Ours (PF heuristic)'}


def _f(value, spec='.1f') -> str:
    if value is None:
        return '-'
    return format(value, spec)


def run_block(shapes: Sequence[str], episodes: int, seed: int, config: EpisodeConfig,
              workers: int, scenarios: Optional[dict] = None, label: str = '',
              methods: Sequence[str] = METHODS) -> dict:
    """Run one evaluation block; return its aggregated results and wall time."""
    start = time.monotonic()
    rows = run_evaluation(shapes, episodes, seed, config, methods, workers, scenarios,
                          progress=True, label=label)
    wall = time.monotonic() - start
    return {'results': aggregate(rows, shapes, methods), 'wall_s': wall,
            'episodes': episodes, 'shapes': list(shapes),
            'noise_deg': config.noise_deg, 'guard': config.planner.guard_enabled}


def table_paper(block_guard: dict, block_noguard: dict) -> List[str]:
    """Return Tables I and II side by side with the paper's numbers (improved, paper-exact)."""
    lines = ['### Table I: total cost E per episode (mean +- std over successful episodes)', '',
             '| shape | Full-Obs (paper) | Full-Obs (ours) | Full-Obs dev. | '
             'Ours (paper) | Ours, improved | Ours, paper-exact | ratio paper | '
             'ratio improved | ratio paper-exact | ratio target |',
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
              '| shape | Full-Obs (paper) | Full-Obs (ours) | Ours (paper) | Ours, improved | '
              'Ours, paper-exact | target | failures (improved) | failures (paper-exact) |',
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
    lines = ['| noise (deg) | shape | Full-Obs E | Ours E (improved) | ratio (improved) | '
             'eta % (improved) | Ours E (paper-exact) | ratio (paper-exact) | '
             'eta % (paper-exact) | theta RMSE deg (improved) |',
             '|---|---|---|---|---|---|---|---|---|---|']
    for noise in sorted(blocks, key=float):
        for shape in PAPER_SHAPES:
            g = blocks[noise]['improved']['results']
            n = blocks[noise].get('paper', blocks[noise]['improved'])['results']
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
    lines = ['| scenario | Full-Obs E | Full-Obs eta % | Ours E (improved) | ratio | '
             'eta % (improved) | failures (improved) | theta RMSE deg | Ours E (paper-exact) | '
             'eta % (paper-exact) | failures (paper-exact) |',
             '|---|---|---|---|---|---|---|---|---|---|---|']
    for shape in guard['shapes']:
        fo = guard['results']['full_obs'][shape]
        g = guard['results']['pf_heuristic'][shape]
        n = noguard['results']['pf_heuristic'][shape]
        lines.append(
            f'| {shape} | {_f(fo["mean_cost"])} | {100 * fo["success_rate"]:.1f} | '
            f'{_f(g["mean_cost"])} | {_f(g["ratio_to_full_obs"], ".2f")} | '
            f'{100 * g["success_rate"]:.1f} | {_failures(g)} | '
            f'{_f(g["rmse_theta_deg"], ".1f")} | {_f(n["mean_cost"])} | '
            f'{100 * n["success_rate"]:.1f} | {_failures(n)} |')
    return lines


def table_failures(blocks: Dict[str, dict]) -> List[str]:
    """Return where the PF heuristic failed, and how often from a near-zone start."""
    lines = ['| shape | configuration | failures | at the first peels | in between | '
             'on the detaching peel | failed with phi - theta > 150 deg at the start | '
             'episodes starting there |',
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


def table_ablation(main: dict, blocks: Dict[str, dict]) -> List[str]:
    """Return the ablation: each lever off, per shape (eta, E ratio, theta and hinge RMSE)."""
    lines = ['| configuration | shape | eta % | E mean | ratio | theta RMSE deg | theta RMSE '
             'per length peeled deg | hinge RMSE cm | explorations |',
             '|---|---|---|---|---|---|---|---|---|']
    for label, block in blocks.items():
        for shape in block['shapes']:
            e = block['results']['pf_heuristic'][shape]
            base = main['results']['full_obs'][shape]['mean_cost']
            ratio = e['mean_cost'] / base if e['mean_cost'] and base else None
            lines.append(
                f'| {label} | {shape} | {100 * e["success_rate"]:.1f} | '
                f'{_f(e["mean_cost"])} | {_f(ratio, ".2f")} | '
                f'{_f(e["rmse_theta_deg"], ".1f")} | {_f(e.get("rmse_theta_peeled_deg"), ".1f")}'
                f' | {_f(e["rmse_hinge_cm"], ".2f")} | {_f(e["mean_explorations"], ".1f")} |')
    return lines


def table_oracle(blocks: Dict[str, dict]) -> List[str]:
    """Return the oracle ladder (diagnostic only) per configuration."""
    lines = ['| configuration | theta / hinge given to the filter | shape | eta % | E mean | '
             'theta RMSE deg | hinge RMSE cm |', '|---|---|---|---|---|---|---|']
    text = {'none': 'estimated', 'theta_f3': 'true theta where F3 runs',
            'theta_all': 'true theta after every action', 'hinge': 'true hinge and r'}
    for key, block in blocks.items():
        label, oracle = key.split('|')
        for shape in block['shapes']:
            e = block['results']['pf_heuristic'][shape]
            lines.append(f'| {label} | {text[oracle]} | {shape} | {100 * e["success_rate"]:.1f}'
                         f' | {_f(e["mean_cost"])} | {_f(e["rmse_theta_deg"], ".1f")} | '
                         f'{_f(e["rmse_hinge_cm"], ".2f")} |')
    return lines


def table_tension(blocks: Dict[str, dict]) -> List[str]:
    """Return the tension-channel table: eta, E ratio, theta RMSE and rises per block."""
    lines = ['| configuration | noise (deg) | shape | eta % | E mean | ratio | theta RMSE deg | '
             'explorations | tension rises | failures |',
             '|---|---|---|---|---|---|---|---|---|---|']
    for label, block in blocks.items():
        name = label.split('|')[0]
        for shape in block['shapes']:
            e = block['results']['pf_heuristic'][shape]
            lines.append(
                f'| {name} | {block["noise_deg"]:g} | {shape} | {100 * e["success_rate"]:.1f} | '
                f'{_f(e["mean_cost"])} | {_f(e.get("ratio_to_full_obs"), ".2f")} | '
                f'{_f(e["rmse_theta_deg"], ".1f")} | {_f(e["mean_explorations"], ".1f")} | '
                f'{_f(e.get("mean_tension_rises"), ".2f")} | {_failures(e)} |')
    return lines


def table_schedules(blocks: Dict[str, dict]) -> List[str]:
    """Return the schedule table: ratios and corner theta at 1 deg, corner eta at 3 deg."""
    lines = ['| schedule | flat ratio | arc ratio | corner ratio | corner theta RMSE deg | '
             'the same per length peeled | '
             f'corner eta % | corner eta % at {SCHEDULE_NOISE:g} deg | the same with the true '
             'theta where F3 runs (diagnostic) | explorations per flat strap |',
             '|---|---|---|---|---|---|---|---|---|---|']
    for label, block in blocks.items():
        pf = block['1']['results']['pf_heuristic']
        noisy = block['noisy']['results']['pf_heuristic']['corner']
        oracle = block['oracle']['results']['pf_heuristic']['corner']
        lines.append(
            f'| {label} | {_f(pf["flat"].get("ratio_to_full_obs"), ".2f")} | '
            f'{_f(pf["arc"].get("ratio_to_full_obs"), ".2f")} | '
            f'{_f(pf["corner"].get("ratio_to_full_obs"), ".2f")} | '
            f'{_f(pf["corner"]["rmse_theta_deg"], ".1f")} | '
            f'{_f(pf["corner"].get("rmse_theta_peeled_deg"), ".1f")} | '
            f'{100 * pf["corner"]["success_rate"]:.1f} | {100 * noisy["success_rate"]:.1f} | '
            f'{100 * oracle["success_rate"]:.1f} | {_f(pf["flat"]["mean_explorations"], ".1f")} |')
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
    main_g = doc['paper']['improved']
    main_n = doc['paper']['paper']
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
        'are over successful episodes (a failed episode stops early). "Improved" is the '
        'shipped configuration (`config/planner.yaml`, `config/estimator.yaml`): the '
        'rotation geometry (tips before and after a rotation pin the hinge and r), the '
        'triangulated hinge track with its bounded-curvature theta smoother feeding F3, '
        'joint resampling, the exploration schedule (triangulate before the first peel, '
        "then explore every 7 cm, sooner on a curved track or when the filter's theta drifted "
        '10 deg; toward steep peel angles, +30 deg until theta is measured and +20 deg after, '
        'with blind probes of 5 mm before theta is measured) and the convex '
        'margin (peel at phi - theta = 80 deg, a margin from the run-away peel of a convex '
        "bend); theta's process noise is a slow walk with rare jumps (25 deg, 10 per metre) "
        'instead of a Gaussian walk; the look-ahead guard is off (since the probes it '
        'changes no outcome); '
        "the filter's sigma_1 is the simulated beta noise (a sensor's specification). "
        '"Paper-exact" (`./velcro eval --paper-exact`) is Algorithm 1 with the paper\'s '
        'filter: every addition beyond the paper off in the planner and the filter. '
        'The seeds tuned on were 7-19 (the convex margin was chosen on seed 8), 5150 and 9090 '
        "(the exploration angle), 421-425 (the blind probe's length), 31 (the theta "
        'jumps and the 7 cm spacing) and 41 (the drift trigger and the +20 deg explorations '
        'once theta is measured; checked on 43-46); this report uses others, but its arc '
        'result for +20 deg blind-start explorations (ablation below) was seen before +30 deg '
        'was kept, and the reorientation gain was compared on its seed.',
        '',
        "## The paper's protocol (200 configurations per shape, 1 deg noise)",
        '',
    ]
    lines += table_paper(main_g, main_n)
    lines += ['', '### Targets (improved)', '']
    lines += verdict(main_g)
    lines += ['', '### Targets (paper-exact)', '']
    lines += verdict(main_n)
    if doc.get('today'):
        lines += ['', "### Before issue 7 (Algorithm 1 with the guard, the paper's filter with "
                  'its line/arc fit; the bend compensation of that time was removed)', '']
        lines += verdict(doc['today'])
    lines += ['', '### Where the PF heuristic fails', '',
              'Stages: the first two peels (the filter still holds its theta prior), the '
              "peel that detaches the strap's end (a run-away peel once phi - theta nears "
              '180 deg), or in between; the last two columns count the episodes that start '
              'with phi - theta above 150 deg (velcro_sim.generators sets the start). '
              'A detaching peel ending in the zone counts as a failure here; the column '
              '"eta % (detach ok)" below counts it as a success instead.', '']
    blocks = {'improved': main_g, 'paper-exact': main_n}
    if doc.get('today'):
        blocks['before issue 7'] = doc['today']
    lines += table_failures(blocks)
    if doc.get('ablation'):
        lines += ['', f'## Ablation ({doc["ablation_episodes"]} configurations per shape, '
                  'PF heuristic only; ratio to the Full-Obs E of the main run)', '']
        abl = {'improved (all levers)': main_g, 'paper-exact': main_n}
        if doc.get('today'):
            abl['before issue 7'] = doc['today']
        abl.update(doc['ablation'])
        lines += table_ablation(main_g, abl)
    if doc.get('oracle'):
        lines += ['', f'## Oracle ladder (diagnostic only; {doc["oracle_episodes"]} corners)',
                  '']
        lines += table_oracle(doc['oracle'])
    if doc.get('schedules'):
        lines += ['', "## Exploration schedules (the paper's protocol)", '',
                  "On a flat strap the method's E above Full-Obs is almost all explorations "
                  '(out and back, about 0.7 each at 20 deg and 1.1 at 30 deg), so a cheaper '
                  'schedule costs less there. '
                  'Corners under noise need the explorations: between two of them the filter '
                  'sees a bend only through beta after each peel, which moves by less than the '
                  'noise (a 10 deg theta error moves the next beta by 0.7 deg at r = 10 cm, '
                  '0.15 deg at 50 cm), too slowly for the start of a tight bend. '
                  f'The ratios and theta are at 1 deg ({main_g["episodes"]} configurations per '
                  "shape, the main run's Full-Obs E); the corners at "
                  f'{SCHEDULE_NOISE:g} deg are {doc["schedule_episodes"]} configurations. '
                  'The last corner column gives the filter the true theta where F3 runs '
                  "(the oracle ladder's second rung, diagnostic only): a loss it removes is the "
                  "theta estimate's, one it keeps is the schedule's. Theta per length peeled "
                  "weights each step's error by the length that step peeled, so a shorter peel "
                  'cannot improve it by sampling the same error more often.', '']
        lines += table_schedules(doc['schedules'])
    lines += ['', '### All figures', '']
    lines += table_detail(main_g, 'Improved')
    lines += ['']
    lines += table_detail(main_n, "Paper-exact (Algorithm 1 and the paper's filter)")
    if doc.get('sweep'):
        lines += ['', f'## Noise sweep ({doc["sweep_episodes"]} configurations per shape)', '']
        lines += table_sweep(doc['sweep'])
    if doc.get('beyond'):
        lines += ['', f'## Beyond-paper scenarios (`{doc["beyond_file"]}`, '
                  f'{doc["beyond"]["improved"]["episodes"]} noise seeds each, 1 deg noise)', '']
        lines += table_beyond(doc['beyond']['improved'], doc['beyond']['paper'])
    if doc.get('tension'):
        lines += ['', "## The tension channel (beyond the paper's protocol)", '',
                  "The paper's protocol measures the force's direction only. A force/torque "
                  'sensor also measures its magnitude, and the ROS graph uses it: a peel whose '
                  'end tension rose over `tension_rise` (1.5) times the median of the last five '
                  'explores toward shallow peel angles (`velcro_controller.peeling_loop`). Here '
                  "the evaluation gives each peel its end tension, the strap's peel force at the "
                  "end state by Kendall's law with the ROS simulator's strap strengths "
                  '(`velcro_sim.peel_law`: k in 1 +- 0.2 per strap, +- 10 % along it, G w = 4 N) '
                  'and 5 % measurement noise. Ratios are to the Full-Obs E of the same '
                  'configurations and noise (the main run, the noise sweep and the beyond-paper '
                  'table above).', '']
        lines += table_tension(doc['tension'])
    if doc.get('plots'):
        lines += ['', '## Fig. 5-like episodes (improved)', '']
        for path in doc['plots']:
            lines.append(f'![{os.path.basename(path)}]({path})')
    lines += ['', '## Configuration', '', '```json',
              json.dumps(cfg, indent=2, sort_keys=True, default=str), '```', '']
    return '\n'.join(lines)


def today_configs(planner, filter_params: Dict[str, Any]):
    """Return the configuration before issue 7: the guard and that time's filter additions."""
    paper_planner, _ = paper_exact_configs(planner, filter_params)
    old = replace(paper_planner, guard_enabled=True, explore_on_divergence=True)
    fcfg = FilterConfig.from_mapping(filter_params)
    fcfg = replace(fcfg, decomposition='paper', rotation_update=False, theta_source='fit',
                   process_theta_per_sqrt_m=0.55, process_theta_jump_rate=0.0,
                   rotation_sigma_tip=0.001)
    return old, params_mod.to_params(fcfg)


def _ratios(block: dict) -> None:
    """Fill ratio_to_full_obs of a block whose Full-Obs results were copied in."""
    for shape, entry in block['results']['pf_heuristic'].items():
        base = block['results']['full_obs'][shape]['mean_cost']
        entry['ratio_to_full_obs'] = (entry['mean_cost'] / base
                                      if base and entry['mean_cost'] is not None else None)


def planner_from_params(planner, changes: Dict[str, Any]):
    """Return ``planner`` with parameter-file style changes (``_deg`` keys)."""
    from velcro_controller.planner import PlannerConfig
    values = dict(planner.__dict__)
    for key, value in changes.items():
        if key.endswith('_deg'):
            import math
            values[key[:-4]] = math.radians(float(value))
        else:
            values[key] = value
    return PlannerConfig(**values)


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


def run_schedules(doc: dict, args: argparse.Namespace, base: EpisodeConfig, planner,
                  workers: int) -> None:
    """Run the :data:`SCHEDULES` blocks into ``doc['schedules']`` (see the module docstring)."""
    main = doc['paper']['improved']
    for label, changes in SCHEDULES:
        cfg = replace(base, planner=planner_from_params(planner, changes))
        entry = {'1': main}
        if changes:
            entry['1'] = run_block(PAPER_SHAPES, main['episodes'], args.seed, cfg, workers,
                                   label=f'schedule {label[:20]}', methods=('pf_heuristic',))
            entry['1']['results']['full_obs'] = main['results']['full_obs']
            _ratios(entry['1'])
        for key, oracle in (('noisy', 'none'), ('oracle', 'theta_f3')):
            entry[key] = run_block(('corner',), args.schedule_episodes, args.seed,
                                   replace(cfg, noise_deg=SCHEDULE_NOISE, oracle=oracle),
                                   workers, label=f'schedule {oracle} {label[:20]}',
                                   methods=('pf_heuristic',))
        doc['schedules'][label] = entry


def run_tension(doc: dict, args: argparse.Namespace, base: EpisodeConfig, planner,
                workers: int) -> None:
    """Run the tension-channel blocks into ``doc['tension']`` (see the module docstring)."""
    sparse_label, sparse = TENSION_SCHEDULE
    configs = (('shipped configuration', replace(base, tension=True)),
               (sparse_label, replace(base, tension=True,
                                      planner=planner_from_params(planner, sparse))))
    for noise in (1.0,) + (() if args.no_sweep else SWEEP_NOISE):
        # The Full-Obs reference of the same noise: the main run's, or the sweep's.
        reference = doc['paper']['improved'] if noise == 1.0 else doc['sweep'][str(noise)][
            'improved']
        for label, cfg in configs:
            block = run_block(PAPER_SHAPES, reference['episodes'], args.seed,
                              replace(cfg, noise_deg=noise), workers,
                              label=f'tension {noise:g} deg {label[:20]}',
                              methods=('pf_heuristic',))
            block['results']['full_obs'] = reference['results']['full_obs']
            _ratios(block)
            doc['tension'][f'{label}|{noise:g}'] = block
    if os.path.isfile(args.beyond_file):
        scenarios = load_scenario_file(args.beyond_file)
        block = run_block(list(scenarios), args.beyond_episodes, args.seed, configs[0][1],
                          workers, scenarios, label='tension beyond',
                          methods=('pf_heuristic',))
        if doc['beyond'].get('improved'):
            block['results']['full_obs'] = doc['beyond']['improved']['results']['full_obs']
            _ratios(block)
        doc['tension']['shipped configuration, beyond-paper scenarios|1'] = block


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
    p.add_argument('--sweep-episodes', type=int, default=100,
                   help='configurations per shape of the noise sweep (default 100)')
    p.add_argument('--ablation-episodes', type=int, default=60,
                   help='configurations per shape of each ablation row (0: none; default 60)')
    p.add_argument('--oracle-episodes', type=int, default=100,
                   help='corners per oracle rung (0: none; default 100)')
    p.add_argument('--schedule-episodes', type=int, default=600,
                   help=f'corners at {SCHEDULE_NOISE:g} deg per exploration schedule (0: no '
                        'schedule table; default 600)')
    p.add_argument('--no-tension', action='store_true',
                   help='skip the tension-channel runs (beyond the paper protocol)')
    p.add_argument('--plots', action='store_true',
                   help='write Fig. 5-like PNGs of arc and corner episode 0 next to --out')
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
    fparams = estimator_params_from(None)
    base = EpisodeConfig(planner=planner, filter_overrides=fparams)
    p_planner, p_filter = paper_exact_configs(planner, fparams)
    paper = EpisodeConfig(planner=p_planner, filter_overrides=p_filter)
    t_planner, t_filter = today_configs(planner, fparams)
    today = EpisodeConfig(planner=t_planner, filter_overrides=t_filter)
    start = time.monotonic()
    doc: Dict[str, Any] = {'paper': {}, 'sweep': {}, 'beyond': {}, 'ablation': {},
                           'oracle': {}, 'schedules': {}, 'tension': {}}
    doc['paper']['improved'] = run_block(PAPER_SHAPES, args.episodes, args.seed, base,
                                         workers, label='1 deg improved')
    doc['paper']['paper'] = run_block(PAPER_SHAPES, args.episodes, args.seed, paper, workers,
                                      label='1 deg paper-exact', methods=('pf_heuristic',))
    doc['paper']['paper']['results']['full_obs'] = doc['paper']['improved']['results'][
        'full_obs']
    _ratios(doc['paper']['paper'])
    doc['today'] = run_block(PAPER_SHAPES, args.episodes, args.seed, today, workers,
                             label='1 deg before issue 7', methods=('pf_heuristic',))
    doc['today']['results']['full_obs'] = doc['paper']['improved']['results']['full_obs']
    _ratios(doc['today'])
    ab = args.ablation_episodes
    doc['ablation_episodes'] = ab
    for label, pchange, fchange in (ABLATION if ab > 0 else ()):
        pl = planner if not pchange else planner_from_params(planner, pchange)
        fp = dict(fparams)
        fp.update(fchange)
        doc['ablation'][label] = run_block(
            PAPER_SHAPES, ab, args.seed, replace(base, planner=pl, filter_overrides=fp),
            workers, label=label, methods=('pf_heuristic',))
    doc['oracle_episodes'] = args.oracle_episodes
    for name, cfg0 in (('improved', base), ('paper-exact', paper)):
        for oracle in (ORACLE_LADDER if args.oracle_episodes > 0 else ()):
            doc['oracle'][f'{name}|{oracle}'] = run_block(
                ('corner',), args.oracle_episodes, args.seed, replace(cfg0, oracle=oracle),
                workers, label=f'oracle {oracle} {name}', methods=('pf_heuristic',))
    doc['schedule_episodes'] = args.schedule_episodes
    if args.schedule_episodes > 0:
        run_schedules(doc, args, base, planner, workers)
    doc['sweep_episodes'] = args.sweep_episodes
    if not args.no_sweep:
        for noise in SWEEP_NOISE:
            doc['sweep'][str(noise)] = {
                'improved': run_block(PAPER_SHAPES, args.sweep_episodes, args.seed,
                                      replace(base, noise_deg=noise), workers,
                                      label=f'{noise:g} deg improved')}
            blk = run_block(PAPER_SHAPES, args.sweep_episodes, args.seed,
                            replace(paper, noise_deg=noise), workers,
                            label=f'{noise:g} deg paper-exact', methods=('pf_heuristic',))
            blk['results']['full_obs'] = doc['sweep'][str(noise)]['improved']['results'][
                'full_obs']
            _ratios(blk)
            doc['sweep'][str(noise)]['paper'] = blk
        doc['sweep']['1.0'] = doc['paper']
    if os.path.isfile(args.beyond_file):
        scenarios = load_scenario_file(args.beyond_file)
        for name, cfg0 in (('improved', base), ('paper', paper)):
            doc['beyond'][name] = run_block(list(scenarios), args.beyond_episodes, args.seed,
                                            cfg0, workers, scenarios,
                                            label=f'beyond {name}')
        doc['beyond_file'] = args.beyond_file
    if not args.no_tension:
        run_tension(doc, args, base, planner, workers)
    if args.plots:
        from velcro_eval.plots import plot_episodes
        out_dir = os.path.join(os.path.dirname(os.path.abspath(args.out)), 'figures')
        written = plot_episodes(out_dir, ('arc', 'corner'), [0], args.seed, base, None)
        doc['plots'] = [os.path.relpath(p, os.path.dirname(os.path.abspath(args.out)))
                        for p in written]
    doc['total_wall_s'] = time.monotonic() - start
    doc['generated'] = datetime.datetime.now(datetime.timezone.utc).strftime(
        '%Y-%m-%d %H:%M UTC')
    doc['machine'] = f'{platform.machine()} ({os.cpu_count()} cores), Python ' \
                     f'{platform.python_version()}'
    doc['config'] = {'episodes': args.episodes, 'beyond_episodes': args.beyond_episodes,
                     'seed': args.seed, 'workers': workers,
                     'planner': planner.__dict__, 'filter_parameters': base.filter_overrides,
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
