"""The 2D-vs-3D report of a sweep (``railvti compare DIR``).

The paper's section "Comparison between 2D and 3D results", point by point: for
every case the sweep ran with both models (same profile, speed and varied
values), each compared quantity (:func:`railvti.paper_case.case_figures`) in 2D and
in 3D and their ratio; per speed the DAF envelopes; and the paper's findings,
each next to what the sweep measured and whether it agrees. The verdicts are
computed from the sweep's numbers; the paper's values are shown, never used.

With all four vehicle/track pairs (``railvti envelope --pairs all``) each 3D-2D
difference ``d = f(3d) - f(2d)`` is split into a vehicle part and a track part,
each the mean of its two paths::

    vehicle = ((f(3d-on-2d) - f(2d)) + (f(3d) - f(2d-on-3d))) / 2
    track   = ((f(2d-on-3d) - f(2d)) + (f(3d) - f(3d-on-2d))) / 2

so that ``vehicle + track = d`` exactly, whatever the interaction.
"""

from __future__ import annotations

import base64
import html
import json
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .choices import MODEL_PAIRS
from .errors import RailvtiError
from .output.tables import figure_text
from .paper_case import CONTACT_FREQUENCY, PAPER_BOGIE_FREQUENCY_HZ

__all__ = [
    "SweepCases",
    "load_sweep_cases",
    "compare_sweep",
    "vehicle_track_split",
    "ReportError",
    "PAPER_RAIL_ACCELERATION",
    "DAF_AGREEMENT",
]

#: peak rail acceleration (m/s^2) at 200 and 360 km/h read off the paper's Figs. 15-16
PAPER_RAIL_ACCELERATION = {"2d": (167.0, 306.0), "3d": (117.0, 314.0)}

#: the figures that are amplitudes and those that are frequencies (keys of case_figures)
_SLEEPER = "contact force at sleeper passing, leading wheelset, amplitude (kN)"
_BOGIE_F = "bogie dominant frequency (Hz)"
_RESOLUTION = "spectral resolution 1/T (Hz)"
_CONTACT_DAF = "contact-force DAF, all wheels"
_PAD_DAF = "railpad DAF, monitored pads"
_FREQUENCIES = (CONTACT_FREQUENCY, _BOGIE_F)

#: a dominant frequency counts only from records that resolve it this finely (Hz)
FREQUENCY_RESOLVED_HZ = 0.5

#: our reading of the paper's "sufficient accuracy" of the 2D dynamic increments: the
#: DAF envelopes within 10 % of the 3D ones (a judgement, stated in the report)
DAF_AGREEMENT = 0.10


class ReportError(RailvtiError):
    """A folder that is not a sweep with the cases a comparison needs."""


@dataclass
class SweepCases:
    """The completed cases of a sweep folder.

    Attributes
    ----------
    folder : Path
    records : list of dict
        Per case: ``model``, ``profile``, ``speed_kmh``, ``varied`` (dict) and
        ``figures`` (:func:`railvti.paper_case.case_figures`).
    """

    folder: Path
    records: list = field(default_factory=list)

    @property
    def pairs(self) -> list[str]:
        """The pairs found, in :data:`railvti.sweep.PAIRS` order."""
        found = {r["pair"] for r in self.records}
        return [m for m in MODEL_PAIRS if m in found]

    def table(self, pair: str) -> dict[tuple, dict]:
        """``{(profile, speed, varied): figures}`` of one vehicle/track pair."""
        return {_point(r): r["figures"] for r in self.records if r["pair"] == pair}


def _point(r: dict) -> tuple:
    return r["profile"], float(r["speed_kmh"]), json.dumps(r["varied"], sort_keys=True)


