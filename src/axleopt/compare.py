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

import json
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from .compare_headline import (
    DesignNotes,
    DesignRow,
    ModeMatch,
    WorseRange,
    design_rows,
    match_modes,
    summarise_worse,
    worse_ranges,
)
from .errors import InputError
from .excitation import HarmonicTrack
from .io import (
    atomic_write_text,
    check_output_folder,
    manifest_generator,
    output_folder,
    save_figure,
    write_csv,
)
from .modal import modal_analysis
from .model import ACCEL_NAMES, CoachModel
from .params import CoachParams
from .response import AxleForceSweep, axle_forces, band_peak, harmonic_sweep, speed_grid
from .results import json_number

LOADS = ("empty", "full")
QUANTITIES = ("F_vL", "F_vR", "F_a")
#: Each quantity of the peaks table in words (one name per quantity; docs/analysis.md, "Names").
QUANTITY_TEXT: dict[str, str] = {
    "F_vL/F_st": "dynamic ratio: left vertical journal force / static axle load",
    "F_vR/F_st": "dynamic ratio: right vertical journal force / static axle load",
    "F_a/F_st": "dynamic ratio: axial force / static axle load (the seed's axial_ratio)",
    "vertical_ratio": "the seed's vertical figure (F_vL + 0.5 F_st)/F_st = F_vL/F_st + 0.5",
    "floor.ay": "lateral floor acceleration, worst of centre and bogie points [m/s²]",
    "floor.az": "vertical floor acceleration, worst of centre and bogie points [m/s²]",
}
#: Speed band of the "band" peaks [m/s].
DEFAULT_BAND: tuple[float, float] = (2.0, 5.0)
#: Speed range and step of the comparison's grid [m/s].
SPEED_RANGE: tuple[float, float, float] = (0.5, 44.4, 0.02)
#: Speeds of the random-track comfort indices [m/s].
COMFORT_SPEEDS: tuple[float, ...] = (10.0, 20.0, 30.0, 40.0, 44.4)
#: Comfort quantities of ``comfort.csv`` (:class:`axleopt.comfort.RideComfort`, worst floor point).
COMFORT_COLUMNS: tuple[str, ...] = ("N_MV_rms", "N_MV", "Wz_z", "Wz_y")
#: ``generator`` of the output folder's manifest.
GENERATOR = "axleopt compare"
#: Most coaches in one comparison (each adds sweeps, modes and a column of every table).
MAX_COACHES = 20


@dataclass(frozen=True)
class PeakRow:
    """Band and overall peak of one quantity (ratio [-]) for a coach, track reading and load."""

    coach: str
    track: str
    load: str
    quantity: str
    band_peak: float
    band_speed_m_s: float
    overall_peak: float
    overall_speed_m_s: float

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


class ModeEntry(NamedTuple):
    """One mode: natural frequency [Hz], damping ratio [-], dominant dof, name
    (:func:`axleopt.modal.mode_name`)."""

    frequency_hz: float
    damping_ratio: float
    dominant_dof: str
    name: str = ""


@dataclass(frozen=True)
class RideRow:
    """Maximum floor-acceleration amplitude [m/s²] of one output over speed, and its speed."""

    coach: str
    track: str
    load: str
    output: str
    max_m_s2: float
    speed_m_s: float


@dataclass(frozen=True)
class ComfortRow:
    """Ride comfort on a random track at one speed [m/s], worst floor point: N_MV (RMS and P95
    form) and Sperling Wz vertical/lateral [-]; None where infinite (an undamped excited mode)."""

    coach: str
    track: str
    load: str
    speed_m_s: float
    N_MV_rms: float | None
    N_MV: float | None
    Wz_z: float | None
    Wz_y: float | None


