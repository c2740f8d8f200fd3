"""Linear stability map of the planar beat (local drag), thesis fig. 5.5(a): Floquet multipliers.

    python studies/stability/linear_map.py                        # k = 4π, S 5..18 × A 5..20
    python studies/stability/linear_map.py --S 15 --A 20 --steps 100 200 400   # step convergence
    python studies/stability/linear_map.py --figure-only

For every (S, A) it calls :func:`flagellum.stability.stability_point` (RFT, the default
filament) and merges the JSON dictionary into ``docs/reports/stability/linear_map.json`` (keyed
``rft/kKπ/S/A/steps``) after each point, so an interrupted map keeps what it has; the figure
``docs/reports/stability/linear_map.png`` marks each point stable or unstable with ``|μ|`` and,
where ``docs/reports/thesis_labels/stability_map.json`` has it, the nonlinear RPY run's growth rate
per beat (``studies/stability_map.py``). Stand-in for ``flagellum sweep`` (issue 9),
which is not on this branch.
"""

from __future__ import annotations

import argparse
import json
import math

from studies._common import STABILITY, THESIS_LABELS

RESULTS = STABILITY / "linear_map.json"
FIGURE = STABILITY / "linear_map.png"
NONLINEAR = THESIS_LABELS / "stability_map.json"


def key(s: float, a: float, k_over_pi: float, steps: int) -> str:
    return f"rft/k{k_over_pi:g}pi/S{s:g}/A{a:g}/steps{steps}"


def load() -> dict:
    return json.loads(RESULTS.read_text()) if RESULTS.exists() else {}


def compute(svals, avals, k_over_pi, steps_list, beats) -> None:
    from flagellum import SimulationConfig
    from flagellum.stability import stability_point

    for s in svals:
        for a in avals:
            for steps in steps_list:
                cfg = SimulationConfig(fluid={"model": "rft"},
                                       driving={"S": [0, 0, s], "A": [0, 0, a],
                                                "k": [0, 0, k_over_pi * math.pi]})
                out = stability_point(cfg, beats=beats, steps=steps)
                results = load()
                results[key(s, a, k_over_pi, steps)] = out
                RESULTS.write_text(json.dumps(results, indent=1) + "\n")
                print(f"S={s:g} A={a:g} steps={steps}: |mu|={out['leading_multiplier']:.6f} "
                      f"growth={out['growth']:.4g} ({out['seconds']:.1f} s)", flush=True)


def figure(k_over_pi: float, steps: int) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    results = load()
    nonlinear = json.loads(NONLINEAR.read_text()) if NONLINEAR.exists() else {}
    fig, ax = plt.subplots(figsize=(9, 6), constrained_layout=True)
    prefix = f"rft/k{k_over_pi:g}pi/"
    for name, r in results.items():
        if not name.startswith(prefix) or not name.endswith(f"/steps{steps}"):
            continue
        colour = "gold" if r["stable"] else "red"
        ax.scatter(r["S"], r["A"], s=400, c=colour, edgecolors="k")
        ax.annotate(f"|μ|={r['leading_multiplier']:.3g}", (r["S"], r["A"]),
                    textcoords="offset points", xytext=(0, 14), ha="center", fontsize=7)
        nl = nonlinear.get(f"swan-brady/k{k_over_pi:g}pi/S{r['S']:g}/A{r['A']:g}")
        if nl is not None:
            rate = nl["growth_per_beat"]
            text = f"RPY 3D: {nl['label']}" + (f"\n{rate:+.2f}/beat" if rate is not None else "")
            ax.annotate(text, (r["S"], r["A"]), textcoords="offset points", xytext=(0, -26),
                        ha="center", fontsize=6, color="0.3")
    ax.set(xlabel="S", ylabel="A", title=f"planar beat, local drag, k = {k_over_pi:g}π: linearly "
           "stable (yellow) / unstable (red)\nabove: leading Floquet |μ|; below: nonlinear RPY "
           "run (studies/stability_map.py)")
    ax.margins(0.15)
    fig.savefig(FIGURE, dpi=120)
    plt.close(fig)
    print(f"wrote {FIGURE}")


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("--S", type=float, nargs="+", default=[5, 7, 9, 12, 15, 18])
    p.add_argument("--A", type=float, nargs="+", default=[5, 10, 15, 20])
    p.add_argument("--k-over-pi", type=float, default=4.0)
    p.add_argument("--steps", type=int, nargs="+", default=[200])
    p.add_argument("--beats", type=int, default=5)
    p.add_argument("--figure-only", action="store_true")
    args = p.parse_args()
    if not args.figure_only:
        compute(args.S, args.A, args.k_over_pi, args.steps, args.beats)
    figure(args.k_over_pi, args.steps[-1] if len(args.steps) == 1 else 200)


if __name__ == "__main__":
    main()
