"""Side-by-side comparison of coaches: axle forces, peaks, modes, ride and static deflection.

For two or more coaches (e.g. the seed coach, the seed coach with the reference dampers and a tuned
coach), :func:`compare_coaches` computes with the numpy fast path

- the worst-wheelset axle forces over speed for both readings of the seed track (``seed``: "as
  the seed computed", ``seed-physical``) and both load cases;
- the peaks of the dynamic ratios F_vL/F_st, F_vR/F_st, F_a/F_st (and the seed-style vertical
  (F_vL + 0.5 F_st)/F_st) in the band and over the whole speed range;
- natural frequencies and damping ratios of the 19 modes side by side
  (:func:`axleopt.modal.modal_analysis`);
- floor accelerations over speed (ride) and their maxima;
- the full-load static deflection through primary and secondary in series;
- optionally EN 12299 N_MV and Sperling Wz on a random track;
- running stability: the linear critical speed of every coach for both loads at one conicity, the
  root loci overlaid and v_cr vs conicity (:mod:`axleopt.stability.comparison`);
- the headline (:mod:`axleopt.compare_headline`): the worst band ratio of each coach and its
  change against the baseline coach (the first, or ``baseline``), the parameters that differ
  (with the tuning's active bounds, :class:`~axleopt.compare_headline.DesignNotes`), the speed
  ranges where a coach is worse than the baseline, and the modes matched across coaches by MAC;

and returns a :class:`ComparisonResult`. :func:`write_comparison` writes it as figures (PNG and
SVG), CSV, JSON and an HTML page (``index.html``, from ``templates/compare.html.j2``) into a
folder built aside and renamed into place; :func:`compare` does both.

Notes
-----
Force ratios are worst cases over the track's harmonics (seed Eq 7), Σ_h |F_h| / F_st with F_st
the static axle load; the static deflection is δ = F_st,full/k_z1 + (W_body,full/2)/k_z2.

References
----------
.. [1] "Dynamic analysis of rail vehicle axle" (the seed), Eq 7-10 and Fig 4; ``docs/model.md``.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np

from ..compare_headline import DesignNotes
from ..excitation import HarmonicTrack
from ..params import CoachParams
from .compute import check_inputs, compare_coaches
from .page import check_out, write_comparison
from .result import (
    COMFORT_COLUMNS,
    COMFORT_SPEEDS,
    DEFAULT_BAND,
    GENERATOR,
    LOADS,
    MAX_COACHES,
    QUANTITIES,
    QUANTITY_TEXT,
    SPEED_RANGE,
    ComfortRow,
    ComparisonResult,
    ModeEntry,
    PageSection,
    PeakRow,
    RideRow,
)

__all__ = [
    "COMFORT_COLUMNS",
    "COMFORT_SPEEDS",
    "ComfortRow",
    "ComparisonResult",
    "DEFAULT_BAND",
    "GENERATOR",
    "LOADS",
    "MAX_COACHES",
    "ModeEntry",
    "PageSection",
    "PeakRow",
    "QUANTITIES",
    "QUANTITY_TEXT",
    "RideRow",
    "SPEED_RANGE",
    "check_inputs",
    "compare_coaches",
    "check_out",
    "write_comparison",
    "compare",
]


def compare(
    coaches: Sequence[CoachParams],
    out: str | Path,
    band: tuple[float, float] = DEFAULT_BAND,
    speeds: np.ndarray | None = None,
    tracks: Sequence[HarmonicTrack] | None = None,
    figures: bool = True,
    analysis: bool = True,
    comfort_track: str | None = None,
    comfort_speeds: Sequence[float] = COMFORT_SPEEDS,
    stability: bool = True,
    conicity: float | None = None,
    baseline: int = 0,
    notes: DesignNotes | None = None,
    progress: Callable[[str], None] | None = None,
    sections: Sequence[PageSection] = (),
) -> ComparisonResult:
    """Compare two or more coaches and write figures, CSV and an HTML page into ``out``.

    Parameters
    ----------
    coaches : sequence of CoachParams
        At least two.
    out : path
        Output folder: new, empty or an older comparison (replaced as a whole).
    band : (float, float)
        Speed band of the "band" peaks [m/s].
    speeds : ndarray, optional
        Speed grid [m/s] (default 0.5-44.4 m/s in 0.02 m/s steps, :data:`SPEED_RANGE`).
    tracks : sequence of HarmonicTrack, optional
        Default: both readings of the seed track.
    figures : bool
        Write the PNG/SVG figures (False: numbers only).
    analysis : bool
        Also write the analysis report of :func:`axleopt.report.write_report` with every coach
        overlaid, one per load case, into ``analysis_<load>/`` (with ``figures`` only; mode shapes
        of the five lowest modes), linked from ``index.html``.
    comfort_track : str, optional
        A random-track spectrum (:func:`axleopt.spectra.spectrum_preset`): adds ``comfort.csv``
        with EN 12299 N_MV (from the weighted RMS) and Sperling Wz (worst floor point) of every
        coach and load at ``comfort_speeds`` [m/s] (:func:`axleopt.comfort.ride_indices`).
    stability : bool
        Add the running-stability section: ``stability.csv`` (linear critical speed and hunting
        mode per coach and load), ``critical_speed_conicity.csv`` (v_cr vs conicity 0.05-0.5) and
        the overlaid root loci (``root_loci.png/svg``).
    conicity : float, optional
        Conicity of the critical speeds and root loci [-] (default: each coach's own).
    baseline : int
        Index of the coach the others are measured against (headline change in percent, design
        ratios, the speed ranges where a coach is worse); default the first.
    notes : DesignNotes, optional
        The active bounds and constraints of a tuned coach (the design table's last column).
    progress : callable, optional
        Receives a line per phase (coach, comfort, figures, analysis reports).
    sections : sequence of PageSection
        Further sections of the page (e.g. the trade-off front of :mod:`axleopt.tune.pareto`).
    """
    check_out(out)
    result = compare_coaches(coaches, band, speeds, tracks, comfort_track, comfort_speeds,
                             stability, conicity, baseline, notes, progress)  # fmt: skip
    result.sections = list(sections)
    return write_comparison(result, out, figures, analysis, progress)


from .._callable import make_callable  # noqa: E402

make_callable(
    __name__, compare
)  # axleopt.compare(coaches, out) is compare(); see axleopt._callable