@dataclass(frozen=True)
class PageSection:
    """A further section of the comparison page, e.g. the tuning's trade-off front or the
    tolerance spread of the nominal and robust designs: a title, a paragraph, a table and figures.

    :func:`write_comparison` writes the table as ``<key>.csv``, ``data`` (if any) as
    ``<key>.json`` and each figure as ``<stem>.png``/``.svg``; the page shows them after the peaks.

    Attributes
    ----------
    key : str
        File stem of the section's table (letters, digits, ``_`` and ``-``).
    title, text : str
        Heading and paragraph (plain text, escaped on the page).
    header : tuple of str
        Column names of the table (one name per quantity, as in the CSV).
    rows : list of tuple
        Table rows.
    figures : tuple of (stem, title, callable)
        Figures, made by the callable (no argument, returns a matplotlib figure) when written.
    data : dict, optional
        JSON-ready numbers of the section.
    """

    key: str
    title: str
    text: str
    header: tuple[str, ...]
    rows: list[tuple[Any, ...]]
    figures: tuple[tuple[str, str, Any], ...] = ()
    data: dict[str, Any] | None = None

    def __post_init__(self) -> None:
        import re

        for stem in (self.key, *(f[0] for f in self.figures)):
            if not re.fullmatch(r"[A-Za-z0-9_-]{1,64}", stem):
                raise InputError("key", stem, "must be 1-64 letters, digits, '_' or '-'")


