"""Cost of the non-Newtonian blood laws relative to the Newtonian one.

Measured (best of several repeats, per call):

1. ``viscosity_and_derivative`` on n shear rates: n = 241 (a 1D vessel of 120
   quadratic elements) and n = 16200 (an axisymmetric mesh of 200 x 10 biquadratic elements
   with 3 x 3 Gauss points), as a ratio to ``NewtonianBlood``;
2. the 1D friction source with its tangents (``rheology_pipe.friction``, gamma = 9) on 241
   nodes, as a ratio to the Newtonian call and as absolute microseconds;
3. one steady pipe-flow solution (``pipe_flow``, 31 radii) per law.

Run: ``.venv/bin/python bench/bench_blood.py``. The issue's budget is a non-Newtonian step at
most ~1.5x a Newtonian one; item 2 is the extra work per Newton iteration of the 1D step.
"""
import timeit

import numpy as np

from hemo_ros.laws.blood import BLOOD_MODELS
from hemo_ros.laws.rheology_pipe import friction, pipe_flow


def best_time(fun, number, repeat=7):
    return min(timeit.repeat(fun, number=number, repeat=repeat)) / number


def bench_viscosity(n, number):
    rng = np.random.default_rng(0)
    gd = 10.0 ** rng.uniform(-3, 3, n)
    out = {}
    for name, cls in BLOOD_MODELS.items():
        model = cls()
        out[name] = best_time(lambda: model.viscosity_and_derivative(gd), number)
    return out


def bench_friction(n, number):
    rng = np.random.default_rng(1)
    q = rng.uniform(-2e-6, 8e-6, n)
    A = np.pi * rng.uniform(2.8e-3, 3.2e-3, n) ** 2
    out = {}
    for name, cls in BLOOD_MODELS.items():
        model = cls()
        out[name] = best_time(lambda: friction(q, A, 9.0, model), number)
    return out


def bench_pipe(number):
    r = np.linspace(0.0, 3e-3, 31)
    return {name: best_time(lambda: pipe_flow(cls(), 200.0, 3e-3, r), number, repeat=3)
            for name, cls in BLOOD_MODELS.items()}


def report(title, times, unit_scale=1e6, unit='us'):
    base = times['newtonian']
    print(title)
    for name, t in times.items():
        print(f'  {name:15s} {t * unit_scale:9.2f} {unit}   ratio {t / base:5.2f}')


def main():
    report('viscosity_and_derivative, n = 241', bench_viscosity(241, 2000))
    report('viscosity_and_derivative, n = 16200', bench_viscosity(16200, 100))
    report('1D friction source + tangents, 241 nodes', bench_friction(241, 2000))
    report('steady pipe flow (31 radii + flow rate)', bench_pipe(5), 1e3, 'ms')


if __name__ == '__main__':
    main()