def load_sweep_cases(folder: str | Path) -> SweepCases:
    """Read the sweep's complete cases: the ``ok`` rows of ``cases.csv`` whose folder
    holds the same digest (a folder of an earlier study is not this sweep's)."""
    import csv

    from .sweep import CASE_FILE, CaseStatus

    folder = Path(folder)
    if not (folder / "sweep.json").is_file() or not (folder / "cases.csv").is_file():
        raise ReportError(
            f"{folder}: not a sweep folder (no sweep.json and cases.csv); run "
            "railvti envelope --out DIR first"
        )
    out = SweepCases(folder)
    with open(folder / "cases.csv", newline="") as fh:
        rows = [r for r in csv.DictReader(fh) if r["status"] == CaseStatus.OK.value]
    for row in rows:
        try:
            meta = json.loads((folder / "cases" / row["case"] / CASE_FILE).read_text())
        except (OSError, ValueError) as exc:
            raise ReportError(
                f"{folder}: case {row['case']}: cannot read its {CASE_FILE} "
                f"({exc}); run the sweep again to complete it"
            ) from exc
        if meta.get("digest") != row["digest"]:
            raise ReportError(
                f"{folder}: case {row['case']}: its folder holds another run "
                "than cases.csv; run the sweep again"
            )
        if "pair" not in meta:
            raise ReportError(
                f"{folder}: case {row['case']}: its {CASE_FILE} has no 'pair' (written by "
                "an older railvti); run the sweep again with --overwrite"
            )
        out.records.append(
            {
                "pair": meta["pair"],
                "profile": row["profile"],
                "speed_kmh": float(row["speed_kmh"]),
                "varied": meta["varied"],
                "figures": {
                    k: (np.nan if v is None else float(v)) for k, v in meta["figures"].items()
                },
            }
        )
    return out


# --------------------------------------------------------------------------- numbers
def _ratio(a: float, b: float) -> float:
    return b / a if a and np.isfinite(a) and np.isfinite(b) else np.nan


def _abs_pct(v: float) -> str:
    return "–" if not np.isfinite(v) else f"{100 * v:.1f} %"


def _matched(cases: SweepCases, a: str, b: str) -> list[tuple[tuple, dict, dict]]:
    ta, tb = cases.table(a), cases.table(b)
    points = sorted(set(ta) & set(tb), key=lambda p: (p[2], p[0], p[1]))
    return [(p, ta[p], tb[p]) for p in points]


def _envelope(table: dict[tuple, dict], key: str) -> dict[tuple, float]:
    """``{(speed, varied): max over profiles}`` of one figure."""
    env: dict[tuple, float] = {}
    for (_profile, v, var), fig in table.items():
        x = fig.get(key, np.nan)
        if np.isfinite(x):
            env[(v, var)] = max(env.get((v, var), -np.inf), x)
    return env


def _rail_key(figures: dict) -> str:
    return next(k for k in figures if k.startswith("rail acceleration"))


# --------------------------------------------------------------------------- blocks
def _tables(matched) -> tuple[dict, dict]:
    """The two models' figures at the matched points only: envelopes over the same
    profiles in both."""
    return {p: fa for p, fa, _ in matched}, {p: fb for p, _, fb in matched}


def _verdict(ok: bool | None) -> str:
    return "–" if ok is None else ("agrees" if ok else "differs")


def _amplitudes_and_frequencies(matched, a: str, b: str) -> str:
    """The finding that amplitudes differ more than frequencies: the median deviation
    of each kind over the matched cases (the bogie's frequency only where the records
    resolve it, the issue's 0.5 Hz)."""
    amplitude_keys = [k for k in matched[0][1] if k not in _FREQUENCIES and k != _RESOLUTION]
    dev = {k: [abs(_ratio(fa[k], fb[k]) - 1) for _, fa, fb in matched] for k in matched[0][1]}
    dev[_BOGIE_F] = [
        d
        for d, (_, fa, fb) in zip(dev[_BOGIE_F], matched)
        if max(fa[_RESOLUTION], fb[_RESOLUTION]) <= FREQUENCY_RESOLVED_HZ
    ]

    def median(keys):
        vals = [x for k in keys for x in dev[k] if np.isfinite(x)]
        return float(np.median(vals)) if vals else np.nan

    m_amp, m_freq = median(amplitude_keys), median(_FREQUENCIES)
    verdict = _verdict(bool(m_freq < m_amp) if np.isfinite(m_amp + m_freq) else None)
    return (
        f"**Amplitudes differ more than frequencies** (paper). Median |{b}/{a} − 1| "
        f"over the matched cases: amplitudes {_abs_pct(m_amp)}, frequencies "
        f"{_abs_pct(m_freq)} (the contact force's dominant frequency in 40–500 Hz, "
        f"and the bogie's in the {len(dev[_BOGIE_F])} cases whose records resolve it within "
        f"{FREQUENCY_RESOLVED_HZ:g} Hz). Verdict: **{verdict}**."
    )


