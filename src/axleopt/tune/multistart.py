"""The multi-start driver: the exchange (active-set) method or grid refinement, selection and the
active set.

Notes
-----
**Exchange (``SolverOptions.rows = "exchange"``, default).** The rows of the epigraph problem are
the verification grid's: every speed of every sweep's fine grid, every mean-square constraint.
Only few of them are ever near active, so the NLP holds a working set :class:`RowSet`:

1. at the start design, the speeds of each sweep's local maxima and ends (per output, on the fine
   grid) at ≥ :data:`NEAR_FRACTION` of their level (objective sweeps: the worst objective item;
   constraint sweeps: their limit), with a row only for those outputs; the mean-square
   constraints at ≥ that fraction of their limit; every :data:`OBJECTIVE_STRIDE`-th speed of the
   objective sweeps' optimiser grids; the rows near their level at the end of the previous start;
   extra constraints (:class:`~axleopt.tune.spec.ExtraConstraint`) are always held;
2. solve; verify the design on the fine grids (:func:`~axleopt.tune.verify.verify`, numpy, an
   independent path) and every mean-square constraint by the numpy fast path;
3. if a local maximum exceeds the optimiser's t (objective) or its limit (constraints) by more
   than :data:`EXCHANGE_TOLERANCE`, add its row, and the local maxima near their level at the
   new design, drop the held rows below :data:`DROP_FRACTION` of their level, and solve again from
   the last design (with Ipopt's warm start, the multipliers by row key,
   :class:`~axleopt.tune.formulation.WarmStart`, when the last design was within
   :data:`WARM_GAP`); repeat until the verification holds.

At the end the optimiser's t is a lower bound of the optimum of the problem on all fine-grid rows
(fewer rows: a relaxation) and the verified peak an upper bound (the design is feasible on all of
them): the two agree within :data:`EXCHANGE_TOLERANCE`, so the answer is the fine-grid optimum (in
its basin), not a coarse-grid one. Each start's working set carries over to the next start.

**Grid refinement (``rows = "all"``).** Phase 1 solves every start on the base grids. Phase 2
takes the converged starts in the order of their verified objective and refines each: while the
verified peak exceeds the optimiser's t by more than ``peak_tolerance`` or a verified constraint
is violated by more than 0.1 %, the speeds of the offending fine-grid local maxima are added and
the problem is solved again, warm-started. A start is skipped once its phase-1 verified objective
is no better than the best verified design so far.

Either way the best verified feasible design wins; a run in which no start qualifies has failed
(``success`` False, never a result).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from threadpoolctl import threadpool_limits

from ..results import json_number
from .formulation import NLPSolution, PeakFormulation
from .nlp_full import PeakNLP
from .nlp_reduced import NLPCache, ReducedPeakNLP
from .problem import SolverOptions
from .spec import PeakProblem, Sweep, local_maxima
from .verify import Verification, verify

#: Largest verified relative constraint excess of a feasible design [-].
FEASIBILITY_TOLERANCE = 1e-3
#: A constraint item at this fraction of its limit or above is reported as active [-].
ACTIVE_FRACTION = 0.995
#: Exchange: a row is held when its local maximum reaches this fraction of its level [-]
#: (objective rows: of the worst objective item; constraint rows: of their limit).
NEAR_FRACTION = {"objective": 0.5, "constraint": 0.9}
#: Exchange: largest verified excess over the optimiser's t, and over a limit, at the end [-].
EXCHANGE_TOLERANCE = 1e-3
#: Exchange: a held row whose value falls below this fraction of its level is dropped [-].
DROP_FRACTION = 0.8
#: Exchange: re-solve with Ipopt's warm start (multipliers) only when the last design's verified
#: objective and constraints are within this fraction of the optimiser's (a large change of the
#: rows restarts better cold, from the last design) [-].
WARM_GAP = 0.05
#: Exchange: the first solve of a start also holds every this-many-th speed of the objective
#: sweeps' optimiser grids (0.2 m/s in the default band).
OBJECTIVE_STRIDE = 2
#: Exchange: largest number of re-solves of one start.
MAX_EXCHANGE_ROUNDS = 12


@dataclass(frozen=True)
class StartResult:
    """One Ipopt start after its exchange rounds or grid refinements.

    Attributes
    ----------
    x0, x : ndarray
        Scaled start and final design [-].
    success : bool
        The start converged to a verified feasible design within the tolerance.
    status : str
        Ipopt's last return status.
    iterations : int
        Ipopt iterations, re-solves included.
    wall_time_s : float
        Solve time, re-solves included [s].
    objective, verified_objective : float
        The optimiser's t and the verified peak on the fine grids [-].
    refinements : int
        Re-solves (exchange rounds or grid refinements).
    feasible : bool
        Ipopt converged and every verified constraint holds.
    violation : float
        Largest verified relative constraint excess [-].
    message : str
    rows : int
        Rows of the last NLP.
    """

    x0: np.ndarray
    x: np.ndarray
    success: bool
    status: str
    iterations: int
    wall_time_s: float
    objective: float
    verified_objective: float
    refinements: int
    feasible: bool
    violation: float
    message: str = ""
    rows: int = 0

    def to_dict(self) -> dict[str, Any]:
        return {
            "x0": self.x0.tolist(), "x": self.x.tolist(), "success": self.success,
            "ipopt_status": self.status, "iterations": self.iterations,
            "wall_time_s": self.wall_time_s, "objective": json_number(self.objective),
            "verified_objective": json_number(self.verified_objective),
            "refinements": self.refinements, "verified_feasible": self.feasible,
            "max_violation": json_number(self.violation), "message": self.message,
            "nlp_rows": self.rows,
        }  # fmt: skip


@dataclass(frozen=True)
class RideValue:
    """A random-track ride row at the solution: ``ratio_ms`` = mean square / its limit [-], the
    ride ``index`` it stands for (N_MV or Wz) and the index ``limit``."""

    ratio_ms: float
    index: float
    limit: float

    def to_dict(self) -> dict[str, float]:
        return {"ratio_ms": self.ratio_ms, "index": self.index, "limit": self.limit}


@dataclass(frozen=True)
class PeakResult:
    """Result of :func:`solve_peak_problem`: the best start, or the last one if none qualified.

    Attributes
    ----------
    success : bool
    x : ndarray
        Scaled design [-]; ``k``, ``c`` the totals of plant 0 [N/m, N·s/m].
    objective, verified_objective : float
        The optimiser's t and the verified peak [-].
    status : str
    iterations : int
    sweeps : list of Sweep
        The grids of the best start's last NLP (exchange: its working speeds).
    starts : list of StartResult
    verified : Verification or None
    extra : dict
        Extra constraint name -> value at the solution.
    ride_values : dict
        ``<constraint>:<row>`` -> :class:`RideValue` (random-track ride rows, numpy path).
    active_bounds, active_constraints : list of str
    timings : dict
        ``build_s``, ``solve_s``, ``total_s`` [s].
    message : str
    """

    success: bool
    x: np.ndarray
    k: np.ndarray
    c: np.ndarray
    objective: float
    verified_objective: float
    status: str
    iterations: int
    sweeps: list[Sweep]
    starts: list[StartResult]
    verified: Verification | None
    extra: dict[str, float]
    ride_values: dict[str, RideValue]
    active_bounds: list[str]
    active_constraints: list[str]
    timings: dict[str, float]
    message: str = ""


@dataclass(frozen=True)
class RowSet:
    """The rows an exchange NLP holds: per sweep of the problem its working speeds [m/s] and which
    outputs have a row at each ((n_speeds, n_outputs) bool), and the indices of the mean-square
    constraints held (extra constraints are always held)."""

    speeds: tuple[np.ndarray, ...]
    masks: tuple[np.ndarray, ...]
    mean_square: tuple[int, ...]

    def key(self) -> tuple:
        return (tuple(s.tobytes() for s in self.speeds), tuple(m.tobytes() for m in self.masks),
                self.mean_square)  # fmt: skip

    def union(self, other: RowSet | None) -> RowSet:
        if other is None:
            return self
        speeds, masks = [], []
        for va, ma, vb, mb in zip(self.speeds, self.masks, other.speeds, other.masks, strict=True):
            v = np.union1d(va, vb)
            m = np.zeros((v.size, ma.shape[1]), bool)
            m[np.searchsorted(v, va)] |= ma
            m[np.searchsorted(v, vb)] |= mb
            speeds.append(v)
            masks.append(m)
        return RowSet(tuple(speeds), tuple(masks),
                      tuple(sorted(set(self.mean_square) | set(other.mean_square))))  # fmt: skip

    def n_speeds(self) -> int:
        return int(sum(s.size for s in self.speeds))

    def contains(self, other: RowSet) -> bool:
        """Every row of ``other`` is held here."""
        return self.union(other).n_rows() == self.n_rows() and set(other.mean_square) <= set(
            self.mean_square
        )

    def keep(self, problem: PeakProblem, chk: Check, level: float, factor: float) -> RowSet:
        """The rows whose value at the checked design is ≥ factor × their level (objective rows:
        ``level``; constraint rows: their limit); the others are dropped."""
        speeds, masks = [], []
        for sw, v, m in zip(problem.sweeps, self.speeds, self.masks, strict=True):
            e = chk.ver.sweeps[sw.name]
            idx = np.clip(np.searchsorted(np.round(e.speeds, 9), v), 0, e.speeds.size - 1)
            lev = (
                np.full(len(sw.outputs), level) if sw.is_objective else np.asarray(sw.limit, float)
            )
            m = m & (e.amplitude[idx] >= factor * lev[None, :])
            held = m.any(axis=1)
            speeds.append(v[held])
            masks.append(m[held])
        ms = [i for i in self.mean_square
              if np.any(chk.ms[i] >= factor * (level if getattr(problem.mean_square[i], "objective", False)
                                               else np.asarray(problem.mean_square[i].upper, float)))]  # fmt: skip
        return RowSet(tuple(speeds), tuple(masks), tuple(ms))

    def n_rows(self) -> int:
        return int(sum(m.sum() for m in self.masks))


@dataclass(frozen=True)
class Check:
    """A design verified by the numpy path: the fine-grid sweeps (``ver``), every mean-square
    constraint's rows (``ms``, row / limit), the verified ``objective`` [-] (worst objective item,
    sweeps and mean-square objectives) and the largest relative constraint excess ``violation``."""

    ver: Verification
    ms: tuple[np.ndarray, ...]
    objective: float
    violation: float


def check_design(problem: PeakProblem, x: np.ndarray) -> Check:
    """Verify the scaled design ``x``: :func:`~axleopt.tune.verify.verify` on the fine grids, and
    the mean-square rows on their grids by the numpy fast path."""
    ver = verify(problem, x)
    ms = tuple(con.evaluate(problem.numeric(con.plant, x)) for con in problem.mean_square)
    objective, violation = ver.objective, ver.max_violation
    for con, rows in zip(problem.mean_square, ms, strict=True):
        if getattr(con, "objective", False):
            objective = max(objective, float(rows.max()))
        else:
            violation = max(violation, float(np.max(rows / np.asarray(con.upper, float))) - 1.0)
    return Check(ver, ms, objective, violation)


def distinct_maxima(y: np.ndarray, rel: float = 1e-9) -> np.ndarray:
    """Indices of the local maxima of a 1-d array and of its two ends; a plateau (equal within
    ``rel``, e.g. the off-band ratio of a design to its own envelope, 1 up to rounding) counts once,
    at its first point."""
    if y.size < 3:
        return np.arange(y.size)
    tol = rel * np.abs(y)
    left = np.r_[True, y[1:] > y[:-1] + tol[1:]]
    right = np.r_[y[:-1] >= y[1:] - tol[:-1], True]
    inner = np.flatnonzero(left & right)
    return np.unique(np.r_[0, inner, y.size - 1])


def peak_rows(
    problem: PeakProblem, chk: Check, level: float, factor: float | dict[str, float]
) -> RowSet:
    """The rows whose local maxima reach ``factor`` × their level: per sweep the fine-grid
    speeds of the local maxima of each output at ≥ factor·level (objective sweeps: ``level``,
    constraint sweeps: their limit), and the mean-square constraints with a row at ≥ factor × its
    limit (objectives: × ``level``); ``factor`` may be a dict by "objective" / "constraint"."""
    fo, fc = (
        (factor["objective"], factor["constraint"]) if isinstance(factor, dict) else (factor,) * 2
    )
    speeds, masks = [], []
    for sw in problem.sweeps:
        e = chk.ver.sweeps[sw.name]
        lev = np.full(len(sw.outputs), level) if sw.is_objective else np.asarray(sw.limit, float)
        f = fo if sw.is_objective else fc
        hits = []
        for o in range(e.amplitude.shape[1]):
            pk = distinct_maxima(e.amplitude[:, o])
            hits.append((np.round(e.speeds[pk[e.amplitude[pk, o] >= f * lev[o]]], 9), o))
        v = np.unique(np.concatenate([h[0] for h in hits]))
        m = np.zeros((v.size, len(sw.outputs)), bool)
        for sp, o in hits:
            m[np.searchsorted(v, sp), o] = True
        speeds.append(v)
        masks.append(m)
    ms = []
    for i, (con, rows) in enumerate(zip(problem.mean_square, chk.ms, strict=True)):
        obj = getattr(con, "objective", False)
        lim = level if obj else np.asarray(con.upper, float)
        if np.any(rows >= (fo if obj else fc) * lim):
            ms.append(i)
    return RowSet(tuple(speeds), tuple(masks), tuple(ms))


def objective_grid(problem: PeakProblem, stride: int) -> RowSet:
    """Every ``stride``-th speed of the objective sweeps' optimiser grids, all outputs (the
    first solve of a start then sees the whole band, not only the start's peaks)."""
    speeds, masks = [], []
    for sw in problem.sweeps:
        v = np.round(sw.speeds[::stride], 9) if sw.is_objective else np.zeros(0)
        speeds.append(v)
        masks.append(np.ones((v.size, len(sw.outputs)), bool))
    return RowSet(tuple(speeds), tuple(masks), ())