@dataclass
class ComparisonResult:
    """Numbers (and, once written, files) of a comparison.

    Attributes
    ----------
    coaches : list of str
        Unique coach names.
    band : (float, float)
        Band of the "band" peaks [m/s].
    speeds : ndarray
        Speed grid [m/s].
    tracks : list of HarmonicTrack
    peaks : list of PeakRow
    modes : dict
        coach -> load -> list of :class:`ModeEntry`.
    ride : list of RideRow
    static_deflection_m : dict
        coach -> full-load static deflection [m].
    comfort : list of ComfortRow
    sweeps, floor : dict
        (coach, track, load) -> :class:`~axleopt.response.AxleForceSweep` and worst-case floor
        accelerations (N, 6) [m/s²], for the figures and CSV tables.
    params : list of CoachParams
        The coaches compared.
    files : list of str
        Written files, relative to the output folder.
    stability : StabilityComparison or None
        Critical speeds, root loci and v_cr vs conicity (:mod:`axleopt.stability.comparison`).
    baseline : str
        The coach the others are measured against (headline change, design ratios, worse ranges).
    design : list of DesignRow
        Parameters that differ between the coaches.
    worse : list of WorseRange
        Speed ranges where a coach's force ratio or floor acceleration exceeds the baseline's.
    mode_matches : list of ModeMatch
        The baseline's modes, per load, with their partners in every coach (MAC).
    notes : DesignNotes or None
        The tuning's active bounds and constraints of a tuned coach.
    sections : list of PageSection
        Further sections of the page (written with the comparison).
    """

    coaches: list[str]
    band: tuple[float, float]
    speeds: np.ndarray
    tracks: list[HarmonicTrack]
    peaks: list[PeakRow]
    modes: dict[str, dict[str, list[ModeEntry]]]
    ride: list[RideRow]
    static_deflection_m: dict[str, float]
    comfort: list[ComfortRow] = field(default_factory=list)
    sweeps: dict[tuple[str, str, str], AxleForceSweep] = field(default_factory=dict, repr=False)
    floor: dict[tuple[str, str, str], np.ndarray] = field(default_factory=dict, repr=False)
    params: list[CoachParams] = field(default_factory=list, repr=False)
    files: list[str] = field(default_factory=list)
    stability: Any = None
    baseline: str = ""
    design: list[DesignRow] = field(default_factory=list)
    worse: list[WorseRange] = field(default_factory=list)
    mode_matches: list[ModeMatch] = field(default_factory=list)
    notes: DesignNotes | None = None
    sections: list[PageSection] = field(default_factory=list)

    def peak(self, coach: str, track: str, load: str, quantity: str, where: str = "band") -> float:
        """A peak value from :attr:`peaks` (``where`` = "band" or "overall")."""
        for r in self.peaks:
            if (r.coach, r.track, r.load, r.quantity) == (coach, track, load, quantity):
                return getattr(r, f"{where}_peak")
        raise KeyError((coach, track, load, quantity))

    def headline(self) -> dict[str, float]:
        """coach -> worst dynamic ratio F/F_st in the band on the first track, both loads [-]."""
        return {c: row["value"] for c, row in self.headline_rows().items()}

    def headline_rows(self) -> dict[str, dict[str, Any]]:
        """coach -> the worst dynamic ratio F/F_st in the band on the first track over both loads
        and F_vL, F_vR, F_a (``value`` [-], its ``load``, ``quantity``, ``speed_m_s``) and its
        change against the baseline coach (``change_percent``, None for the baseline itself or
        where a value is infinite)."""
        track = self.tracks[0].name
        out: dict[str, dict[str, Any]] = {}
        for c in self.coaches:
            r = max((r for r in self.peaks if r.coach == c and r.track == track
                     and r.quantity.endswith("/F_st")), key=lambda r: r.band_peak)  # fmt: skip
            out[c] = {"value": r.band_peak, "load": r.load, "quantity": r.quantity,
                      "speed_m_s": r.band_speed_m_s}  # fmt: skip
        base = out[self.baseline or self.coaches[0]]["value"]
        for c, row in out.items():
            ok = c != (self.baseline or self.coaches[0]) and np.isfinite(row["value"])
            ok = ok and np.isfinite(base) and base > 0
            row["change_percent"] = (row["value"] / base - 1) * 100 if ok else None
        return out

    @property
    def infinite_coaches(self) -> list[str]:
        """Coaches with an infinite force, floor acceleration or comfort index somewhere (an
        undamped mode that the track excites, docs/model.md)."""
        bad = {r.coach for r in self.peaks if not np.isfinite(r.overall_peak)}
        bad |= {r.coach for r in self.ride if not np.isfinite(r.max_m_s2)}
        bad |= {r.coach for r in self.comfort
                if None in (r.N_MV, r.N_MV_rms, r.Wz_z, r.Wz_y)}  # fmt: skip
        return [c for c in self.coaches if c in bad]

    @property
    def undamped_coaches(self) -> list[str]:
        """Coaches without any viscous damper: their harmonic peaks are finite only where the speed
        grid misses a natural frequency."""
        return [c for c, p in zip(self.coaches, self.params, strict=True) if not any(p.damping)]

    def to_dict(self) -> dict[str, Any]:
        return {
            "coaches": self.coaches, "band_m_s": list(self.band),
            "peaks": [r.to_dict() for r in self.peaks], "modes": self.modes,
            "ride": [asdict(r) for r in self.ride], "static_deflection_m": self.static_deflection_m,
            "files": self.files,
            "comfort": [{k: json_number(v) for k, v in asdict(r).items()} for r in self.comfort],
            "stability": self.stability.to_dict() if self.stability is not None else None,
            "baseline": self.baseline,
            "headline": {c: {k: json_number(v) if isinstance(v, float) else v
                             for k, v in row.items()} for c, row in self.headline_rows().items()},
            "design": [r.to_dict(self.coaches) for r in self.design],
            "active_constraints": list(self.notes.constraints) if self.notes else [],
            "worse_than_baseline": [r.to_dict() for r in self.worse],
            "mode_matches": [m.to_dict(self.coaches) for m in self.mode_matches],
        }  # fmt: skip

    # ------------------------------------------------------------------ tables
    def mode_table(self) -> tuple[list[str], list[list[Any]]]:
        """``modes.csv``: one row per load and mode, the coaches side by side."""
        nmodes = min(len(self.modes[n][ld]) for n in self.coaches for ld in LOADS)
        header = ["load", "mode"]
        for n in self.coaches:
            header += [f"{n}: frequency_hz", f"{n}: damping_ratio", f"{n}: dominant_dof",
                       f"{n}: name"]  # fmt: skip
        rows = []
        for load in LOADS:
            for i in range(nmodes):
                row: list[Any] = [load, i + 1]
                for n in self.coaches:
                    row += list(self.modes[n][load][i])
                rows.append(row)
        return header, rows

    def force_table(self) -> tuple[tuple[str, ...], list[tuple[Any, ...]]]:
        """``forces.csv``: every sweep's rows with coach, track and load."""
        rows = [(n, t, ld, *row) for (n, t, ld), res in self.sweeps.items() for row in res.rows()]
        return ("coach", "track", "load", *AxleForceSweep.CSV_COLUMNS), rows

    def worse_table(self) -> tuple[tuple[str, ...], list[tuple[Any, ...]]]:
        """``worse.csv``: the speed ranges where a coach exceeds the baseline coach."""
        header = tuple(f.name for f in fields(WorseRange)) + ("unit", "excess")
        return header, [(*asdict(r).values(), r.unit, r.excess) for r in self.worse]

    def design_table(self) -> tuple[tuple[str, ...], list[tuple[Any, ...]]]:
        """``design.csv``: the parameters that differ, every coach's value and ratio."""
        header = ("parameter", "unit", *(f"{c}" for c in self.coaches),
                  *(f"{c}: ratio_to_baseline" for c in self.coaches), "note")  # fmt: skip
        rows = [(r.parameter, r.unit, *r.values, *("" if x is None else x for x in r.ratios),
                 r.note) for r in self.design]  # fmt: skip
        return header, rows

    def ride_table(self) -> tuple[tuple[str, ...], list[tuple[Any, ...]]]:
        """``ride.csv``: worst-case floor accelerations per coach, track, load and speed."""
        rows = [(n, t, ld, float(v), *map(float, wc[i]))
                for (n, t, ld), wc in self.floor.items() for i, v in enumerate(self.speeds)]  # fmt: skip
        return ("coach", "track", "load", "speed_m_s", *[f"{n}_m_s2" for n in ACCEL_NAMES]), rows

    # ------------------------------------------------------------------ figures
    def plot_forces(self, track: str) -> Any:
        """Worst-wheelset F_vL/F_st and F_a/F_st over speed, both loads, every coach (log scale)."""
        import matplotlib.pyplot as plt

        fig, axes = plt.subplots(2, 2, figsize=(12, 8), constrained_layout=True)
        for r, load in enumerate(LOADS):
            for c, (q, lab) in enumerate(
                (("F_vL", "vertical F_vL/F_st [-]"), ("F_a", "axial F_a/F_st [-]"))
            ):
                ax = axes[r, c]
                for n in self.coaches:
                    res = self.sweeps[(n, track, load)]
                    ax.plot(self.speeds, res.coach_figure(q) / res.static_axle_load, label=n)
                ax.axvspan(*self.band, color="0.9", zorder=0)
                ax.set_yscale("log")
                _labels(ax, lab, f"{lab.split(' ')[0]} force, {load}, track '{track}'")
        return fig

    def plot_ride(self, track: str) -> Any:
        """Worst of the centre and bogie floor points, lateral and vertical, both loads (log scale:
        an undamped coach's resonance peaks are thousands of times the damped coaches' levels)."""
        import matplotlib.pyplot as plt

        fig, axes = plt.subplots(2, 2, figsize=(12, 8), constrained_layout=True)
        for r, load in enumerate(LOADS):
            for c, ax_name in enumerate(("ay", "az")):
                ax = axes[r, c]
                for n in self.coaches:
                    cols = [j for j, o in enumerate(ACCEL_NAMES) if o.endswith(ax_name)]
                    ax.plot(self.speeds, self.floor[(n, track, load)][:, cols].max(axis=1), label=n)
                ax.set_yscale("log")
                word = "lateral" if ax_name == "ay" else "vertical"
                _labels(
                    ax, f"max floor {ax_name} amplitude [m/s²]", f"floor {word}, {load}, '{track}'"
                )
        return fig


