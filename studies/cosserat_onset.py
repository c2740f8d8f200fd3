"""Onset of spontaneous beating of the sliding-controlled Cosserat rod (docs/reports/cosserat.md).

Planar, RFT, shear stiffness 1e6 K_B/L², a_t = 0.1 L, ᾱ = 0.01, β = 0: the activity is
the differential gain γ̄. For free and clamped bases and N segments: the leading
eigenvalue on a grid of γ̄ (the leading complex one, else the leading real one), the
discrete critical γ̄ and ω̄ (bisection where a growing complex pair first appears) and
the continuum (Camalet–Jülicher) critical values from the discrete guess. Writes JSON.

    python -m studies.cosserat_onset OUT.json [N ...] [clamped] [free]
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

from flagellum.cosserat import CosseratStepper, SlidingControl
from flagellum.cosserat.onset import (
    continuum_onset,
    discrete_onset,
    leading_oscillation,
    linear_rates,
    rft_normal_drag,
)
from flagellum.hydro import make_hydrodynamics
from flagellum.rod.cosserat import ShearStiffness
from flagellum.rod.kirchhoff import RodParameters

RADIUS, AXONEME, ALPHA_BAR, SHEAR = 0.01, 0.1, 0.01, 1e6


def rate_function(segments: int, base: str):
    dl = 1.0 / segments
    zeta = rft_normal_drag(RADIUS, 1.0, 1.0)
    rod = RodParameters.reference(segments, RADIUS, dl, 1.0, 1.0)

    def rate_at(gamma_bar: float) -> complex:
        control = SlidingControl(ALPHA_BAR * zeta, 0.0, gamma_bar * zeta / AXONEME**2,
                                 axoneme_diameter=AXONEME)

        def make():
            hyd = make_hydrodynamics("rft", radius=RADIUS, viscosity=1.0, spacing=dl,
                                     length=1.0, wall=False)
            st = CosseratStepper(rod, ShearStiffness.of(SHEAR), hyd, control=control,
                                 tolerance=1e-12, max_iterations=200)
            if base == "clamped":
                st.residual.clamp = (1e4, 1e3, np.zeros(3), np.eye(3))
            return st

        rates = linear_rates(make, 1e-3) * zeta  # in units K_B/(ζ⊥L⁴)
        lead = leading_oscillation(rates)
        if lead is None:  # all modes real: report the leading one (rigid-body zeros left out)
            moving = rates[np.abs(rates) > 1e-3]
            return complex(moving.real.max(), 0.0)
        return lead

    return rate_at


def main(out: str, sizes: list[int], bases: tuple[str, ...] = ("clamped", "free")) -> None:
    rows = []
    for base in bases:
        for n in sizes:
            t0 = time.time()
            rate_at = rate_function(n, base)
            grid = [float(g) for g in np.round(np.geomspace(0.01, 0.4, 12), 5)]
            scan = {g: rate_at(g) for g in grid}
            # the first activity where a growing complex pair appears after a stable one
            signs = [(a, b) for a, b in zip(grid[:-1], grid[1:], strict=True)
                     if scan[a].real < 0 < scan[b].real and scan[b].imag != 0.0]
            row = {"base": base, "segments": n, "alpha_bar": ALPHA_BAR, "beta_bar": 0.0,
                   "scan": {str(g): [r.real, r.imag] for g, r in scan.items()}}
            if signs:
                g_c, w_c = discrete_onset(rate_at, *signs[0])
                row.update(gamma_bar_c=g_c, omega_bar_c=w_c)
                try:
                    cg, cw = continuum_onset(base, ALPHA_BAR, 0.0, 0.0, "gamma", (g_c, w_c))
                    row.update(continuum_gamma_bar_c=cg, continuum_omega_bar_c=cw)
                except RuntimeError as exc:
                    row["continuum_error"] = str(exc)
            row["seconds"] = time.time() - t0
            print(json.dumps(row), flush=True)
            rows.append(row)
    with open(out, "w") as fh:
        json.dump({"machine": "2-core shared dev box", "date": time.strftime("%Y-%m-%d"),
                   "rows": rows}, fh, indent=1)


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out", help="JSON file to write")
    parser.add_argument("words", nargs="*", metavar="N|clamped|free",
                        help="segment counts (default 20) and bases (default both)")
    args = parser.parse_args()
    bad = [w for w in args.words if not w.isdigit() and w not in ("clamped", "free")]
    if bad:
        parser.error(f"not a segment count or a base (clamped, free): {', '.join(bad)}")
    chosen = tuple(w for w in args.words if w in ("clamped", "free")) or ("clamped", "free")
    main(args.out, [int(a) for a in args.words if a.isdigit()] or [20], chosen)


def continuation(gamma_bar: float, segments: int = 20, periods: float = 6.0,
                 steps_per_period: int = 40, amplitude: float = 1e-3) -> dict:
    """Nonlinear run of the clamped rod from a small bend: tip-deflection envelope growth.

    Returns the growth rate of the tip's deflection envelope (units K_B/(ζ⊥ L⁴); fitted
    to the log of the per-period maxima) and the mean zero-crossing frequency ω̄.
    """
    dl = 1.0 / segments
    zeta = rft_normal_drag(RADIUS, 1.0, 1.0)
    rod = RodParameters.reference(segments, RADIUS, dl, 1.0, 1.0)
    control = SlidingControl(ALPHA_BAR * zeta, 0.0, gamma_bar * zeta / AXONEME**2,
                             axoneme_diameter=AXONEME)
    hyd = make_hydrodynamics("rft", radius=RADIUS, viscosity=1.0, spacing=dl, length=1.0,
                             wall=False)
    st = CosseratStepper(rod, ShearStiffness.of(SHEAR), hyd, control=control,
                         tolerance=1e-11, max_iterations=200)
    from flagellum.cosserat import CosseratState

    s = (np.arange(segments) + 0.5) * dl
    angle = amplitude * s
    q = np.zeros((segments, 4))
    q[:, 0], q[:, 3] = np.cos(angle / 2), np.sin(angle / 2)
    state = CosseratState.at_rest(np.zeros(3), q, dl, control)
    st.residual.clamp_base(state, 1e4, 1e3)
    period = 2 * np.pi * zeta / 197.0
    h = period / steps_per_period
    tips, times = [], []
    for i in range(1, int(periods * steps_per_period) + 1):
        state, _ = st.advance(state, i * h)
        tips.append(state.positions[-1, 1])
        times.append(state.time)
    tips, times = np.array(tips), np.array(times)
    peaks = [np.abs(tips[k:k + steps_per_period]).max()
             for k in range(steps_per_period, tips.size, steps_per_period)]
    rate = np.polyfit(period * np.arange(len(peaks)), np.log(peaks), 1)[0] * zeta
    crossings = np.nonzero(np.diff(np.sign(tips[steps_per_period:])))[0]
    omega = (np.pi * (crossings.size - 1) / (times[steps_per_period + crossings[-1]]
                                             - times[steps_per_period + crossings[0]]) * zeta
             if crossings.size > 2 else float("nan"))
    return {"gamma_bar": gamma_bar, "envelope_rate_bar": float(rate), "omega_bar": float(omega),
            "final_tip_deflection": float(np.abs(tips[-steps_per_period:]).max())}
