# Copyright 2026 Velcro peeling maintainers. Licensed under the Apache License 2.0.
"""
Figures like the paper's Fig. 5: how the particle filter evolves in an episode.

For one episode of the PF heuristic: (a) the surface with the true hinge track
(red) and a subset of the particles' hinges at the peeling steps (blue); (b)
mean and spread of theta and phi with the true values dotted; (c) mean and
spread of r with the truth; (d) the true phi - theta with the forbidden zone.
Matplotlib with the Agg backend (files only, no display).
"""

from __future__ import annotations

import math
import os
from typing import Dict, List, Optional, Sequence

import numpy as np

from velcro_estimator.strap_model import wrap_angle
from velcro_eval.episode import EpisodeConfig, make_rngs, run_episode


def _unwrap_deg(values: np.ndarray) -> np.ndarray:
    out = np.array(values, dtype=float)
    ok = np.isfinite(out)
    if ok.any():
        out[ok] = np.unwrap(out[ok])
    return np.degrees(out)


def plot_trace(result, scenario, path: str, title: str = '') -> str:
    """Write the Fig. 5-like PNG of one traced :class:`EpisodeResult` to ``path``."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    tr = result.trace
    true = tr['true']
    mean = tr['mean']
    std = tr['std']
    parts = tr['particles']
    peel = tr['s'] == 0
    steps = np.arange(len(true))
    fig, axes = plt.subplots(1, 4, figsize=(17, 4.2))

    ax = axes[0]
    surface = scenario.surface()
    s = np.linspace(0.0, scenario.strap_length, 300)
    pts = np.array([surface.pose(v)[:2] for v in s])
    ax.plot(100 * pts[:, 0], 100 * pts[:, 1], 'k-', lw=2, label='surface')
    idx = np.flatnonzero(peel)
    sub = idx[::max(1, len(idx) // 15)]
    for k in sub:
        p = parts[k]
        ax.plot(100 * p[:, 0], 100 * p[:, 1], '.', color='tab:blue', ms=2, alpha=0.5)
    ax.plot(100 * true[:, 0], 100 * true[:, 1], '.', color='tab:red', ms=4, label='sim hinge')
    ax.plot([], [], '.', color='tab:blue', label='particles')
    ax.set_aspect('equal')
    ax.set_xlabel('x (cm)')
    ax.set_ylabel('y (cm)')
    ax.set_title('hinge: truth vs particles')
    ax.legend(fontsize=7)

    ax = axes[1]
    for col, name, color in ((2, 'theta', 'tab:orange'), (3, 'phi', 'tab:blue')):
        m = _unwrap_deg(mean[:, col])
        sd = np.degrees(std[:, col])
        ax.plot(steps, m, '-', color=color, label=f'{name} mean')
        ax.fill_between(steps, m - 2 * sd, m + 2 * sd, color=color, alpha=0.2)
        ax.plot(steps, _unwrap_deg(true[:, col]), ':', color=color, lw=2,
                label=f'{name} sim')
    ax.set_xlabel('step')
    ax.set_ylabel('deg')
    ax.set_title('theta and phi (mean +- 2 std)')
    ax.legend(fontsize=7)

    ax = axes[2]
    m = 100 * mean[:, 4]
    sd = 100 * std[:, 4]
    ax.plot(steps, m, '-', color='tab:orange', label='r mean')
    ax.fill_between(steps, m - 2 * sd, m + 2 * sd, color='tab:orange', alpha=0.2)
    ax.plot(steps, 100 * true[:, 4], ':', color='k', lw=2, label='r sim')
    ax.set_xlabel('step')
    ax.set_ylabel('cm')
    ax.set_title('r (mean +- 2 std)')
    ax.legend(fontsize=7)

    ax = axes[3]
    # phi - theta shown in (-90, 270] deg so that a fold past 180 deg stays visible.
    rel = np.degrees(wrap_angle(true[:, 3] - true[:, 2] - 0.5 * math.pi)) + 90.0
    est_rel = np.degrees(wrap_angle(mean[:, 3] - mean[:, 2] - 0.5 * math.pi)) + 90.0
    ax.axhspan(175, 200, color='tab:red', alpha=0.2)
    ax.axhspan(-10, 5, color='tab:red', alpha=0.2, label='forbidden zone')
    ax.plot(steps, rel, '-', color='k', label='sim')
    ax.plot(steps, est_rel, '--', color='tab:green', label='estimate')
    ax.axhline(90, color='grey', lw=0.5)
    ax.set_ylim(-10, 200)
    ax.set_xlabel('step')
    ax.set_ylabel('phi - theta (deg)')
    ax.set_title('peeling angle')
    ax.legend(fontsize=7)

    status = 'success' if result.success else f'failed: {result.reason}'
    fig.suptitle(f'{title}  E = {result.cost:.1f}, {status}', fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def plot_episodes(out_dir: str, shapes: Sequence[str], indices: Sequence[int], seed: int,
                  config: EpisodeConfig, file_scenarios: Optional[Dict] = None) -> List[str]:
    """Re-run the chosen PF-heuristic episodes with a trace and write one PNG each."""
    from dataclasses import replace

    from velcro_eval.evaluate import make_scenario

    os.makedirs(out_dir, exist_ok=True)
    traced = replace(config, record_trace=True)
    written = []
    for shape in shapes:
        for index in indices:
            scenario = make_scenario(shape, seed, index, file_scenarios)
            result = run_episode(scenario, 'pf_heuristic', make_rngs(seed, shape, index),
                                 traced, shape=shape, index=index)
            path = os.path.join(out_dir, f'{shape}_{index}.png')
            title = f'{shape} #{index} ({scenario.description or scenario.name})'
            written.append(plot_trace(result, scenario, path, title))
    return written
