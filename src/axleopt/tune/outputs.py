"""The tuning run of a coach (:func:`tune`), its record (:class:`TuningResult`) and its output
folder (:func:`write_outputs`, used by ``axleopt tune`` and ``studies/design_study.py`` alike).

An output folder holds ``summary.json`` (always), ``tuned.toml`` (only when the run converged
and its verified constraints hold) and ``compare/`` (tuned vs the undamped coach and vs the coach
with the reference dampers, :func:`axleopt.compare.compare`), built aside and renamed into place.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..io import atomic_write_text, check_output_folder, manifest_generator, output_folder
from ..params import CoachParams
from ..results import json_number
from .coach import build_problem, coach_start_points
from .multistart import PeakResult, solve_peak_problem
from .problem import SolverOptions, TuningProblem
from .robust import ScenarioSet, robust_problem
from .verify import CoachPeaks, ConstraintChecks, band_peaks, check_constraints

#: ``generator`` of the output folder's manifest.
GENERATOR = "axleopt tune"
#: What the objective is, in words (``summary.json``).
OBJECTIVE_DEFINITION = (
    "max over band speeds, load cases, wheelsets and {F_vL, F_vR, F_a} of the worst-case "
    "amplitude / F_st (dynamic ratio, no +0.5 offset)"
)


@dataclass(frozen=True)
class TuningResult:
    """The tuned coach and the record of the run (:meth:`to_dict` is ``summary.json``).

    Attributes
    ----------
    success : bool
        Ipopt converged to a verified design and every verified constraint holds.
    problem : TuningProblem
    options : SolverOptions
    coach : CoachParams
        The coach as given.
    tuned : CoachParams or None
        The tuned coach (None unless ``success``).
    peak : PeakResult
    baseline_peaks : dict
        ``undamped``, ``reference`` (and ``as_given`` when the coach has other dampers) ->
        :class:`~axleopt.tune.verify.CoachPeaks`.
    tuned_peaks : CoachPeaks or None
    constraints : ConstraintChecks or None
        The independent re-check of the tuned coach.
    timings : dict
        [s].
    message : str
    scenarios : ScenarioSet or None
        The scenarios of a robust tuning (:mod:`axleopt.tune.robust`); None: nominal.
    """

    success: bool
    problem: TuningProblem
    options: SolverOptions
    coach: CoachParams
    tuned: CoachParams | None
    peak: PeakResult
    baseline_peaks: dict[str, CoachPeaks]
    tuned_peaks: CoachPeaks | None
    constraints: ConstraintChecks | None
    timings: dict[str, float]
    message: str = ""
    scenarios: ScenarioSet | None = None

    @property
    def reduction(self) -> float:
        """Relative cut of the worst band ratio against the reference-damped coach [-]."""
        return 1 - self.peak.verified_objective / self.baseline_peaks["reference"].worst_band_ratio

    def lines(self) -> list[str]:
        """The run in a few lines (headline first), as the command line and the study print it."""
        pk, band = self.peak, self.problem.band
        ref = self.baseline_peaks["reference"].worst_band_ratio
        out = [
            f"tuned: worst dynamic force ratio in {band[0]:g}-{band[1]:g} m/s "
            f"{pk.verified_objective:.4f} (reference-damped coach {ref:.4f}, "
            f"{self.reduction * 100:.1f} % lower; undamped coach "
            f"{self.baseline_peaks['undamped'].worst_band_ratio:.4g})",
            f"Ipopt {pk.status}, {pk.iterations} iterations, {self.timings['total_s']:.1f} s",
            "active: " + "; ".join(pk.active_bounds + pk.active_constraints),
        ]
        ride = self.constraints.ride if self.constraints else None
        if ride is not None and self.problem.random_ride:
            name, worst = max(ride.items.items(), key=lambda kv: kv[1].value / kv[1].limit)
            out.append(f"ride ({self.problem.ride_index}, {self.problem.ride_track}, verified by "
                       f"comfort.ride_indices): worst {name} = {worst.value:.3f} "
                       f"(limit {worst.limit:.3f})")  # fmt: skip
        return out

    def to_dict(self) -> dict[str, Any]:
        pk = self.peak
        design = self.problem.design(self.coach)
        return {
            "success": self.success,
            "message": self.message or pk.message,
            "ipopt_status": pk.status,
            "ipopt_iterations": pk.iterations,
            "objective": json_number(pk.objective),
            "verified_peak": json_number(pk.verified_objective),
            "objective_definition": OBJECTIVE_DEFINITION,
            "band_m_s": list(self.problem.band),
            "track": self.problem.track,
            "loads": list(self.problem.loads),
            "variables": {
                n: {
                    "value": json_number(float(pk.x[i] * design.nominal[i])),
                    "scaled": json_number(float(pk.x[i])),
                    "nominal": float(design.nominal[i]),
                    "lower": float(design.lower[i]),
                    "upper": float(design.upper[i]),
                    "seed": getattr(self.coach, n),
                }
                for i, n in enumerate(design.names)
            },  # fmt: skip
            "active_bounds": pk.active_bounds,
            "active_constraints": pk.active_constraints,
            "baseline_peaks": {k: v.to_dict() for k, v in self.baseline_peaks.items()},
            "tuned_peaks": self.tuned_peaks.to_dict() if self.tuned_peaks else {},
            "constraints": self.constraints.to_dict() if self.constraints else {},
            "ride_nlp_values": (
                {k: v.to_dict() for k, v in pk.ride_values.items()} if pk.ride_values else None
            ),
            "timings_s": self.timings,
            "starts": [s.to_dict() for s in pk.starts],
            "grid_points": {sw.name: int(sw.speeds.size) for sw in pk.sweeps},
            "problem": self.problem.to_dict(),
            "solver": self.options.to_dict(),
            "robust": self.scenarios.to_dict() if self.scenarios is not None else None,
        }


def tune(
    coach: CoachParams,
    problem: TuningProblem | None = None,
    options: SolverOptions | None = None,
    progress: Callable[[str], None] | None = None,
    scenarios: ScenarioSet | None = None,
) -> TuningResult:
    """Tune the coach's suspension (see ``docs/tuning.md``); with ``scenarios`` robustly, over
    their load cases and tolerance corners (:func:`axleopt.tune.robust.robust_problem`).

    Returns a :class:`TuningResult` whether or not Ipopt converged (``success`` tells); the caller
    decides to raise :class:`~axleopt.errors.ConvergenceError` (the CLI does).
    """
    problem = problem or TuningProblem()
    options = options or SolverOptions()
    options.check(problem)
    say = progress or (lambda s: None)
    t0 = time.perf_counter()
    if scenarios is None:
        parts = build_problem(coach, problem)
    else:
        parts = robust_problem(coach, problem, scenarios)
    design = parts.design
    setup = time.perf_counter() - t0
    pts = coach_start_points(design, options.starts)
    say(f"tuning {len(design.names)} variables from {len(pts)} start(s); grids: "
        + ", ".join(f"{s.name} {s.speeds.size}" for s in parts.sweeps))  # fmt: skip
    pk = solve_peak_problem(parts, pts, options, say)
    timings = {"setup_s": setup, **pk.timings}
    baseline_peaks = {"undamped": band_peaks(coach.without_damping(), problem),
                      "reference": band_peaks(coach.with_reference_dampers(), problem)}  # fmt: skip
    if coach.damping not in (coach.without_damping().damping,
                             coach.with_reference_dampers().damping):  # fmt: skip
        baseline_peaks["as_given"] = band_peaks(coach, problem)
    tuned, constraints, tuned_peaks = None, None, None
    if pk.success:
        suffix = " tuned" if scenarios is None else " tuned (robust)"
        tuned = coach.replace(name=f"{coach.name}{suffix}", **design.values(pk.x))
        constraints = check_constraints(tuned, coach, problem)
        tuned_peaks = band_peaks(tuned, problem)
    timings["total_s"] = time.perf_counter() - t0
    ok = pk.success and constraints is not None and constraints.all_met
    msg = pk.message if not pk.success else ("" if ok else "verified constraints not met")
    return TuningResult(ok, problem, options, coach, tuned if ok else None, pk, baseline_peaks,
                        tuned_peaks, constraints, timings, msg, scenarios)  # fmt: skip


def _legacy_folder(folder: Path) -> bool:
    """An output folder written before manifests: nothing but a run's own files."""
    return {p.name for p in folder.iterdir()} <= {"summary.json", "tuned.toml", "compare"}