def _labels(ax: Any, ylabel: str, title: str) -> None:
    ax.set_xlabel("speed v [m/s]")
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)


def _unique_names(coaches: Sequence[CoachParams]) -> list[str]:
    names: list[str] = []
    for c in coaches:
        n, i = c.name, 2
        while n in names:
            n, i = f"{c.name} ({i})", i + 1
        names.append(n)
    return names


def check_inputs(
    coaches: Sequence[CoachParams],
    band: tuple[float, float],
    speeds: np.ndarray,
    comfort_track: str | None,
    baseline: int = 0,
) -> None:
    """Raise :class:`~axleopt.errors.InputError` before any work (fields named as the arguments)."""
    if len(coaches) < 2:
        raise InputError("coaches", len(coaches), "a comparison needs at least two coaches")
    if len(coaches) > MAX_COACHES:
        raise InputError("coaches", len(coaches), f"at most {MAX_COACHES} coaches per comparison")
    if not (isinstance(baseline, int) and 0 <= baseline < len(coaches)):
        raise InputError("baseline", baseline, f"must be a coach number 1..{len(coaches)}")
    b0, b1 = band
    if not (np.isfinite(b0) and np.isfinite(b1) and speeds.min() <= b0 < b1 <= speeds.max()):
        raise InputError("band", f"{b0:g}:{b1:g}", f"must lie inside the comparison's speed range "
                         f"{speeds.min():g}-{speeds.max():g} m/s")  # fmt: skip
    if not ((speeds >= b0) & (speeds <= b1)).any():
        raise InputError("band", band, "contains none of the comparison's speeds")
    if comfort_track is not None:
        from .spectra import spectrum_preset

        try:
            spectrum_preset(comfort_track)
        except InputError as e:
            raise InputError("comfort_track", comfort_track, e.rule) from None


