# Copyright 2026 Velcro peeling maintainers. Licensed under the Apache License 2.0.
"""
Straightforward per-particle Python loop of one filter step (benchmark reference).

``reference_step_loop`` does exactly the math of ``ParticleFilter.predict``
followed by ``ParticleFilter.update_beta`` (F1) -- the transition of eq. (3)
or the rotation, the process noise (with theta's jumps), the eq. (5) log-likelihood, log-sum-exp
normalization and systematic resampling of the phi column -- one particle at
a time with the ``math`` module. It consumes the generator in the same order
as the vectorized filter, so with equal seeds both give the same particles
(up to rounding); ``./velcro bench`` uses it to measure the speed-up.
"""

import math

import numpy as np

from velcro_estimator.strap_model import Action, PEELING, PHI, STATE_DIM, wrap_angle


def _peel_one(hx, hy, theta, phi, r, alpha, d, max_dr):
    vx = r * math.cos(phi) + d * math.cos(alpha)
    vy = r * math.sin(phi) + d * math.sin(alpha)
    ct = math.cos(theta)
    st = math.sin(theta)
    num = vx * vx + vy * vy - r * r
    den = 2.0 * (vx * ct + vy * st + r)
    scale = 2.0 * (r + abs(d)) + 1e-300
    dr = num / den if den > 1e-12 * scale else 0.0
    if dr < 0.0:
        dr = 0.0
    if dr > max_dr:
        dr = max_dr
    return (hx + dr * ct, hy + dr * st, theta,
            math.atan2(vy - dr * st, vx - dr * ct), r + dr, dr)


def reference_step_loop(particles, action: Action, beta: float, config, rng):
    """One predict + F1 step, particle by particle; returns the new (N, 5) array."""
    X = [list(map(float, row)) for row in np.asarray(particles, dtype=float)]
    n = len(X)
    out = []
    if action.s == PEELING:
        noise = rng.standard_normal((4, n))
        rate = config.process_theta_jump_rate
        if rate > 0.0:
            draw = rng.random(n)
            jumps = rng.standard_normal(n)
        max_dr = config.max_peel_per_d * action.d
        for i in range(n):
            hx, hy, th, ph, r = X[i]
            hx, hy, th, ph, r, dr = _peel_one(hx, hy, th, ph, r, action.alpha, action.d, max_dr)
            step = math.sqrt(dr)
            ph = wrap_angle(ph + config.process_phi_per_sqrt_m * step * noise[3, i])
            ds = max(dr + config.process_r_per_sqrt_m * step * noise[0, i], 0.0)
            dn = config.process_h_per_sqrt_m * step * noise[1, i]
            ct = math.cos(th)
            st = math.sin(th)
            hx += (ds - dr) * ct - dn * st
            hy += (ds - dr) * st + dn * ct
            r += ds - dr
            turn = config.process_theta_per_sqrt_m * step * noise[2, i]
            if rate > 0.0 and draw[i] < -math.expm1(-rate * dr):
                turn += config.process_theta_jump * jumps[i]
            th = wrap_angle(th + turn)
            out.append([hx, hy, th, ph, r])
    else:
        noise = rng.standard_normal(n)
        std = config.process_phi_per_rad * abs(action.dphi)
        for i in range(n):
            hx, hy, th, ph, r = X[i]
            out.append([hx, hy, th, wrap_angle(ph + action.dphi + std * noise[i]), r])
    log_w = []
    for i in range(n):
        e = wrap_angle(beta - math.pi - out[i][PHI]) / config.sigma_beta
        log_w.append(-0.5 * e * e)
    m = max(log_w)
    w = [math.exp(lw - m) for lw in log_w]
    s = sum(w)
    w = [wi / s for wi in w]
    u0 = rng.random()
    phis = [row[PHI] for row in out]
    j = 0
    cum = w[0]
    for i in range(n):
        pos = (u0 + i) / n
        while cum <= pos and j < n - 1:
            j += 1
            cum += w[j]
        out[i][PHI] = phis[j]
    return np.array(out, dtype=float).reshape(n, STATE_DIM)