def check_out(out: str | Path) -> Path:
    """Check an output folder before the run: new, empty or an older tuning output."""
    return check_output_folder(
        out, lambda f: manifest_generator(f) == GENERATOR or _legacy_folder(f),
        f"an {GENERATOR} output",
    )  # fmt: skip


def write_outputs(
    result: TuningResult,
    out: str | Path,
    comparison: bool = True,
    speeds: np.ndarray | None = None,
    analysis: bool = True,
    started: float | None = None,
    progress: Callable[[str], None] | None = None,
    extra_coaches: Sequence[CoachParams] = (),
    sections: Sequence[Any] = (),
) -> dict[str, Any]:
    """Write the output folder of a tuning run (see the module notes); returns ``summary.json``.

    Parameters
    ----------
    result : TuningResult
    out : path
        Output folder: new, empty or an older tuning output (replaced as a whole).
    comparison : bool
        Write ``compare/`` (successful runs only).
    speeds : ndarray, optional
        Speed grid of the comparison [m/s] (default: :func:`axleopt.compare.compare`'s).
    analysis : bool
        Also the comparison's analysis reports.
    started : float, optional
        ``time.perf_counter()`` at the start of the run: records ``timings_s.run_total_s``.
    progress : callable, optional
    extra_coaches : sequence of CoachParams
        Further coaches of the comparison (e.g. the nominal design beside a robust one).
    sections : sequence of axleopt.compare.PageSection
        Further sections of the comparison page (e.g. the front, the tolerance spread).
    """
    say = progress or (lambda s: None)
    summary = result.to_dict()
    with output_folder(out, GENERATOR, legacy=_legacy_folder) as tmp:
        if result.success:
            result.tuned.write_toml(tmp / "tuned.toml")
        if result.success and comparison:
            from ..compare import compare

            coach, problem = result.coach, result.problem
            say("comparing the tuned coach with the undamped coach and with the reference dampers")
            cmp = compare([coach.without_damping(), coach.with_reference_dampers(), result.tuned,
                           *extra_coaches],
                          tmp / "compare", band=problem.band, speeds=speeds, analysis=analysis,
                          comfort_track=problem.ride_track if problem.random_ride else None,
                          sections=sections)  # fmt: skip
            summary["comparison"] = {"folder": "compare", "peaks": [p.to_dict() for p in cmp.peaks],
                                     "static_deflection_m": cmp.static_deflection_m}  # fmt: skip
        if started is not None:
            summary["timings_s"]["run_total_s"] = time.perf_counter() - started
        atomic_write_text(tmp / "summary.json", json.dumps(summary, indent=1))
    return summary