def _sleeper_passing(matched, a: str, b: str) -> str | None:
    """The finding that the sleeper-passing peak is stronger in 2D, on the cases where
    both runs have it; None where none has."""
    sp = [
        (fa[_SLEEPER], fb[_SLEEPER])
        for _, fa, fb in matched
        if np.isfinite(fa[_SLEEPER]) and np.isfinite(fb[_SLEEPER])
    ]
    if not sp:
        return None
    stronger = sum(x > y for x, y in sp)
    r = float(np.mean([y / x for x, y in sp]))
    return (
        f"**The sleeper-passing peak is stronger in 2D** (paper). The leading "
        f"wheelset's contact-force amplitude at V/spacing is larger in {a} in "
        f"{stronger} of {len(sp)} cases; mean {b}/{a} ratio {r:.3f}. Verdict (on "
        f"the mean): **{_verdict(bool(r < 1))}**."
    )


def _bogie_at_300(matched, a: str, b: str) -> str | None:
    """The bogie's dominant frequency at the paper's 300 km/h (on D11 if run) beside
    the paper's; None without a case at 300 km/h."""
    at300 = [(p, fa, fb) for p, fa, fb in matched if p[1] == 300.0]
    if not at300:
        return None
    p, fa, fb = next((m for m in at300 if m[0][0] == "D11"), at300[0])
    res = max(fa[_RESOLUTION], fb[_RESOLUTION])
    return (
        f"**Bogie dominant frequency at 300 km/h**: paper {PAPER_BOGIE_FREQUENCY_HZ['2d']} "
        f"Hz (2D) and {PAPER_BOGIE_FREQUENCY_HZ['3d']} Hz (3D). This sweep ({p[0]}): "
        f"{figure_text(fa[_BOGIE_F], 3)} Hz ({a}) and {figure_text(fb[_BOGIE_F], 3)} Hz "
        f"({b}), read from records with a resolution 1/T = {figure_text(res, 2)} Hz: "
        "differences below it are not resolved (`railvti paper` runs a long 2D track for "
        "this figure)."
    )


def _daf_accuracy(matched) -> str:
    """The finding that the 2D model predicts the dynamic increments well enough: the
    largest difference of the DAF envelopes against :data:`DAF_AGREEMENT`."""
    ta, tb = _tables(matched)
    worst = {}
    for key in (_CONTACT_DAF, _PAD_DAF):
        ea, eb = _envelope(ta, key), _envelope(tb, key)
        d = [abs(eb[s] / ea[s] - 1) for s in ea if s in eb]
        worst[key] = max(d) if d else np.nan
    w = list(worst.values())
    ok = None if not all(np.isfinite(w)) else max(w) <= DAF_AGREEMENT
    return (
        f"**The 2D model predicts the dynamic increments with sufficient accuracy** "
        f"(paper). Largest difference of the DAF envelopes over the speeds: contact "
        f"force {_abs_pct(worst[_CONTACT_DAF])}, railpad force "
        f"{_abs_pct(worst[_PAD_DAF])}. Taking 'sufficient' as within "
        f"{100 * DAF_AGREEMENT:.0f} % (our reading): **{_verdict(ok)}**."
    )


def _rail_acceleration_peaks(matched, a: str, b: str) -> str:
    """Each model's peak rail acceleration at its lowest and highest speed beside the
    paper's (Figs. 15-16)."""
    ta, tb = _tables(matched)
    key = _rail_key(matched[0][1])
    parts = []
    for m in (a, b):
        env = _envelope(ta if m == a else tb, key)
        speeds = sorted({s[0] for s in env})
        lo = max((v for s, v in env.items() if s[0] == speeds[0]), default=np.nan)
        hi = max((v for s, v in env.items() if s[0] == speeds[-1]), default=np.nan)
        paper = PAPER_RAIL_ACCELERATION.get(m)
        ref = f"; paper {paper[0]:g} → {paper[1]:g} m/s² (200 → 360 km/h)" if paper else ""
        parts.append(
            f"{m}: {figure_text(lo)} → {figure_text(hi)} m/s² "
            f"({speeds[0]:g} → {speeds[-1]:g} km/h){ref}"
        )
    return (
        "**Peak rail acceleration** (Figs. 15–16), max over the profiles: " + "; ".join(parts) + "."
    )