def refine_grids(
    sweeps: Sequence[Sweep], ver: Verification, t_opt: float, tol: float
) -> tuple[list[Sweep], int]:
    """Add the fine-grid speeds of local peaks above the optimiser's level (objective sweeps:
    t_opt·(1 + tol)) or above their limit (constraint sweeps) to the grids; also the count added."""
    new, added = [], 0
    for sw in sweeps:
        e = ver.sweeps[sw.name]
        amp, speeds = e.amplitude, e.speeds
        if sw.is_objective:
            over = amp > t_opt * (1 + tol)
        else:
            over = amp > np.asarray(sw.limit)[None, :] * (1 + 1e-4)
        add: list[float] = []
        for o in range(amp.shape[1]):
            if not over[:, o].any():
                continue
            peaks = local_maxima(amp[:, o])
            add.extend(speeds[peaks[over[peaks, o]]].tolist())
        add_arr = np.setdiff1d(np.unique(np.round(add, 9)), sw.speeds)
        added += add_arr.size
        new.append(sw.with_speeds(np.concatenate([sw.speeds, add_arr])) if add_arr.size else sw)
    return new, added


@dataclass
class _Run:
    """The state of one start: its first solve (``first``, ``first_chk``) and its last one."""

    index: int
    x0: np.ndarray
    first: NLPSolution
    first_chk: Check
    res: NLPSolution | None = None
    chk: Check | None = None
    sweeps: list[Sweep] = field(default_factory=list)
    rows: RowSet | None = None
    n_rows: int = 0
    wall: float = 0.0
    iterations: int = 0
    refinements: int = 0
    message: str = ""
    feasible: bool = False
    good: bool = False


