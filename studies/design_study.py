"""Design study: tune the seed coach's suspension against the 2-5 m/s axle-force peaks, then compare.

The main study of axleopt (``make study``). It tunes k_z1, k_y1, k_z2, k_y2, c_z1, c_y1, c_z2, c_y2
of the seed coach with Ipopt (track 'seed', both load cases, default constraints of
``axleopt.tune.TuningProblem``: full-load static deflection within ±10 %, floor accelerations and
off-band axle forces over 2-44.4 m/s no worse than the seed coach with the reference dampers),
verifies the result on a fine grid, and compares the tuned coach with the undamped seed coach and
the seed coach with the reference dampers (forces for both track readings and load cases, modes,
ride, static deflection). Then it computes the trade-off front of the band force against ride
comfort (N_MV, :func:`axleopt.tune.pareto.pareto_front`) with the reference and the tuned coach on
its axes, and a robust tuning over three load cases and the eight tolerance corners
(:mod:`axleopt.tune.robust`) with the tolerance spread of the nominal and the robust design; both
go on the comparison page. The run and its output folder are those of ``axleopt tune``
(:func:`axleopt.tune.tune`, :func:`axleopt.tune.write_outputs`): everything goes under
``out/design_study/`` (``--out``); headless.

``--quick`` is a smoke mode for the test-suite (one start, empty load, coarse grids, a three-point
front, the dampers' tolerance only).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import numpy as np  # noqa: E402

from axleopt.errors import InputError  # noqa: E402
from axleopt.params import CoachParams  # noqa: E402
from axleopt.tune import SolverOptions, TuningProblem, tune, write_outputs  # noqa: E402
from axleopt.tune.outputs import check_out  # noqa: E402
from axleopt.tune.pareto import front_section, pareto_front  # noqa: E402
from axleopt.tune.robust import DEFAULT_TOLERANCES, ScenarioSet, tolerance_spread  # noqa: E402


def say(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)


def study_front_and_robust(coach, problem, options, res, n_points, scenarios):
    """The front (reference and tuned coach on its axes) and the robust tuning with the
    tolerance spread: the extra coaches and sections of the comparison page."""
    reference = coach.with_reference_dampers()
    say(f"design study: trade-off front, {n_points} points")
    front = pareto_front(coach, problem, options, n_points, progress=say,
                         others={"reference dampers": reference, "tuned": res.tuned})  # fmt: skip
    sections = [front_section(front)]
    fo, qo = front.force_optimum, front.quantity_optimum
    print(f"front: {len(front.front)}/{len(front.points)} verified points, force {fo.force:.4f} "
          f"at N_MV {fo.quantity:.4f} to {qo.force:.4f} at {qo.quantity:.4f}; "
          f"{front.timings['total_s']:.0f} s")  # fmt: skip
    n = len(scenarios.loads) * (1 + len(scenarios.corners()))
    say(f"design study: robust tuning over {n} scenarios")
    rob = tune(coach, problem, options, progress=say, scenarios=scenarios)
    if not rob.success:
        say(f"design study: robust tuning FAILED: {rob.message}")
        return [], sections
    spread = tolerance_spread({res.tuned.name: res.tuned, rob.tuned.name: rob.tuned}, problem,
                              scenarios, coach)  # fmt: skip
    for d, nom, lo, hi, _, ex, ok in spread.summary():
        print(
            f"tolerance spread of {d}: nominal {nom:.4f}, scenarios {lo:.4f}-{hi:.4f}, "
            f"constraints {'met' if ok else f'exceeded by {ex * 100:.1f} %'} in the scenarios"
        )
    print(f"robust tuning: {rob.timings['total_s']:.0f} s")
    return [rob.tuned], sections + [spread.section()]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=Path("out/design_study"))
    ap.add_argument("--quick", action="store_true", help="smoke mode: small problem, coarse grids")
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    coach = CoachParams.seed()
    problem, options, speeds = TuningProblem(), SolverOptions(), None
    n_points, scenarios = 15, ScenarioSet()
    if args.quick:
        problem = TuningProblem(loads=("empty",), band_step=0.25, ride_step=4.0, verify_factor=80)
        options = SolverOptions(starts=1, max_refinements=3)
        speeds = np.unique(
            np.r_[np.arange(0.5, 44.4 + 1e-9, 0.25), np.arange(2.0, 5.0 + 1e-9, 0.005)]
        )
        n_points = 3
        dampers = tuple(g for g in DEFAULT_TOLERANCES if g.name == "dampers")
        scenarios = ScenarioSet(loads=("empty",), tolerances=dampers)
    try:
        check_out(args.out)
    except InputError as exc:
        say(f"design study: error: {exc}")
        return 2
    say(f"design study: tuning {', '.join(problem.variables)} of the seed coach "
        f"({options.starts} start(s), band {problem.band[0]:g}-{problem.band[1]:g} m/s)")  # fmt: skip
    res = tune(coach, problem, options, progress=say)
    extra, sections = [], []
    if res.success:
        extra, sections = study_front_and_robust(coach, problem, options, res, n_points, scenarios)
    summary = write_outputs(res, args.out, speeds=speeds, analysis=not args.quick, started=t0,
                            progress=say, extra_coaches=extra, sections=sections)  # fmt: skip
    if not res.success:
        say(f"design study: tuning FAILED: {summary['message']}")
        return 1
    print("\n".join(res.lines()))
    print(f"wrote {args.out}/tuned.toml, summary.json, compare/index.html")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