def compare_coaches(
    coaches: Sequence[CoachParams],
    band: tuple[float, float] = DEFAULT_BAND,
    speeds: np.ndarray | None = None,
    tracks: Sequence[HarmonicTrack] | None = None,
    comfort_track: str | None = None,
    comfort_speeds: Sequence[float] = COMFORT_SPEEDS,
    stability: bool = True,
    conicity: float | None = None,
    baseline: int = 0,
    notes: DesignNotes | None = None,
    progress: Callable[[str], None] | None = None,
) -> ComparisonResult:
    """Compute the comparison of two or more coaches (see the module docstring and :func:`compare`)."""
    from .response import check_speeds

    say = progress or (lambda s: None)
    speeds = check_speeds(speed_grid(*SPEED_RANGE) if speeds is None else speeds)
    check_inputs(coaches, band, speeds, comfort_track, baseline)
    if conicity is not None:
        from .stability.model import check_conicity

        conicity = check_conicity(conicity)
    tracks = (
        list(tracks)
        if tracks is not None
        else [HarmonicTrack.seed(), HarmonicTrack.seed_physical()]
    )
    names = _unique_names(coaches)
    static = {n: c.static_deflection() for n, c in zip(names, coaches, strict=True)}
    res = ComparisonResult(names, tuple(band), speeds, tracks, [], {}, [], static,
                           params=list(coaches), baseline=names[baseline], notes=notes)  # fmt: skip
    modal: dict[str, list] = {load: [] for load in LOADS}
    mass: dict[str, np.ndarray] = {}
    for ci, (name, coach) in enumerate(zip(names, coaches, strict=True)):
        say(f"comparing: coach {ci + 1}/{len(names)} '{name}' ({speeds.size} speeds, "
            f"{len(tracks)} tracks, {len(LOADS)} loads)")  # fmt: skip
        res.modes[name] = {}
        for load in LOADS:
            model = CoachModel(coach, load)
            mres = modal_analysis(model.nominal)
            modal[load].append(mres)
            if ci == baseline:
                mass[load] = np.diag(model.nominal.M)
            res.modes[name][load] = [ModeEntry(m.frequency_hz, m.damping_ratio, m.dominant_dof,
                                               m.name) for m in mres.modes]  # fmt: skip
            for track in tracks:
                key = (name, track.name, load)
                sw = res.sweeps[key] = axle_forces(coach, track, speeds, load, model=model)
                for q in QUANTITIES + ("vertical_ratio",):
                    y = sw.coach_figure(q) / (1.0 if q == "vertical_ratio" else sw.static_axle_load)
                    vb, pb = band_peak(speeds, y, band)
                    vo, po = band_peak(speeds, y)
                    quantity = q if q == "vertical_ratio" else f"{q}/F_st"
                    res.peaks.append(PeakRow(name, track.name, load, quantity, pb, vb, po, vo))
                wc = res.floor[key] = harmonic_sweep(
                    model.nominal, track, speeds, ACCEL_NAMES
                ).worst_case
                for j, n in enumerate(ACCEL_NAMES):
                    sp, val = band_peak(speeds, wc[:, j])
                    res.ride.append(RideRow(name, track.name, load, n, val, sp))
    if comfort_track is not None:
        say(f"comparing: ride comfort on '{comfort_track}' at {len(comfort_speeds)} speeds")
        res.comfort = _comfort(names, coaches, comfort_track, comfort_speeds)
    if stability:
        say("comparing: running stability (critical speeds, root loci)")
        from .stability.comparison import stability_comparison

        res.stability = stability_comparison(names, coaches, conicity)
    res.design = design_rows(names, coaches, baseline, notes)
    res.worse = worse_ranges(speeds, _curves(res), names, names[baseline])
    res.mode_matches = [m for load in LOADS
                        for m in match_modes(load, modal[load], baseline, mass[load])]  # fmt: skip
    return res