class _MultiStart:
    """Builds the formulations (one per row set or grid, cached) and runs the starts."""

    def __init__(self, problem: PeakProblem, options: SolverOptions, say: Callable[[str], None]):
        self.problem, self.options, self.say = problem, options, say
        self.build_time = 0.0
        self._cache: dict[tuple, PeakFormulation] = {}
        self._shared = NLPCache()
        self.carried: RowSet | None = None

    def formulation(
        self, problem: PeakProblem, key: tuple, masks: list[np.ndarray] | None = None
    ) -> PeakFormulation:
        """The formulation of ``problem`` (cached by ``key``); the reduced one holds only the
        rows of ``masks`` (the full formulation holds every row of the working speeds)."""
        if key not in self._cache:
            ipopt = dict(self.options.ipopt_options)
            if self.options.formulation == "reduced":
                nlp: PeakFormulation = ReducedPeakNLP(problem, ipopt, cache=self._shared,
                                                      masks=masks)  # fmt: skip
            else:
                nlp = PeakNLP(problem, ipopt)
            self.build_time += nlp.build_time_s
            self._cache[key] = nlp
        return self._cache[key]

    def nlp(self, sweeps: Sequence[Sweep]) -> PeakFormulation:
        key = ("grid",) + tuple(tuple(np.round(s.speeds, 9)) for s in sweeps)
        return self.formulation(self.problem.with_sweeps(sweeps), key)

    def row_problem(self, rows: RowSet) -> tuple[PeakProblem, list[np.ndarray]]:
        """The problem on the working speeds of ``rows`` (sweeps without speeds are left out) and
        the row masks of its sweeps."""
        p = self.problem
        keep = [i for i, v in enumerate(rows.speeds) if v.size]
        sweeps = [p.sweeps[i].with_speeds(rows.speeds[i]) for i in keep]
        return (PeakProblem(p.plants, p.design, sweeps, p.extra,
                            [p.mean_square[i] for i in rows.mean_square], p.base),
                [rows.masks[i] for i in keep])  # fmt: skip

    def check(self, x: np.ndarray) -> Check:
        return check_design(self.problem, x)

    def judge(self, run: _Run, tol: float) -> None:
        """Feasibility and acceptance of a start's last solve."""
        res, chk = run.res, run.chk
        extra_ok = all(ec.lower - 1e-6 <= v <= ec.upper + 1e-6
                       for ec, v in zip(self.problem.extra, res.extra_values, strict=True))  # fmt: skip
        run.feasible = bool(res.success and chk.violation <= FEASIBILITY_TOLERANCE and extra_ok)
        run.good = run.feasible and chk.objective <= res.t * (1 + tol)

    # ------------------------------------------------------------------ exchange
    def exchange(self, si: int, n: int, x0: np.ndarray) -> _Run:
        """One start by the exchange method (module notes)."""
        x = self.problem.design.clip(x0)
        chk = self.check(x)
        rows = peak_rows(self.problem, chk, chk.objective, NEAR_FRACTION).union(self.carried)
        rows = rows.union(objective_grid(self.problem, OBJECTIVE_STRIDE))
        run: _Run | None = None
        warm = None
        while True:
            rp, masks = self.row_problem(rows)
            nlp = self.formulation(rp, ("rows",) + rows.key(), masks)
            res = nlp.solve(x, warm)
            chk = self.check(res.x)
            if run is None:
                run = _Run(si, x, res, chk)
            else:
                run.refinements += 1
                run.wall += res.wall_time_s
                run.iterations += res.iterations
            run.res, run.chk, run.sweeps, run.rows = res, chk, list(rp.sweeps), rows
            run.n_rows = getattr(nlp, "ng", 0)
            self.say(f"start {si + 1}/{n}, round {run.refinements + 1}: {rows.n_rows()} rows at {rows.n_speeds()} speeds, "
                     f"{len(rows.mean_square)} ride constraints; Ipopt {res.status} in "
                     f"{res.iterations} it, {res.wall_time_s:.2f} s, t = {res.t:.5g}, verified "
                     f"{chk.objective:.5g}, violation {max(chk.violation, 0):.2g}")  # fmt: skip
            if not res.success:
                run.message = f"Ipopt: {res.status}"
                break
            if (
                chk.objective <= res.t * (1 + EXCHANGE_TOLERANCE)
                and chk.violation <= EXCHANGE_TOLERANCE
            ):
                break
            if run.refinements >= MAX_EXCHANGE_ROUNDS:
                run.message = (f"exchange limit reached: verified peak {chk.objective:.5g} vs "
                               f"optimiser {res.t:.5g}, constraint violation {chk.violation:.3g}")  # fmt: skip
                break
            over = peak_rows(self.problem, chk, res.t, 1 + EXCHANGE_TOLERANCE)
            if rows.contains(over):
                run.message = "exchange found no rows to add"
                break
            kept = (
                rows
                if DROP_FRACTION is None
                else rows.keep(self.problem, chk, res.t, DROP_FRACTION)
            )
            rows = over.union(kept).union(peak_rows(self.problem, chk, res.t, NEAR_FRACTION))
            small = chk.objective <= res.t * (1 + WARM_GAP) and chk.violation <= WARM_GAP
            x, warm = res.x, (res.warm if small else None)
        # the next start begins with this start's rows near their level
        near = rows.keep(self.problem, chk, res.t, min(NEAR_FRACTION.values()))
        self.carried = near.union(self.carried)
        self.judge(run, EXCHANGE_TOLERANCE)
        return run

    # ------------------------------------------------------------------ grid refinement
    def first(self, si: int, n: int, x0: np.ndarray) -> _Run:
        """Phase 1 of one start on the base grids."""
        x_start = self.problem.design.clip(x0)
        nlp = self.nlp(self.problem.sweeps)
        res = nlp.solve(x_start)
        chk = self.check(res.x)
        self.say(f"start {si + 1}/{n}: Ipopt {res.status} in {res.iterations} it, "
                 f"{res.wall_time_s:.2f} s, t = {res.t:.5g}, verified {chk.objective:.5g}")  # fmt: skip
        return _Run(si, x_start, res, chk, n_rows=getattr(nlp, "ng", 0))

    def refine(self, run: _Run) -> None:
        """Phase 2 of one start: refine its grids until verified (or give up), then judge it."""
        tol, problem = self.options.peak_tolerance, self.problem
        sws, res, chk = list(problem.sweeps), run.first, run.first_chk
        while True:
            ok_peak = chk.objective <= res.t * (1 + tol)
            if (ok_peak and chk.violation <= FEASIBILITY_TOLERANCE) or not res.success:
                if not res.success:
                    run.message = f"Ipopt (refined grid): {res.status}"
                break
            if run.refinements >= self.options.max_refinements:
                run.message = (f"grid refinement limit reached: verified peak {chk.objective:.5g} vs "
                               f"optimiser {res.t:.5g}, constraint violation {chk.violation:.3g}")  # fmt: skip
                break
            sws, added = refine_grids(sws, chk.ver, res.t, tol)
            run.refinements += 1
            if added == 0:
                run.message = "refinement found no speeds to add"
                break
            nlp = self.nlp(sws)
            res = nlp.solve(res.x, res.warm)
            run.n_rows = getattr(nlp, "ng", 0)
            run.wall += res.wall_time_s
            run.iterations += res.iterations
            chk = self.check(res.x)
            self.say(f"start {run.index + 1}: grid refined (+{added} speeds), Ipopt {res.status} in "
                     f"{res.iterations} it, {res.wall_time_s:.2f} s, t = {res.t:.5g}, "
                     f"verified {chk.objective:.5g}")  # fmt: skip
        run.res, run.chk, run.sweeps = res, chk, sws
        self.judge(run, tol)

    @staticmethod
    def record(run: _Run) -> StartResult:
        """The :class:`StartResult` of a start, refined or not."""
        if run.res is None:  # not refined: phase 1 only
            res, chk = run.first, run.first_chk
            feasible = bool(res.success and chk.violation <= FEASIBILITY_TOLERANCE)
            message = (f"Ipopt: {res.status}" if not res.success else
                       "not refined: its verified objective is no better than the best design's")  # fmt: skip
            good, iterations, wall = False, run.first.iterations, run.first.wall_time_s
        else:
            res, chk, feasible, good, message = (
                run.res,
                run.chk,
                run.feasible,
                run.good,
                run.message,
            )
            iterations = run.first.iterations + run.iterations
            wall = run.first.wall_time_s + run.wall
        return StartResult(run.x0, res.x, good, res.status, iterations, wall, res.t,
                           chk.objective, run.refinements, feasible, chk.violation, message,
                           run.n_rows)  # fmt: skip


