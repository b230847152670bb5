"""Compiled rows of the lumped circulation: linear stamps, storage rates and valve diodes.

Every block writes its equations in one form (:mod:`.blocks`): linear entries F (value times
an unknown), storage entries E (value times the rate of an unknown), constants, and diodes (a
flow f(p_a - p_b) leaving node a's balance row and entering node b's). A row is either
algebraic (held at the new time) or differential (has a storage entry): its non-storage terms
are then weighted theta at the new and 1 - theta at the old level, the rule of the 1D rows and
Windkessels, so that every volume leaving one store enters another to round-off.

``cz`` is a :class:`~.circuit.CircuitArrays` record (built by :class:`~.circuit.Circuit`),
read by field name; ``scheme`` the time scheme's coefficients, indexed by ``A0``, ``A1``,
``A2``, ``THETA`` (the 1D step's arrays add ``kernels.OLD_WEIGHT``).
"""
from __future__ import annotations

import numpy as np

from hemo_ros.numerics.jit import njit

# slots of a time scheme's coefficient array: rate = (a0 x + a1 x_old + a2 x_older) / dt, and
# the weight theta of the new level
A0, A1, A2, THETA = 0, 1, 2, 3


@njit(cache=True, error_model='numpy')
def diode(dp, g_open, g_closed, width):
    """Valve flow [m^3/s] and d flow / d dp of a smoothed diode at pressure drop ``dp`` [Pa].

    f = g_c dp + (g_o - g_c) w softplus(dp / w): g_o dp + O(w) open, g_c dp closed; monotone
    and convex, so Newton converges across the switch.
    """
    z = dp / width
    soft = max(z, 0.0) + np.log1p(np.exp(-abs(z)))
    sig = 1.0 / (1.0 + np.exp(-z)) if z >= 0.0 else np.exp(z) / (1.0 + np.exp(z))
    return g_closed * dp + (g_open - g_closed) * width * soft, g_closed + (g_open - g_closed) * sig


@njit(cache=True, error_model='numpy')
def circuit_residual(x, x_old, x_older, dt, scheme, cz, r):
    """Write the circulation's rows of the residual ``r`` (its own rows only)."""
    own, fr, fc, fv, fd = cz.own, cz.f_row, cz.f_col, cz.f_val, cz.f_diff
    er, ec, ev, cr, cv = cz.e_row, cz.e_col, cz.e_val, cz.c_row, cz.c_val
    da, db, dra, drb, dda, ddb = cz.d_a, cz.d_b, cz.d_row_a, cz.d_row_b, cz.d_diff_a, cz.d_diff_b
    go, gc, width = cz.g_open, cz.g_closed, cz.width
    a0, a1, a2, th = scheme[A0], scheme[A1], scheme[A2], scheme[THETA]
    for i in range(own.size):
        r[own[i]] = 0.0
    for k in range(fr.size):
        w = th if fd[k] else 1.0
        r[fr[k]] += fv[k] * (w * x[fc[k]] + (1.0 - w) * x_old[fc[k]])
    for k in range(er.size):
        j = ec[k]
        r[er[k]] += ev[k] * (a0 * x[j] + a1 * x_old[j] + a2 * x_older[j]) / dt
    for k in range(cr.size):
        r[cr[k]] += cv[k]
    for k in range(da.size):
        f = diode(x[da[k]] - x[db[k]], go[k], gc[k], width[k])[0]
        f_old = diode(x_old[da[k]] - x_old[db[k]], go[k], gc[k], width[k])[0]
        wa = th if dda[k] else 1.0
        wb = th if ddb[k] else 1.0
        r[dra[k]] += wa * f + (1.0 - wa) * f_old
        r[drb[k]] -= wb * f + (1.0 - wb) * f_old


@njit(cache=True, error_model='numpy')
def circuit_values(x, dt, scheme, cz, out):
    """Tangent entries of the circulation's rows, in the order of ``Circuit.rows/cols``."""
    fr, fv, fd, er, ev = cz.f_row, cz.f_val, cz.f_diff, cz.e_row, cz.e_val
    da, db, dda, ddb = cz.d_a, cz.d_b, cz.d_diff_a, cz.d_diff_b
    go, gc, width = cz.g_open, cz.g_closed, cz.width
    a0, th = scheme[A0], scheme[THETA]
    m = 0
    for k in range(fr.size):
        out[m + k] = fv[k] * (th if fd[k] else 1.0)
    m += fr.size
    for k in range(er.size):
        out[m + k] = ev[k] * a0 / dt
    m += er.size
    for k in range(da.size):
        g = diode(x[da[k]] - x[db[k]], go[k], gc[k], width[k])[1]
        wa = th if dda[k] else 1.0
        wb = th if ddb[k] else 1.0
        out[m] = wa * g
        out[m + 1] = -wa * g
        out[m + 2] = -wb * g
        out[m + 3] = wb * g
        m += 4


@njit(cache=True, error_model='numpy')
def valves_switched(x, cz, record):
    """True if a valve opened or closed since the factorised tangent (it must be rebuilt).

    Switched: its slope d flow / d dp at ``x`` differs from the one the tangent holds by over
    a twentieth of its open conductance (smaller changes only slow the modified Newton steps).

    With ``record`` the slopes at ``x`` become the held ones (call it when refactorising).
    """
    da, db, go, gc, width, slope = cz.d_a, cz.d_b, cz.g_open, cz.g_closed, cz.width, cz.slope
    switched = False
    for k in range(da.size):
        g = diode(x[da[k]] - x[db[k]], go[k], gc[k], width[k])[1]
        if abs(g - slope[k]) > 0.05 * go[k]:
            switched = True
        if record:
            slope[k] = g
    return switched