#: Quantities of the "worse than the baseline" ranges: force ratios [-] and the worst floor point's
#: lateral / vertical acceleration [m/s²].
WORSE_QUANTITIES: tuple[str, ...] = ("F_vL/F_st", "F_vR/F_st", "F_a/F_st", "floor.ay", "floor.az")


def _curves(res: ComparisonResult) -> dict[tuple[str, str, str, str], np.ndarray]:
    """(coach, track, load, quantity) -> values over speed, :data:`WORSE_QUANTITIES`."""
    out = {}
    for (name, track, load), sw in res.sweeps.items():
        for q in QUANTITIES:
            out[(name, track, load, f"{q}/F_st")] = sw.coach_figure(q) / sw.static_axle_load
        wc = res.floor[(name, track, load)]
        for axis in ("ay", "az"):
            cols = [j for j, o in enumerate(ACCEL_NAMES) if o.endswith(axis)]
            out[(name, track, load, f"floor.{axis}")] = wc[:, cols].max(axis=1)
    return out


def _comfort(names: list[str], coaches: Sequence[CoachParams], track: str,
             speeds: Sequence[float]) -> list[ComfortRow]:  # fmt: skip
    from .comfort import ride_indices
    from .spectra import spectrum_preset

    sp = spectrum_preset(track)
    rows = []
    for name, coach in zip(names, coaches, strict=True):
        for load in LOADS:
            rc = ride_indices(CoachModel(coach, load).nominal, sp, speeds)
            for i, v in enumerate(rc.speeds):
                vals = [json_number(float(rc.worst(q)[i])) for q in COMFORT_COLUMNS]
                rows.append(ComfortRow(name, sp.name, load, float(v), *vals))
    return rows


def _template_env() -> Any:
    import jinja2

    return jinja2.Environment(
        loader=jinja2.PackageLoader("axleopt", "templates"),
        autoescape=jinja2.select_autoescape(enabled_extensions=("html", "html.j2")),
        undefined=jinja2.StrictUndefined,
    )


