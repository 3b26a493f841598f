"""The progress report of one child: one HTML page with its figures embedded, or a PDF.

``naomi report --child ID [--from DATE] -o report.html`` (or ``.pdf``) and the
``report/<child>`` queryable. The page shows, over the child's sessions (all, or those
from a date on):

* the sessions over time: minutes in view and moving, movements performed;
* active range of motion per arm over the sessions, both arms side by side (a
  difference between the arms matters in hemiplegia), with how reliable each value is;
* the copy-me game's scores over the sessions and per movement;
* the movements the child taught and the ones the robot showed;
* what the measures mean and do not mean (they are camera estimates).

A child with no session yet, or one, still gets a clear page. Figures are drawn with
matplotlib (the ``plot`` extra, Agg canvas, no pyplot) and embedded as PNG ``data:``
URIs, so the page is one self-contained file that opens offline. A PDF is printed from
the page by a headless Chromium (Debian's ``chromium``; nothing is fetched).
"""

from __future__ import annotations

import base64
import datetime as _dt
import html
import io
import os
import shutil
import subprocess
import tempfile
import time
from collections import defaultdict
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from adapters.base import NaomiError, import_optional
from adapters.messages import SessionSummary
from app import measures
from app.store import ChildRecord, Store
from fsm.commands import display_name
from models import copying, rom

#: Colours of the two arms in every figure (colour-blind safe: orange / blue).
ARM_COLOURS = {"left": "#d55e00", "right": "#0072b2"}
#: Typical full active range in adults, for orientation only (AAOS, in degrees).
TYPICAL_DEG = {"shoulder_flexion": 180.0, "shoulder_abduction": 180.0,
               "elbow_flexion": 150.0, "elbow_extension": 0.0}
#: Marker fill by reliability grade: full, half, hollow.
_FILL = {"good": "full", "fair": "left", "poor": "none"}


@dataclass
class SessionRow:
    """One session of the report: its summary, measures and copy-me scores."""

    summary: SessionSummary
    measures: dict[str, Any]
    scores: list[dict[str, Any]]

    @property
    def label(self) -> str:
        return _day(self.summary.started)


@dataclass
class ReportData:
    """Everything the page shows (sessions oldest first)."""

    child: ChildRecord
    since: float | None
    sessions: list[SessionRow]
    taught: list[str]
    generated: float = field(default_factory=time.time)


def build_report(store: Store, child: str, *, since: float | None = None) -> ReportData:
    """Collect the report of ``child`` (sessions that started at or after ``since``,
    Unix seconds; all when None). Raises ``ValueError`` for an unknown child."""
    rec = store.child(child)
    if rec is None:
        raise ValueError(f"no child profile {child!r}")
    records = [r for r in store.sessions(10_000, child=child)
               if since is None or r.started >= since]
    rows = []
    for summary, record in zip(measures.summaries(store, records), records, strict=True):
        events = store.session_events(record.id)
        rows.append(SessionRow(summary, measures.session_measures(store, record.id, events),
                               measures.game_scores(events)))
    return ReportData(rec, since, rows, store.child_movements(child))


# --------------------------------------------------------------------------- helpers


def _day(t: float) -> str:
    return _dt.datetime.fromtimestamp(t).strftime("%Y-%m-%d")


def _esc(text: object) -> str:
    return html.escape(str(text), quote=True)


def _deg(m: dict[str, Any] | None) -> float | None:
    if not m:
        return None
    v = m.get("deg")
    return float(v) if isinstance(v, int | float) else None


def _rom_value(row: SessionRow, side: str, measure: str) -> tuple[float | None, str]:
    arm = row.measures.get("rom", {}).get(side)
    if not arm:
        return None, "none"
    m = arm.get(measure) or {}
    return _deg(m), str(m.get("reliability", "none"))


def _minutes(seconds: float | None) -> float:
    return float(seconds or 0.0) / 60.0


def _signed(v: float) -> str:
    """Degrees with their sign, ``0°`` for what rounds to nothing (never ``-0°``)."""
    r = round(float(v))
    return "0°" if r == 0 else f"{r:+d}°"


def _fmt(v: float | None, unit: str = "°", nd: int = 0) -> str:
    return "–" if v is None else f"{v:.{nd}f}{unit}"