def solve_peak_problem(
    problem: PeakProblem,
    starts: Sequence[np.ndarray] | None = None,
    options: SolverOptions | None = None,
    progress: Callable[[str], None] | None = None,
) -> PeakResult:
    """Solve the epigraph problem from several starts with verification (exchange method or grid
    refinement, ``options.rows``).

    Parameters
    ----------
    problem : PeakProblem
    starts : sequence of ndarray, optional
        Scaled start designs (default: the nominal design x = 1).
    options : SolverOptions, optional
        Formulation, row strategy, tolerances and Ipopt options (``starts`` is not used here).
    progress : callable, optional
        Receives one line per solve.

    Returns
    -------
    PeakResult
        ``success`` is True only if at least one start converged (Ipopt success) to a design whose
        verified constraints hold and whose verified peak is within the tolerance of the
        optimiser's.
    """
    options = options or SolverOptions()
    # batched small matrices: BLAS threads cost more than they give (docs/tuning.md)
    with threadpool_limits(1, user_api="blas"):
        return _solve(problem, starts, options, progress)


def _solve(
    problem: PeakProblem,
    starts: Sequence[np.ndarray] | None,
    options: SolverOptions,
    progress: Callable[[str], None] | None,
) -> PeakResult:
    t_all = time.perf_counter()
    ms = _MultiStart(problem, options, progress or (lambda s: None))
    x0s = list(starts) if starts is not None else [np.ones(len(problem.design.names))]
    best: _Run | None = None
    if options.rows == "exchange":
        runs = [ms.exchange(si, len(x0s), x0) for si, x0 in enumerate(x0s)]
        for run in runs:
            if run.good and (best is None or run.chk.objective < best.chk.objective):
                best = run
    else:
        runs = [ms.first(si, len(x0s), x0) for si, x0 in enumerate(x0s)]
        for run in sorted(
            (r for r in runs if r.first.success), key=lambda r: r.first_chk.objective
        ):
            if best is not None and run.first_chk.objective >= best.chk.objective:
                break
            ms.refine(run)
            if run.good and (best is None or run.chk.objective < best.chk.objective):
                best = run
    records = [ms.record(r) for r in runs]
    timings = {"build_s": ms.build_time, "solve_s": sum(r.wall_time_s for r in records),
               "total_s": time.perf_counter() - t_all}  # fmt: skip
    if best is None:
        last = records[-1]
        k, c = problem.totals(0, last.x)
        return PeakResult(False, last.x, k, c, last.objective, last.verified_objective, last.status,
                          last.iterations, list(problem.sweeps), records, None, {}, {}, [], [], timings,
                          "no start converged to a verified design: "
                          + "; ".join(r.message or r.status for r in records))  # fmt: skip
    sr = records[best.index]
    k, c = problem.totals(0, sr.x)
    extra = {ec.name: float(v) for ec, v in zip(problem.extra, best.res.extra_values, strict=True)}
    active_c = [a for ec in problem.extra for a in ec.active(extra[ec.name])]
    ride_values = _ride_values(problem, best.chk, active_c)
    active_c += _active_sweeps(problem.sweeps, best.chk.ver)
    return PeakResult(True, sr.x, k, c, sr.objective, sr.verified_objective, sr.status,
                      sr.iterations, best.sweeps, records, best.chk.ver, extra, ride_values,
                      problem.design.active_bounds(sr.x), active_c, timings)  # fmt: skip