def _is_comparison(folder: Path) -> bool:
    """An axleopt comparison folder (its manifest, or a comparison.json written before manifests)."""
    if manifest_generator(folder) == GENERATOR:
        return True
    try:
        doc = json.loads((folder / "comparison.json").read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return False
    return isinstance(doc, dict) and {"coaches", "peaks"} <= set(doc)


def check_out(out: str | Path) -> Path:
    """Check a comparison's output folder before any work: new, empty or an older comparison."""
    return check_output_folder(out, _is_comparison, f"an {GENERATOR} output")


def write_comparison(
    result: ComparisonResult,
    out: str | Path,
    figures: bool = True,
    analysis: bool = True,
    progress: Callable[[str], None] | None = None,
) -> ComparisonResult:
    """Write a comparison into the folder ``out`` (built aside, renamed into place; new, empty or
    an older comparison): CSV tables, figures, ``comparison.json``, the analysis reports of
    :func:`axleopt.report.write_report` (one per load, with ``figures``) and ``index.html``."""
    say = progress or (lambda s: None)
    files = result.files
    with output_folder(out, GENERATOR, legacy=_is_comparison) as tmp:
        write_csv(tmp / "peaks.csv", [f.name for f in fields(PeakRow)],
                  [tuple(asdict(r).values()) for r in result.peaks])  # fmt: skip
        write_csv(tmp / "forces.csv", *result.force_table())
        write_csv(tmp / "ride.csv", *result.ride_table())
        write_csv(tmp / "modes.csv", *result.mode_table())
        write_csv(tmp / "static_deflection.csv", ("coach", "full_load_static_deflection_m"),
                  list(result.static_deflection_m.items()))  # fmt: skip
        write_csv(tmp / "design.csv", *result.design_table())
        write_csv(tmp / "worse.csv", *result.worse_table())
        files += ["peaks.csv", "forces.csv", "ride.csv", "modes.csv", "static_deflection.csv",
                  "design.csv", "worse.csv"]  # fmt: skip
        force_figs, ride_figs = [], []
        if figures:
            say(f"comparing: figures ({2 * len(result.tracks)}, PNG and SVG)")
            for track in result.tracks:
                force_figs.append(_save(result.plot_forces(track.name), tmp, f"forces_{track.name}",
                                        f"Axle forces, track '{track.name}'", files))  # fmt: skip
                ride_figs.append(_save(result.plot_ride(track.name), tmp, f"ride_{track.name}",
                                       "Floor accelerations (worst of centre and bogie points), "
                                       f"track '{track.name}'", files))  # fmt: skip
        stab = _write_stability(result, tmp, files, figures)
        if result.comfort:
            write_csv(tmp / "comfort.csv", [f.name for f in fields(ComfortRow)],
                      [["inf" if x is None else x for x in asdict(r).values()] for r in result.comfort])  # fmt: skip
            files.append("comfort.csv")
        atomic_write_text(tmp / "comparison.json", json.dumps(result.to_dict(), indent=1))
        files.append("comparison.json")
        if analysis and figures:
            say(f"comparing: analysis reports, {' and '.join(LOADS)} (modes, Bode plots, shapes)")
        links = _analysis_reports(result, tmp, files) if analysis and figures else []
        sections = [_write_section(sec, tmp, files, figures) for sec in result.sections]
        html = _template_env().get_template("compare.html.j2").render(
            coaches=result.coaches, band=result.band, peaks=result.peaks, force_figs=force_figs,
            ride_figs=ride_figs, static=result.static_deflection_m, loads=LOADS, modes=result.modes,
            nmodes=len(result.mode_table()[1]) // len(LOADS), ride=result.ride, files=files,
            analysis=links, comfort=result.comfort, headline=result.headline(),
            headline_track=result.tracks[0].name, grid_step=float(np.median(np.diff(result.speeds))),
            speed_range=(float(result.speeds.min()), float(result.speeds.max())), stability=stab,
            baseline=result.baseline, headline_rows=result.headline_rows(), design=result.design,
            notes=result.notes, worse=summarise_worse(result.worse, collapse=result.undamped_coaches),
            mode_matches=result.mode_matches, infinite=result.infinite_coaches,
            undamped=result.undamped_coaches,
            quantity_text=QUANTITY_TEXT, inf=float("inf"), sections=sections,
        )  # fmt: skip
        atomic_write_text(tmp / "index.html", html)
        files.append("index.html")
    return result


def _write_stability(
    result: ComparisonResult, folder: Path, files: list[str], figures: bool
) -> dict[str, Any] | None:
    """The stability section's files (``stability.csv``, ``critical_speed_conicity.csv``, the
    root-loci figure) and its template context."""
    st = result.stability
    if st is None:
        return None
    from .stability.comparison import CSV_COLUMNS

    write_csv(folder / "stability.csv", CSV_COLUMNS, st.rows())
    head, rows = st.sweep_table()
    write_csv(folder / "critical_speed_conicity.csv", head, rows)
    files += ["stability.csv", "critical_speed_conicity.csv"]
    fig = None
    if figures:
        fig = _save(st.plot_loci(), folder, "root_loci", "Root loci of every coach", files)
    lowest: dict[str, tuple[float | None, str]] = {}  # coach -> (lowest v_cr over loads, load)
    for name, load, _, v_cr, *_ in st.rows():
        if name not in lowest or (v_cr is not None and (lowest[name][0] is None
                                                        or v_cr < lowest[name][0])):  # fmt: skip
            lowest[name] = (v_cr, load)
    return {"rows": st.rows(), "sweep_head": head[1:], "sweep": rows, "figure": fig,
            "lowest": lowest, "conicities": sorted({r[2] for r in st.rows()}),
            "step": st.scan_step_m_s, "range": (float(st.speeds[0]), float(st.speeds[-1]))}  # fmt: skip


def _write_section(
    sec: PageSection, folder: Path, files: list[str], figures: bool
) -> dict[str, Any]:
    """Write one :class:`PageSection`'s table, JSON and figures; its entry of the HTML page."""
    write_csv(folder / f"{sec.key}.csv", sec.header, sec.rows)
    files.append(f"{sec.key}.csv")
    if sec.data is not None:
        atomic_write_text(folder / f"{sec.key}.json", json.dumps(sec.data, indent=1))
        files.append(f"{sec.key}.json")
    figs = (
        [_save(make(), folder, stem, title, files) for stem, title, make in sec.figures]
        if figures
        else []
    )
    return {"title": sec.title, "text": sec.text, "header": sec.header, "rows": sec.rows,
            "csv": f"{sec.key}.csv", "figures": figs}  # fmt: skip


def _save(fig: Any, folder: Path, stem: str, title: str, files: list[str]) -> dict[str, str]:
    """Save a figure as PNG and SVG, close it, and return its entry of the HTML page."""
    import matplotlib.pyplot as plt

    for ext in ("png", "svg"):
        save_figure(fig, folder / f"{stem}.{ext}", dpi=110)
        files.append(f"{stem}.{ext}")
    plt.close(fig)
    return {"title": title, "png": f"{stem}.png", "svg": f"{stem}.svg"}


def _analysis_reports(
    result: ComparisonResult, folder: Path, files: list[str]
) -> list[tuple[str, str]]:
    """The analysis report of every coach overlaid, one per load case (mode shapes of the five
    lowest modes)."""
    from .report import write_report

    links = []
    items = list(zip(result.coaches, result.params, strict=True))
    for load in LOADS:
        rep = write_report(
            folder / f"analysis_{load}", items, load=load, companions=False, mode_shapes=5,
            title=f"Coach comparison: analysis, {load} coach",
        )  # fmt: skip
        links.append((load, f"analysis_{load}/{rep.html.name}"))
        files.append(f"analysis_{load}/{rep.html.name}")
    return links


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


from ._callable import make_callable  # noqa: E402

make_callable(
    __name__, compare
)  # axleopt.compare(coaches, out) is compare(); see axleopt._callable