def _findings(matched, a: str, b: str) -> list[str]:
    """The paper's findings, each beside what the matched cases measured and whether
    it agrees; a finding the sweep has no case for is left out."""
    items = (
        _amplitudes_and_frequencies(matched, a, b),
        _sleeper_passing(matched, a, b),
        _bogie_at_300(matched, a, b),
        _daf_accuracy(matched),
        _rail_acceleration_peaks(matched, a, b),
    )
    return [x for x in items if x is not None]


def _envelope_rows(matched, a: str, b: str) -> tuple[list, list]:
    ta, tb = _tables(matched)
    key = _rail_key(next(iter(ta.values())))
    cols = [(_CONTACT_DAF, "contact DAF"), (_PAD_DAF, "railpad DAF"), (key, "rail acc. (m/s²)")]
    envs = {k: (_envelope(ta, k), _envelope(tb, k)) for k, _ in cols}
    header = ["speed (km/h)"]
    for _, name in cols:
        header += [f"{name} {a}", f"{name} {b}", f"{b}/{a}"]
    points = sorted(
        set(envs[_CONTACT_DAF][0]) | set(envs[_CONTACT_DAF][1]), key=lambda s: (s[1], s[0])
    )
    rows = []
    for s in points:
        row = [_with_varied(f"{s[0]:g}", s[1])]
        for k, _ in cols:
            x, y = envs[k][0].get(s, np.nan), envs[k][1].get(s, np.nan)
            row += [figure_text(x), figure_text(y), figure_text(_ratio(x, y))]
        rows.append(row)
    return header, rows


def _with_varied(head: str, varied_json: str) -> str:
    """``head`` followed by the point's varied values (``name=value, ...``), if any."""
    from .sweep import varied_label

    varied = json.loads(varied_json)
    if not varied:
        return head
    return f"{head} " + ", ".join(varied_label(k, v) for k, v in varied.items())


def vehicle_track_split(cases: SweepCases) -> dict[str, dict[str, float]]:
    """Each compared quantity's 3D-2D difference split into a vehicle and a track part.

    Means over the cases run with all four pairs (same profile, speed and varied
    values); each part is the mean of its two paths (module docstring), so that
    ``vehicle + track == total``.

    Returns
    -------
    dict
        ``{quantity: {"2d", "3d", "total", "vehicle", "track"}}`` (the quantity's
        unit); quantities undefined in some case are left out.
    """
    pairs = ("2d", "3d", "3d-on-2d", "2d-on-3d")
    tables = {m: cases.table(m) for m in pairs}
    points = sorted(set.intersection(*(set(t) for t in tables.values())))
    if not points:
        raise ReportError(
            f"{cases.folder}: no case was run with all four pairs "
            f"({', '.join(pairs)}); run railvti envelope --pairs all"
        )
    out = {}
    for k in tables["2d"][points[0]]:
        if k == _RESOLUTION:
            continue
        f = {m: np.array([tables[m][p][k] for p in points]) for m in pairs}
        ok = np.all([np.isfinite(v) for v in f.values()], axis=0)
        if not ok.any():
            continue
        f = {m: v[ok] for m, v in f.items()}
        vehicle = 0.5 * ((f["3d-on-2d"] - f["2d"]) + (f["3d"] - f["2d-on-3d"]))
        track = 0.5 * ((f["2d-on-3d"] - f["2d"]) + (f["3d"] - f["3d-on-2d"]))
        out[k] = {
            "2d": f["2d"].mean(),
            "3d": f["3d"].mean(),
            "total": (f["3d"] - f["2d"]).mean(),
            "vehicle": vehicle.mean(),
            "track": track.mean(),
        }
    return out


def _split_rows(cases: SweepCases) -> tuple[list, list]:
    header = ["quantity", "2d", "3d", "3d − 2d", "vehicle part", "track part", "vehicle share"]
    rows = []
    for k, d in vehicle_track_split(cases).items():
        v, tr = abs(d["vehicle"]), abs(d["track"])
        share = v / (v + tr) if v + tr > 0 else np.nan
        rows.append(
            [
                k,
                figure_text(d["2d"]),
                figure_text(d["3d"]),
                figure_text(d["total"]),
                figure_text(d["vehicle"]),
                figure_text(d["track"]),
                "–" if not np.isfinite(share) else f"{100 * share:.0f} %",
            ]
        )
    return header, rows