def _ride_values(problem: PeakProblem, chk: Check, active: list[str]) -> dict[str, RideValue]:
    """The random-track ride rows at the solution (appends the near-binding ones to ``active``)."""
    out: dict[str, RideValue] = {}
    for con, rows in zip(problem.mean_square, chk.ms, strict=True):
        ratio = rows / np.asarray(con.upper, float)
        idx = con.index_values(rows)
        for rn, rv, iv, lim in zip(con.row_names, ratio, idx, con.limit_index, strict=True):
            out[f"{con.name}:{rn}"] = RideValue(float(rv), float(iv), float(lim))
            if rv >= ACTIVE_FRACTION and not getattr(con, "objective", False):
                active.append(f"{con.name}:{rn} at {rv * 100:.1f} % of its limit (mean square)")
    return out


def _active_sweeps(sweeps: Sequence[Sweep], ver: Verification) -> list[str]:
    """Constraint-sweep outputs at ≥ :data:`ACTIVE_FRACTION` of their limit, with the speed."""
    out = []
    for sw in sweeps:
        if sw.is_objective:
            continue
        e = ver.sweeps[sw.name]
        ratio = e.amplitude / np.asarray(sw.limit)[None, :]
        for o, name in enumerate(sw.outputs):
            r = float(ratio[:, o].max())
            if r >= ACTIVE_FRACTION:
                sp = float(e.speeds[int(np.argmax(ratio[:, o]))])
                out.append(f"{sw.name}:{name} at {r * 100:.1f} % of its limit ({sp:.3f} m/s)")
    return out