def _figure_png(fig: Any) -> str:
    """A matplotlib Figure → a PNG ``data:`` URI."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    buf = io.BytesIO()
    FigureCanvasAgg(fig)
    fig.savefig(buf, format="png")
    return "data:image/png;base64," + base64.b64encode(buf.getvalue()).decode("ascii")


def _new_figure(width: float, height: float) -> Any:
    import_optional("matplotlib", "plot")
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width, height), dpi=110)
    fig.set_layout_engine("constrained")
    return fig


def _session_axis(ax: Any, rows: Sequence[SessionRow]) -> None:
    x = np.arange(1, len(rows) + 1)
    ax.set_xticks(x)
    step = max(1, len(rows) // 10)
    ax.set_xticklabels([f"{i}\n{r.label[5:]}" if (i - 1) % step == 0 else ""
                        for i, r in zip(x, rows, strict=True)], fontsize=8)
    ax.set_xlim(0.5, len(rows) + 0.5)
    ax.set_xlabel("session (number, month-day)", fontsize=8)
    ax.grid(axis="y", alpha=0.3)
    ax.tick_params(axis="y", labelsize=8)


# --------------------------------------------------------------------------- figures


def figure_sessions(rows: Sequence[SessionRow]) -> str:
    """Minutes in view and moving per session (bars), movements performed (dots)."""
    fig = _new_figure(7.5, 3.1)
    ax = fig.add_subplot(1, 1, 1)
    x = np.arange(1, len(rows) + 1)
    seen = [_minutes((r.measures.get("activity") or {}).get("seconds_seen")) for r in rows]
    moving = [_minutes((r.measures.get("activity") or {}).get("seconds_moving")) for r in rows]
    ax.bar(x - 0.18, seen, 0.36, color="#bbbbbb", label="in view (min)")
    ax.bar(x + 0.18, moving, 0.36, color="#009e73", label="moving (min)")
    ax.set_ylabel("minutes", fontsize=8)
    _session_axis(ax, rows)
    ax2 = ax.twinx()
    ax2.plot(x, [r.measures.get("movements_performed", 0) for r in rows], "o-",
             color="#cc79a7", label="movements performed")
    ax2.set_ylabel("movements performed", fontsize=8)
    ax2.tick_params(axis="y", labelsize=8)
    ax2.set_ylim(bottom=0)
    handles = ax.get_legend_handles_labels()
    h2 = ax2.get_legend_handles_labels()
    # below the axes: over the bars it would hide the first session
    fig.legend(handles[0] + h2[0], handles[1] + h2[1], fontsize=7, ncol=3,
               loc="outside lower center")
    ax.set_title("Sessions over time", fontsize=10)
    return _figure_png(fig)


def figure_rom(rows: Sequence[SessionRow]) -> str:
    """One panel per range-of-motion measure: left and right arm over the sessions;
    marker fill = reliability (full good, half fair, hollow poor)."""
    fig = _new_figure(7.5, 5.2)
    x = np.arange(1, len(rows) + 1)
    for k, measure in enumerate(rom.MEASURES):
        ax = fig.add_subplot(2, 2, k + 1)
        for side in rom.SIDES:
            vals = [_rom_value(r, side, measure) for r in rows]
            y = np.array([np.nan if v is None else v for v, _ in vals])
            ax.plot(x, y, "-", color=ARM_COLOURS[side], alpha=0.6, lw=1.5)
            for xi, (v, grade) in zip(x, vals, strict=True):
                if v is None:
                    continue
                ax.plot([xi], [v], "o", color=ARM_COLOURS[side], ms=6,
                        fillstyle=_FILL.get(grade, "none"), markeredgewidth=1.3)
            ax.plot([], [], "o-", color=ARM_COLOURS[side], label=f"{side} arm")
        typical = TYPICAL_DEG[measure]
        ax.axhline(typical, color="#999999", ls=":", lw=1)
        ax.set_title(rom.MEASURE_TITLES[measure], fontsize=9)
        ax.set_ylabel("degrees", fontsize=8)
        top = 190 if measure.startswith("shoulder") else 160
        ax.set_ylim(-5 if measure == "elbow_extension" else 0, top)
        if measure == "elbow_extension":
            ax.set_ylim(60, -5)  # lower is better: straighter
        _session_axis(ax, rows)
        if k == 0:
            ax.legend(fontsize=7, loc="lower right")
    fig.suptitle("Active range of motion per arm (camera estimate; dotted: typical full "
                 "range)", fontsize=10)
    return _figure_png(fig)


def figure_asymmetry(rows: Sequence[SessionRow]) -> str:
    """Left minus right arm, per measure, over the sessions."""
    fig = _new_figure(7.5, 2.6)
    ax = fig.add_subplot(1, 1, 1)
    x = np.arange(1, len(rows) + 1)
    width = 0.8 / len(rom.MEASURES)
    colours = ("#0072b2", "#56b4e9", "#e69f00", "#f0e442")
    for k, measure in enumerate(rom.MEASURES):
        vals = [r.measures.get("asymmetry", {}).get(measure) for r in rows]
        y = [np.nan if v is None else float(v) for v in vals]
        ax.bar(x - 0.4 + width * (k + 0.5), y, width, color=colours[k],
               label=measure.replace("_", " "))
    ax.axhline(0, color="black", lw=0.8)
    ax.set_ylabel("left − right (°)", fontsize=8)
    _session_axis(ax, rows)
    fig.legend(fontsize=7, ncol=4, loc="outside lower center")
    ax.set_title("Difference between the arms, left − right (positive: the left arm "
                 "reached further;\nelbow extension: positive = the left elbow less straight)",
                 fontsize=9)
    return _figure_png(fig)


def figure_scores(rows: Sequence[SessionRow]) -> str:
    """Copy-me scores per session (dots) with their mean, and the praise thresholds."""
    fig = _new_figure(7.5, 2.8)
    ax = fig.add_subplot(1, 1, 1)
    rng = np.random.default_rng(0)
    means = []
    for i, r in enumerate(rows, start=1):
        s = [float(g["score"]) for g in r.scores]
        if s:
            ax.plot(i + rng.uniform(-0.12, 0.12, len(s)), s, "o", color="#009e73",
                    alpha=0.6, ms=4)
        means.append(float(np.mean(s)) if s else np.nan)
    ax.plot(np.arange(1, len(rows) + 1), means, "s-", color="#333333", ms=5, label="mean")
    ax.axhspan(copying.GREAT, 100, color="#009e73", alpha=0.08)
    ax.axhline(copying.GREAT, color="#009e73", ls="--", lw=0.8)
    ax.axhline(copying.GOOD, color="#e69f00", ls="--", lw=0.8)
    ax.text(0.55, copying.GREAT + 1, "“just like me”", fontsize=7, color="#009e73")
    ax.text(0.55, copying.GOOD + 1, "“close”", fontsize=7, color="#b07000")
    ax.set_ylim(0, 100)
    ax.set_ylabel("copy score (0–100)", fontsize=8)
    _session_axis(ax, rows)
    ax.legend(fontsize=7, loc="lower right")
    ax.set_title("Copy-me game: how closely each copy followed the robot", fontsize=10)
    return _figure_png(fig)


# --------------------------------------------------------------------------- the page

_CSS = """
body { font-family: "DejaVu Sans", Arial, sans-serif; color: #222; max-width: 58em;
       margin: 1.5em auto; padding: 0 1em; line-height: 1.4; font-size: 14px; }