def _ratio_figure(matched, a: str, b: str, out: Path) -> Path:
    from .output.plots import plot_ratios

    key = _rail_key(matched[0][1])
    panels = []
    for k, title in (
        (_CONTACT_DAF, "contact-force DAF"),
        (_PAD_DAF, "railpad DAF"),
        (key, "peak rail acceleration"),
    ):
        lines: dict[str, list] = {}
        for p, fa, fb in matched:
            label = _with_varied(p[0], p[2])
            lines.setdefault(label, []).append((p[1], _ratio(fa[k], fb[k])))
        panels.append((title, {lab: tuple(zip(*sorted(pts))) for lab, pts in lines.items()}))
    return plot_ratios(panels, f"{b} / {a}", out / "report_ratios.png")


# --------------------------------------------------------------------------- render
def _md(blocks: Sequence[tuple]) -> str:
    lines = []
    for kind, *args in blocks:
        if kind == "h":
            lines += ["#" * args[0] + " " + args[1], ""]
        elif kind == "p":
            lines += [args[0], ""]
        elif kind == "ul":
            lines += [f"- {x}" for x in args[0]] + [""]
        elif kind == "table":
            header, rows = args
            lines += ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
            lines += ["| " + " | ".join(r) + " |" for r in rows] + [""]
        elif kind == "img":
            lines += [f"![{args[1]}]({args[0].name})", ""]
    return "\n".join(lines)


def _inline(text: str) -> str:
    """Markdown's ``**bold**`` and backticks to HTML, the rest escaped."""
    parts = html.escape(text).split("**")
    out = "".join(f"<b>{p}</b>" if i % 2 else p for i, p in enumerate(parts))
    code = out.split("`")
    return "".join(f"<code>{p}</code>" if i % 2 else p for i, p in enumerate(code))


def _html(blocks: Sequence[tuple], title: str) -> str:
    body = []
    for kind, *args in blocks:
        if kind == "h":
            body.append(f"<h{args[0]}>{_inline(args[1])}</h{args[0]}>")
        elif kind == "p":
            body.append(f"<p>{_inline(args[0])}</p>")
        elif kind == "ul":
            body.append("<ul>" + "".join(f"<li>{_inline(x)}</li>" for x in args[0]) + "</ul>")
        elif kind == "table":
            header, rows = args
            head = "".join(f"<th>{html.escape(h)}</th>" for h in header)
            trs = "".join(
                "<tr>" + "".join(f"<td>{html.escape(c)}</td>" for c in r) + "</tr>" for r in rows
            )
            body.append(f"<table><thead><tr>{head}</tr></thead><tbody>{trs}</tbody></table>")
        elif kind == "img":
            data = base64.b64encode(args[0].read_bytes()).decode()
            body.append(
                f'<figure><img alt="{html.escape(args[1])}" '
                f'src="data:image/png;base64,{data}"></figure>'
            )
    style = (
        "body{font-family:sans-serif;max-width:70em;margin:2em auto;line-height:1.4}"
        "table{border-collapse:collapse;margin:1em 0;font-size:90%}"
        "td,th{border:1px solid #bbb;padding:2px 6px;text-align:right}"
        "td:first-child,th:first-child{text-align:left}img{max-width:100%}"
    )
    return (
        f"<!DOCTYPE html>\n<html><head><meta charset='utf-8'><title>{html.escape(title)}"
        f"</title><style>{style}</style></head><body>\n" + "\n".join(body) + "\n</body></html>\n"
    )


def _matched_pairs(cases: SweepCases, a: str, b: str) -> list[tuple[tuple, dict, dict]]:
    """The points run with both pairs (:func:`_matched`); refused where a pair has no
    complete case or the two have no point in common."""
    for m in (a, b):
        if m not in cases.pairs:
            raise ReportError(
                f"{cases.folder}: no complete case of pair {m!r} (pairs found: "
                f"{', '.join(cases.pairs) or 'none'}); run railvti envelope "
                f"--pairs {a} {b} --out {cases.folder}"
            )
    matched = _matched(cases, a, b)
    if not matched:
        raise ReportError(f"{cases.folder}: no profile and speed was run with both {a} and {b}")
    return matched


