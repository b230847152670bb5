"""1D model with each assumed velocity profile against the axisymmetric model, on one case.

The 1D model needs an a priori profile to close its momentum flux and friction (SCIENCE.md
section 1): flat (plug with a Stokes boundary layer), parabolic (Poiseuille, gamma = 2) or
the flatter polynomial gamma = 9 fitted to in-vivo data (Alastruey et al. 2011). The
axisymmetric model computes the profile. :func:`compare_profiles_with_axisym` runs all four
models on the same single-vessel case and reports, at one probe, the differences of each 1D
variant from the axisymmetric solution: peak and RMS pressure, flow and wall shear stress
(the 1D wall shear stress follows from the assumed profile, tau_w = rho K_R q / (2 pi R A),
the friction force per unit length divided by the perimeter). :func:`plot_profile_comparison`
draws the waveforms and the differences.
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path
from typing import Optional, Sequence

import numpy as np

from hemo_ros.axisym.case import run_case_axisymmetric
from hemo_ros.case import Case, Profile, Vessel
from hemo_ros.laws.profiles import profile_coefficients
from hemo_ros.units import MMHG
from hemo_ros.validation import WaveformError, periodic_resample, rms_errors

#: The thesis' three assumed profiles (label, case-file profile).
PROFILES_1D: tuple[tuple[str, Profile], ...] = (
    ('flat', Profile('flat', 9.0)),
    ('parabolic', Profile('parabolic', 2.0)),
    ('gamma9', Profile('polynomial', 9.0)),
)


@dataclass(frozen=True)
class ModelDifference:
    """Differences of one 1D variant from the axisymmetric model at the probe, over a beat.

    ``peak_*``: max of the 1D signal minus max of the axisymmetric one [Pa, m^3/s, Pa];
    ``rms_p`` = RMS(p_1D - p_ax) / mean(p_ax), ``rms_q`` = RMS(q_1D - q_ax) / max|q_ax|,
    ``rms_wss`` = RMS(wss_1D - wss_ax) / max|wss_ax| [-]. ``reference``: errors of the 1D
    variant against the published reference, when one was given.
    """

    label: str
    peak_p: float
    peak_q: float
    peak_wss: float
    rms_p: float
    rms_q: float
    rms_wss: float
    reference: Optional[WaveformError] = None


@dataclass
class ProfileComparison:
    """Waveforms of every model at the probe on the 1D time grid, and their differences.

    ``signals[label]`` holds 'p' [Pa], 'q' [m^3/s], 'wss' [Pa], shape (nt,), for
    'axisymmetric' and each 1D label; ``t`` [s] is the time in the beat.
    """

    probe: str
    t: np.ndarray
    period: float
    signals: dict[str, dict[str, np.ndarray]]
    differences: tuple[ModelDifference, ...]
    axisym_reference: Optional[WaveformError] = None

    def table(self) -> str:
        """Plain-text table of the differences (pressure in mmHg and %, flow in ml/s and %)."""
        lines = [f'1D profile vs axisymmetric at probe {self.probe}:',
                 f'{"profile":>10} {"dpeak p":>9} {"RMS p":>7} {"dpeak q":>9} {"RMS q":>7} '
                 f'{"dpeak wss":>10} {"RMS wss":>8}',
                 f'{"":>10} {"[mmHg]":>9} {"[%]":>7} {"[ml/s]":>9} {"[%]":>7} {"[Pa]":>10} '
                 f'{"[%]":>8}']
        for d in self.differences:
            lines.append(f'{d.label:>10} {d.peak_p / MMHG:>9.3f} {100 * d.rms_p:>7.3f} '
                         f'{d.peak_q * 1e6:>9.3f} {100 * d.rms_q:>7.3f} {d.peak_wss:>10.3f} '
                         f'{100 * d.rms_wss:>8.2f}')
        if self.axisym_reference is not None:
            lines.append('against the reference (best shift within +-0.1 s):')
            rows = [('axisymmetric', self.axisym_reference)]
            rows += [(d.label, d.reference) for d in self.differences]
            for label, e in rows:
                lines.append(f'{label:>12}: pressure {100 * e.pressure:.3f} %, flow '
                             f'{100 * e.flow:.3f} %, shift {1e3 * e.shift:.0f} ms')
        return '\n'.join(lines)


def _single_vessel(case: Case, vessel_name: Optional[str]) -> Vessel:
    if vessel_name is None and len(case.vessels) == 1:
        return case.vessels[0]
    for v in case.vessels:
        if v.name == vessel_name:
            return v
    raise ValueError(f"vessel_name '{vessel_name}' not found in case '{case.name}' "
                     f'(vessels: {[v.name for v in case.vessels]})')


def run_1d_profile(case: Case, vessel: Vessel, profile: Profile, probe: str, tol: float,
                   max_cycles: int) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """Last periodic beat of the 1D model with ``profile`` on ``vessel``: t and p, q, wss."""
    from hemo_ros.patient.model import build_model
    from hemo_ros.patient.runner import run_periodic
    vessels = tuple(dataclasses.replace(v, profile=profile, model='1d') if v.name == vessel.name
                    else v
                    for v in case.vessels)
    sim = build_model(dataclasses.replace(case, vessels=vessels))
    res = run_periodic(sim, cycles=max_cycles, tol=tol)
    if probe not in res.probe_names:
        raise ValueError(f"probe '{probe}' is not in case '{case.name}' "
                         f'(probes: {list(res.probe_names)})')
    vals = res.last.values[:, res.probe_names.index(probe)]
    p, q, A = vals[:, 0], vals[:, 1], vals[:, 2]
    c = profile_coefficients(profile, case.blood.viscosity / case.blood.density, sim.period)
    K_R = c.k0 + c.k1 * np.sqrt(A)
    wss = case.blood.density * K_R * q / (2.0 * np.sqrt(np.pi * A) * A)
    return res.last.t, {'p': p, 'q': q, 'wss': wss}


def _difference(label: str, one_d: dict, ax: dict, reference) -> ModelDifference:
    def rms(a, b):
        return float(np.sqrt(np.mean((a - b) ** 2)))
    return ModelDifference(
        label, float(one_d['p'].max() - ax['p'].max()), float(one_d['q'].max() - ax['q'].max()),
        float(one_d['wss'].max() - ax['wss'].max()),
        rms(one_d['p'], ax['p']) / float(np.mean(ax['p'])),
        rms(one_d['q'], ax['q']) / float(np.max(np.abs(ax['q']))),
        rms(one_d['wss'], ax['wss']) / float(np.max(np.abs(ax['wss']))), reference)


def compare_profiles_with_axisym(case: Case, probe: str, vessel_name: Optional[str] = None,
                                 n_r: int = 8, n_z: Optional[int] = None,
                                 dt_axisym: Optional[float] = None, tol: float = 1e-4,
                                 max_cycles: int = 25,
                                 profiles: Sequence[tuple[str, Profile]] = PROFILES_1D,
                                 reference: Optional[tuple[np.ndarray, ...]] = None
                                 ) -> ProfileComparison:
    """Run the 1D model with each profile and the axisymmetric model; compare at ``probe``.

    Parameters
    ----------
    case : Case
        Single-vessel case (or name the vessel) with a probe called ``probe``.
    probe : str
        Probe name of the case.
    n_r, n_z, dt_axisym : optional
        Axisymmetric resolution (default n_z: the 1D element count; dt: the case's).
    tol, max_cycles : float, int
        Periodicity tolerance and beat limit of every run.
    profiles : sequence of (label, Profile)
        The 1D variants (default: flat, parabolic, gamma 9).
    reference : (t_ref [s], p_ref [Pa], q_ref [m^3/s]), optional
        Published waveforms at the probe; adds shift-aligned errors
        (:func:`hemo_ros.validation.rms_errors`) of every model.
    """
    vessel = _single_vessel(case, vessel_name)
    s = case.solver
    ax_case = dataclasses.replace(case, solver=dataclasses.replace(
        s, periodic_tol=tol, cycles=max_cycles, min_cycles=max(s.min_cycles, 2)))
    cyc = run_case_axisymmetric(ax_case, vessel.name, n_r=n_r, n_z=n_z, dt=dt_axisym)
    ax = cyc.at_probe(probe)
    signals, diffs, t = {}, [], None
    for label, prof in profiles:
        t1, sig = run_1d_profile(case, vessel, prof, probe, tol, max_cycles)
        if t is None:
            t = t1
            signals['axisymmetric'] = {k: periodic_resample(cyc.t, ax[k], cyc.period, t)
                                       for k in ('p', 'q', 'wss')}
        sig = {k: periodic_resample(t1, v, cyc.period, t) for k, v in sig.items()}
        signals[label] = sig
        err = None if reference is None else rms_errors(t, sig['p'], sig['q'], *reference,
                                                        period=cyc.period)
        diffs.append(_difference(label, sig, signals['axisymmetric'], err))
    ax_err = None if reference is None else rms_errors(cyc.t, ax['p'], ax['q'], *reference,
                                                       period=cyc.period)
    return ProfileComparison(probe, t, cyc.period, signals, tuple(diffs), ax_err)


def plot_profile_comparison(cmp: ProfileComparison, out: Path | str,
                            reference: Optional[tuple[np.ndarray, ...]] = None) -> Path:
    """PNG: p [mmHg], q [ml/s], wss [Pa] of every model (top) and 1D minus axisymmetric (bottom).

    ``reference`` (t [s], p [Pa], q [m^3/s]) is drawn in grey, shifted by the axisymmetric
    model's best alignment shift when known.
    """
    from hemo_ros.plotting import plt, save_figure
    fig, axes = plt.subplots(2, 3, figsize=(14, 7), sharex=True)
    scales = {'p': (1.0 / MMHG, 'pressure [mmHg]'), 'q': (1e6, 'flow [ml/s]'),
              'wss': (1.0, 'wall shear stress [Pa]')}
    ax_sig = cmp.signals['axisymmetric']
    for j, (key, (f, name)) in enumerate(scales.items()):
        top, bottom = axes[0, j], axes[1, j]
        for label, sig in cmp.signals.items():
            style = dict(color='k', lw=2.0) if label == 'axisymmetric' else dict(lw=1.2)
            top.plot(cmp.t, f * sig[key], label=label, **style)
            if label != 'axisymmetric':
                bottom.plot(cmp.t, f * (sig[key] - ax_sig[key]), label=f'{label} - axisym')
        if reference is not None and key in ('p', 'q'):
            shift = cmp.axisym_reference.shift if cmp.axisym_reference is not None else 0.0
            t_ref = np.mod(reference[0] + shift, cmp.period)
            order = np.argsort(t_ref)
            top.plot(t_ref[order], f * reference[1 if key == 'p' else 2][order], color='0.6',
                     ls='--', label='reference (aligned)')
        top.set_ylabel(name)
        bottom.set_ylabel(f'difference, {name}')
        bottom.axhline(0.0, color='0.7', lw=0.6)
        bottom.set_xlabel('time in beat [s]')
    axes[0, 0].legend(fontsize='small')
    axes[1, 0].legend(fontsize='small')
    fig.suptitle(f'1D assumed profiles vs axisymmetric model at probe {cmp.probe}')
    return save_figure(fig, out, dpi=120)