h1 { font-size: 1.6em; margin-bottom: 0.1em; } h2 { font-size: 1.2em; margin-top: 1.6em;
     border-bottom: 1px solid #ccc; padding-bottom: 0.2em; }
.meta { color: #555; } .note { background: #fff8e1; border-left: 4px solid #e69f00;
        padding: 0.6em 0.9em; margin: 1em 0; }
table { border-collapse: collapse; margin: 0.6em 0; font-size: 0.92em; }
th, td { border: 1px solid #ddd; padding: 0.25em 0.55em; text-align: right; }
th { background: #f3f3f3; } td.l, th.l { text-align: left; }
img { max-width: 100%; } .empty { color: #666; font-style: italic; }
.left { color: #d55e00; font-weight: bold; } .right { color: #0072b2; font-weight: bold; }
dt { font-weight: bold; margin-top: 0.5em; } dd { margin-left: 1.2em; }
@media print { body { margin: 0; } h2 { page-break-after: avoid; }
               img, table { page-break-inside: avoid; } }
"""


def render_html(data: ReportData) -> str:
    """The report page (one self-contained HTML document)."""
    c = data.child
    name = c.display_name or c.id
    parts = [
        "<!DOCTYPE html>",
        '<html lang="en"><head><meta charset="utf-8">',
        f"<title>Progress report — {_esc(name)}</title>",
        f"<style>{_CSS}</style></head><body>",
        f"<h1>Progress report — {_esc(name)}</h1>",
        f'<p class="meta">{_profile_line(data)}</p>',
        f'<div class="note">{_esc(measures.ESTIMATE_NOTE)} Values are the most the '
        "child reached and held for a moment during a session, in whatever the robot "
        "and the child did; a session with little arm movement shows less than the child "
        "can do.</div>",
    ]
    rows = data.sessions
    if not rows:
        parts += [
            "<h2>Sessions</h2>",
            '<p class="empty">No session recorded yet'
            + (" in this period" if data.since else "")
            + f". Start one with <code>naomi run --child {_esc(c.id)}</code> (or choose "
            f"the child on the therapist's page), play, and come back for the report.</p>",
        ]
    else:
        parts += _sessions_section(rows)
        parts += _rom_section(rows)
        parts += _game_section(rows)
        parts += _movements_section(data)
    parts += _meaning_section()
    made = _dt.datetime.fromtimestamp(data.generated).strftime("%Y-%m-%d %H:%M")
    parts.append(f'<p class="meta">Generated {_esc(made)} by naomi.</p>')
    parts.append("</body></html>")
    return "\n".join(parts)


def _profile_line(data: ReportData) -> str:
    c = data.child
    bits = [f"Profile <b>{_esc(c.id)}</b>"]
    if c.birth_year:
        age = _dt.date.today().year - c.birth_year
        bits.append(f"born {c.birth_year} (about {age} years old)")
    if c.dominant_arm:
        bits.append(f"dominant arm: {_esc(c.dominant_arm)}")
    rows = data.sessions
    if rows:
        bits.append(f"{len(rows)} session{'s' if len(rows) != 1 else ''} from "
                    f"{rows[0].label} to {rows[-1].label}")
    elif data.since:
        bits.append(f"no sessions since {_day(data.since)}")
    line = " · ".join(bits)
    if c.notes:
        line += f"<br>Notes: {_esc(c.notes)}"
    return line


def _sessions_section(rows: Sequence[SessionRow]) -> list[str]:
    out = ["<h2>Sessions</h2>", f'<img alt="sessions over time" src="{figure_sessions(rows)}">',
           "<table><tr><th>#</th><th class=l>date</th><th>length</th><th>in view</th>"
           "<th>moving</th><th>movements performed</th><th>recognised</th>"
           "<th>asked “is it…?”</th><th>taught</th><th>shown</th><th>games</th>"
           "<th>mean copy score</th></tr>"]
    for i, r in enumerate(rows, start=1):
        s = r.summary
        act = r.measures.get("activity") or {}
        length = (s.ended - s.started) / 60.0 if s.ended else None
        scores = [g["score"] for g in r.scores]
        when = _dt.datetime.fromtimestamp(s.started).strftime("%Y-%m-%d %H:%M")
        out.append(
            f"<tr><td>{i}</td><td class=l>{_esc(when)}</td>"
            f"<td>{_fmt(length, ' min', 1) if length is not None else 'not closed'}</td>"
            f"<td>{_fmt(_minutes(act.get('seconds_seen')), ' min', 1)}</td>"
            f"<td>{_fmt(_minutes(act.get('seconds_moving')), ' min', 1)}</td>"
            f"<td>{r.measures.get('movements_performed', 0)}</td><td>{s.recognised}</td>"
            f"<td>{s.asked}</td><td>{s.taught}</td><td>{s.reproduced}</td><td>{s.games}</td>"
            f"<td>{_fmt(float(np.mean(scores)) if scores else None, '', 0)}</td></tr>"
        )
    out.append("</table>")
    return out


def _rom_section(rows: Sequence[SessionRow]) -> list[str]:
    first, last = rows[0], rows[-1]
    out = ["<h2>Range of motion per arm</h2>",
           f'<img alt="range of motion per arm" src="{figure_rom(rows)}">']
    if len(rows) > 1:
        out.append(f'<img alt="difference between the arms" src="{figure_asymmetry(rows)}">')
    head = ("<table><tr><th class=l>measure</th>"
            + (f"<th colspan=2>first session ({first.label})</th>" if len(rows) > 1 else "")
            + f"<th colspan=2>latest session ({last.label})</th>"
            + ("<th colspan=2>change</th>" if len(rows) > 1 else "")
            + "<th>difference (latest)</th></tr><tr><th></th>"
            + ('<th class="left">left</th><th class="right">right</th>' * (
                3 if len(rows) > 1 else 1)) + "<th>left − right</th></tr>")
    out.append(head)
    for measure in rom.MEASURES:
        cells = [f"<td class=l>{_esc(rom.MEASURE_TITLES[measure])}</td>"]
        sessions = (first, last) if len(rows) > 1 else (last,)
        for r in sessions:
            for side in rom.SIDES:
                v, grade = _rom_value(r, side, measure)
                cells.append(f"<td>{_fmt(v)}<small> {grade if v is not None else ''}</small>"
                             "</td>")
        if len(rows) > 1:
            for side in rom.SIDES:
                a, _ = _rom_value(first, side, measure)
                b, _ = _rom_value(last, side, measure)
                cells.append(f"<td>{'–' if a is None or b is None else _signed(b - a)}</td>")
        diff = last.measures.get("asymmetry", {}).get(measure)
        cells.append(f"<td>{'–' if diff is None else _signed(diff)}</td>")
        out.append("<tr>" + "".join(cells) + "</tr>")
    out.append("</table>")
    out.append(
        "<p>Each value comes with its reliability (<i>good</i>: at least 5 s of the arm in "
        "view in that direction and a steady skeleton; <i>fair</i>: at least 2 s; "
        "<i>poor</i>: less, or an unsteady skeleton fit — in the figure: full, half and "
        "hollow markers). Elbow extension is the straightest the elbow got, in degrees "
        "short of fully straight (lower is straighter). A difference between the arms of "
        "less than about 15° may be the camera's error alone (on synthetic people one "
        "value in twenty is off by about 12° or more).</p>"
    )
    return out


def _game_section(rows: Sequence[SessionRow]) -> list[str]:
    scores = [g for r in rows for g in r.scores]
    out = ["<h2>Copy-me game</h2>"]
    if not scores:
        out.append('<p class="empty">No copy-me game played in these sessions. Say '
                   "“let's play copy me” (or “vamos jogar”) during a session.</p>")
        return out
    out.append(f'<img alt="copy-me scores" src="{figure_scores(rows)}">')
    per: dict[str, list[float]] = defaultdict(list)
    for g in scores:
        per[str(g["movement"])].append(float(g["score"]))
    out.append("<table><tr><th class=l>movement</th><th>copies</th><th>mean score</th>"
               "<th>best</th><th>latest</th><th>“just like me”</th></tr>")
    for name in sorted(per):
        s = per[name]
        great = sum(1 for v in s if v >= copying.GREAT)
        out.append(f"<tr><td class=l>{_esc(display_name(name))}</td><td>{len(s)}</td>"
                   f"<td>{np.mean(s):.0f}</td><td>{max(s):.0f}</td><td>{s[-1]:.0f}</td>"
                   f"<td>{great}</td></tr>")
    out.append("</table>")
    out.append(
        f"<p>The score (0–100) says how closely the child's arms followed the robot's "
        f"movement after matching the timing; 100 is a perfect copy, 50 means the arms "
        f"were typically as far from the robot's as the movement is large. The robot says "
        f"“just like me” from {copying.GREAT:.0f}, “close” from {copying.GOOD:.0f}, and "
        f"“good try” below; on real people, copies of the same movement score higher than "
        f"copies of a different one in 87 % of comparisons.</p>")
    return out


def _movements_section(data: ReportData) -> list[str]:
    rows = data.sessions
    learned: list[tuple[str, str]] = []
    played: dict[str, int] = defaultdict(int)
    for r in rows:
        for name in r.measures.get("learned", []):
            learned.append((r.label, str(name)))
        for name, n in (r.measures.get("played") or {}).items():
            played[str(name)] += int(n)
    out = ["<h2>Movements</h2>"]
    if learned:
        out.append("<p>Taught to the robot in these sessions: "
                   + ", ".join(f"<b>{_esc(display_name(n))}</b> ({_esc(d)})" for d, n in learned)
                   + ".</p>")
    else:
        out.append('<p class="empty">No movement taught to the robot in these sessions.</p>')
    if data.taught:
        out.append("<p>Movements of the library taught by this child (all time): "
                   + ", ".join(_esc(display_name(n)) for n in data.taught) + ".</p>")
    if played:
        out.append("<table><tr><th class=l>movement the robot showed</th><th>times</th></tr>")
        for name, n in sorted(played.items(), key=lambda kv: (-kv[1], kv[0])):
            out.append(f"<tr><td class=l>{_esc(display_name(name))}</td><td>{n}</td></tr>")
        out.append("</table>")
    return out


def _meaning_section() -> list[str]:
    return [
        "<h2>What the measures mean — and do not mean</h2><dl>",
        "<dt>Camera estimates</dt><dd>The angles come from the skeleton a depth camera (or a "
        "webcam with BlazePose) fits to the child, a few centimetres off at best. On "
        "synthetic people with known angles and Kinect-like noise the error is about 4–5° "
        "on average, and one value in twenty is off by about 12° or more (short arms, an "
        "unsteady fit). They are "
        "not goniometry: use them to follow the same child over weeks, measured the same "
        "way, not to compare with a clinical measurement.</dd>",
        "<dt>Shoulder flexion / abduction</dt><dd>How high the upper arm was raised in front "
        "(flexion) or to the side (abduction), 0° hanging, 180° straight up, measured from "
        "the child's own trunk (leaning or turning does not change it).</dd>",
        "<dt>Elbow flexion / extension</dt><dd>The most the elbow bent, and the straightest "
        "it got (0° = fully straight; a child who cannot straighten the elbow keeps, say, "
        "25°).</dd>",
        "<dt>Active, in play</dt><dd>These are the ranges the child used while playing, held "
        "for at least a third of a second — not the most they can do when asked.</dd>",
        "<dt>Time moving, movements performed</dt><dd>Time moving counts the seconds either "
        "arm moved faster than a slow, deliberate reach; movements performed counts what "
        "the child showed the robot (questions, demonstrations, copies).</dd>",
        "<dt>Copy score</dt><dd>How closely the arms followed the robot's movement, after "
        "matching the timing (so slower is not worse); copying with the other arm counts "
        "too.</dd></dl>",
    ]


# --------------------------------------------------------------------------- files


def chromium() -> str | None:
    """The headless browser used for PDFs (Debian's ``chromium``), if installed."""
    for name in ("chromium", "chromium-browser", "google-chrome"):
        path = shutil.which(name)
        if path:
            return path
    return None


def _headless(args: list[str], out: Path) -> None:
    browser = chromium()
    if browser is None:
        raise NaomiError(
            "writing a PDF needs a headless Chromium (Debian: apt install chromium); "
            "write the report as .html and print it from a browser instead"
        )
    with tempfile.TemporaryDirectory(prefix="naomi-chromium-") as profile:
        cmd = [browser, "--headless", "--no-sandbox", "--disable-gpu",
               "--disable-dev-shm-usage", "--no-first-run", "--disable-extensions",
               "--disable-background-networking", f"--user-data-dir={profile}", *args]
        try:
            res = subprocess.run(cmd, capture_output=True, text=True, timeout=120,
                                 check=False, env={**os.environ, "HOME": profile})
        except subprocess.TimeoutExpired as err:
            raise NaomiError("the headless Chromium did not finish within 120 s") from err
    if res.returncode != 0 or not out.is_file() or out.stat().st_size == 0:
        tail = (res.stderr or res.stdout).strip().splitlines()[-3:]
        raise NaomiError(f"the headless Chromium could not write {out}: {' '.join(tail)}")


def html_to_pdf(page: Path, out: Path) -> None:
    """Print the HTML file ``page`` to the PDF ``out`` (A4, no header/footer)."""
    _headless(["--no-pdf-header-footer", f"--print-to-pdf={out}", page.resolve().as_uri()],
              out)


def html_to_png(page: Path, out: Path, *, width: int = 1000, height: int = 3000) -> None:
    """A screenshot of the HTML file ``page`` (``width`` × ``height`` pixels)."""
    _headless([f"--window-size={width},{height}", "--hide-scrollbars",
               f"--screenshot={out}", page.resolve().as_uri()], out)


def write_report(data: ReportData, out: str | Path) -> Path:
    """Write the report to ``out``: ``.html`` (the page) or ``.pdf`` (printed from it).
    Raises ``ValueError`` for another suffix and :class:`NaomiError` when a PDF cannot
    be made."""
    path = Path(out)
    suffix = path.suffix.lower()
    if suffix not in (".html", ".htm", ".pdf"):
        raise ValueError(f"{path}: the report is written as .html or .pdf, not {suffix!r}")
    page = render_html(data)
    if suffix == ".pdf":
        with tempfile.TemporaryDirectory(prefix="naomi-report-") as tmp:
            src = Path(tmp) / "report.html"
            src.write_text(page, encoding="utf-8")
            html_to_pdf(src, path.resolve())
        return path
    tmp_path = path.with_name(f".{path.name}.tmp")
    tmp_path.write_text(page, encoding="utf-8")
    tmp_path.replace(path)
    return path