def _summary_blocks(cases: SweepCases, matched, a: str, b: str, title: str) -> list[tuple]:
    """The report's heading, what the sweep holds, the paper's findings and the DAF
    envelopes per speed."""
    sweep = json.loads((cases.folder / "sweep.json").read_text())
    stand_in = (
        []
        if (a, b) == ("2d", "3d")
        else [
            (
                "p",
                f"The paper compares its 2D model with its 3D model; here {a} takes the "
                f"place of 2D and {b} that of 3D.",
            )
        ]
    )
    return [
        ("h", 1, title),
        (
            "p",
            f"Sweep `{cases.folder}` (code {sweep.get('code_version', '?')}): pairs "
            f"{', '.join(cases.pairs)}; {len(cases.records)} complete cases. Ratios are "
            f"{b}/{a}. Statistics after each run's lead-in; on two rails the wheelset's "
            "force and the pad force are the means over the rails.",
        ),
        ("h", 2, "The paper's findings against this sweep"),
        *stand_in,
        ("ul", _findings(matched, a, b)),
        ("h", 2, "DAF envelopes and rail acceleration per speed (max over the profiles)"),
        ("table", *_envelope_rows(matched, a, b)),
    ]


def _figure_blocks(cases: SweepCases, matched, a: str, b: str) -> tuple[list[Path], list[tuple]]:
    """Draw ``report_ratios.png``; returns it and the blocks that show it and the
    sweep's own figures (those it wrote)."""
    folder = cases.folder
    ratios = _ratio_figure(matched, a, b, folder)
    blocks: list[tuple] = [("img", ratios, f"{b}/{a} ratios against speed")]
    for name in ("envelope_models.png", "rail_acceleration_models.png"):
        if (folder / name).exists():
            blocks.append(("img", folder / name, name))
    return [ratios], blocks


def _split_blocks(cases: SweepCases) -> list[tuple]:
    """The vehicle and track parts of each difference (:func:`vehicle_track_split`), if
    the sweep ran all four pairs."""
    if not {"2d", "3d", "3d-on-2d", "2d-on-3d"} <= set(cases.pairs):
        return []
    return [
        ("h", 2, "What comes from the vehicle and what from the track"),
        (
            "p",
            "Means over the cases run with all four pairs. Each part is the "
            "mean of its two paths (vehicle: 2d → 3d-on-2d and 2d-on-3d → 3d; "
            "track: 2d → 2d-on-3d and 3d-on-2d → 3d), so the parts add up to "
            "3d − 2d. Vehicle share = |vehicle| / (|vehicle| + |track|).",
        ),
        ("table", *_split_rows(cases)),
    ]


def _point_blocks(matched, a: str, b: str) -> list[tuple]:
    """One table per compared quantity: its value with both pairs and their ratio at
    every matched point."""
    blocks: list[tuple] = [("h", 2, "Point by point")]
    for k in matched[0][1]:
        if k == _RESOLUTION:
            continue
        rows = [
            [
                _with_varied(p[0], p[2]),
                f"{p[1]:g}",
                figure_text(fa[k]),
                figure_text(fb[k]),
                figure_text(_ratio(fa[k], fb[k])),
            ]
            for p, fa, fb in matched
        ]
        blocks += [("h", 3, k), ("table", ["profile", "speed (km/h)", a, b, f"{b}/{a}"], rows)]
    return blocks


def compare_sweep(
    folder: str | Path, *, a: str = "2d", b: str = "3d", plots: bool = True
) -> list[Path]:
    """Write ``report.md`` and ``report.html`` (figures embedded) into a sweep folder.

    Parameters
    ----------
    folder : path
        A folder written by :func:`railvti.sweep.run_sweep` with cases of both
        models.
    a, b : str
        The compared pairs (:data:`railvti.sweep.PAIRS`); ratios are ``b / a``.
    plots : bool
        Draw ``report_ratios.png`` and embed the sweep's figures.

    Returns
    -------
    list of Path
        ``report.md``, ``report.html`` (and ``report_ratios.png``).

    Raises
    ------
    ReportError
        Not a sweep folder, or no case run with both models.
    """
    if a == b:
        raise ReportError(f"compare: the two pairs must differ, got {a!r} twice")
    cases = load_sweep_cases(folder)
    matched = _matched_pairs(cases, a, b)
    title = f"{b.upper()} against {a.upper()}: {len(matched)} matched cases"
    blocks = _summary_blocks(cases, matched, a, b, title)
    paths: list[Path] = []
    if plots:
        paths, figures = _figure_blocks(cases, matched, a, b)
        blocks += figures
    blocks += _split_blocks(cases) + _point_blocks(matched, a, b)
    md, page = cases.folder / "report.md", cases.folder / "report.html"
    md.write_text(_md(blocks))
    page.write_text(_html(blocks, title))
    return [md, page, *paths]
