"""The report page: the answer first (verdict, fixes, twin agreement), then plots, then tables.

Every string that came from a file (bag path, topic names, metadata, labels) goes through
``html.escape``; the only unescaped content is what this module and plotly generate. The
page needs no network: plotly.js is embedded once; each interactive figure has its PNG twin
shown instead when printed.
"""

from __future__ import annotations

import html
import math
from collections.abc import Sequence
from dataclasses import dataclass

from railtwin.analysis.results import Table
from railtwin.analysis.verdict import Verdict
from railtwin.report.figures import Figure
from railtwin.report.fixes import Fix

_STYLE = """
body{font-family:system-ui,sans-serif;margin:0 2em 2em 2em;color:#222;max-width:1500px}
header{position:sticky;top:0;background:#fff;border-bottom:1px solid #ccc;padding:.4em 0;z-index:10}
nav a{margin-right:1em;font-size:14px}
.banner{background:#b00020;color:#fff;padding:.6em 1em;font-weight:bold;margin:.6em 0;border-radius:4px}
.answer{background:#f4f7fb;border-left:6px solid #2a6ebb;padding:.6em 1.2em;margin:.8em 0}
.answer dt{font-weight:bold;margin-top:.4em}.answer dd{margin-left:1.2em}
.agree{color:#1b7a1b;font-weight:bold}.disagree{color:#b00020;font-weight:bold}
table{border-collapse:collapse;font-size:13px;margin:.4em 0}
td,th{border:1px solid #bbb;padding:2px 8px}th{background:#eee;position:sticky;top:2.6em}
td.r{text-align:right;font-variant-numeric:tabular-nums}
tr.good td:last-child{background:#e3f4e3}tr.bad td:last-child{background:#fbe3e3}
tr.active td:nth-child(3){font-weight:bold}
figure{margin:1em 0}figcaption{font-size:13px;color:#444}
.note{font-size:13px;color:#444}
.notes{background:#fff8e1;border-left:6px solid #e0a800;padding:.3em 1.2em;margin:.6em 0;font-size:14px}
img.print{display:none;max-width:100%}
@media print{header{position:static}.plotly-fig{display:none}img.print{display:block}}
"""


@dataclass(frozen=True)
class PageInput:
    """Everything the page shows.

    Attributes:
        title: Page title.
        bag: Path of the analysed bag (from the command line).
        twin: How the twin was given.
        synthetic: The bag's metadata says its data is synthetic; ``synthetic_note`` says how.
        synthetic_note: The bag's own description of its generator.
        verdict: The answer.
        fixes: Ranked fixes with their predicted effect.
        fixes_source: Where the fixes come from (preset what-ifs, or ranked mitigations).
        root_lines: One line per source of the root cause.
        tables: Detections, comparison, quality.
        figures: (figure, interactive div, PNG file name).
        notes: What the analysis adapted to the data (bands a stream's rate cannot carry, a sample
            rate forced at import), one line each: shown before the answer, which they qualify.
    """

    title: str
    bag: str
    twin: str
    synthetic: bool
    synthetic_note: str
    verdict: Verdict
    fixes: Sequence[Fix]
    fixes_source: str
    root_lines: Sequence[str]
    tables: Sequence[Table]
    figures: Sequence[tuple[Figure, str, str]]
    notes: Sequence[str] = ()


def e(text: object) -> str:
    """Escaped text."""
    return html.escape(str(text), quote=True)


def table_html(table: Table, anchor: str) -> str:
    """A results table (same columns and cells as the terminal)."""
    head = ''.join(f'<th>{e(h)}</th>' for h in table.headers)
    body = []
    for row, cells in zip(table.rows, table.text_rows(), strict=True):
        tds = ''.join(
            f'<td class="{"r" if c.align == "right" else ""}">{e(v)}</td>'
            for c, v in zip(table.columns, cells, strict=True)
        )
        body.append(f'<tr class="{e(row.tone)}">{tds}</tr>')
    note = f'<p class="note">{e(table.note)}</p>' if table.note else ''
    rows = ''.join(body) or f'<tr><td colspan="{len(table.columns)}">none</td></tr>'
    title = f'<h3 id="{anchor}">{e(table.title)}</h3>'
    return f'{title}<table><thead><tr>{head}</tr></thead><tbody>{rows}</tbody></table>{note}'


def _verdict(v: Verdict) -> str:
    cause = e(v.cause_text[:1].upper() + v.cause_text[1:])
    speed = (
        f'{v.resonance.speed_kmh:.1f} km/h (the line crosses {e(v.resonance.mode_kind.replace("_", " "))} '
        f'at {v.resonance.mode_frequency:.2f} Hz)'
        if v.resonance is not None
        else (
            f'{v.speed_range_kmh[0]:.0f}-{v.speed_range_kmh[1]:.0f} km/h (no resonance crossing found)'
            if math.isfinite(v.speed_range_kmh[0])
            else '-'
        )
    )
    sure = f'{v.confidence:.2f} (root cause)'
    if v.resonance is not None:
        sure += f', {v.resonance.confidence:.2f} (resonance)'
    return (
        '<dl>'
        f'<dt>Cause</dt><dd id="verdict-cause">{cause}</dd>'
        f'<dt>Where</dt><dd>{e(", ".join(v.where) or "-")}</dd>'
        f'<dt>At which speed</dt><dd>{speed}</dd>'
        f'<dt>How sure</dt><dd>{e(sure)} (0..1: support of the line times the probability of the '
        'explanation)</dd>'
        '</dl>'
    )


def _fixes(fixes: Sequence[Fix], source: str) -> str:
    if not fixes:
        return f'<p>No fix to predict ({e(source)}).</p>'
    rows = ''.join(
        f'<tr><td class="r">{i}</td><td>{e(f.label)}</td>'
        f'<td><code>{e(f.what_if)}</code></td>'
        f'<td class="r">{f.rms_before:.3f}</td><td class="r">{f.rms_after:.3f}</td>'
        f'<td class="r">{e(f.change)}</td>'
        f'<td class="r">{f.wz_before:.2f}</td><td class="r">{f.wz_after:.2f}</td><td>{e(f.basis)}</td></tr>'
        for i, f in enumerate(fixes, 1)
    )
    where = f'{fixes[0].location} {fixes[0].axis}'
    return (
        f'<p class="note">{e(source)}.</p><p class="note">Predicted at {e(where)}: the highest '
        'steady-state RMS over the recorded speeds with and without the fix, and Wz there.</p>'
        '<table id="fixes"><thead><tr><th>rank</th><th>fix</th><th>what-if</th>'
        '<th>worst RMS now (m/s^2)</th><th>worst RMS with fix (m/s^2)</th><th>change</th>'
        '<th>Wz now</th><th>Wz with fix</th><th>why</th></tr></thead>'
        f'<tbody>{rows}</tbody></table>'
    )


def _agreement(v: Verdict) -> str:
    if v.twin_agrees is None:
        return '<p>No twin streams: nothing to compare.</p>'
    share = (
        f'{v.bands_agreeing} of {v.bands_compared} channel speed bands agree'
        if v.bands_compared
        else 'no band compared'
    )
    if v.twin_agrees:
        return f'<p class="agree" id="twin-verdict">The twin agrees with the recording ({e(share)}).</p>'
    items = ''.join(f'<li>{e(d)}</li>' for d in v.disagreements)
    head = f'<p class="disagree" id="twin-verdict">The twin disagrees with the recording ({e(share)}):</p>'
    return f'{head}<ul>{items}</ul>'


def render(page: PageInput, plotly_js: str) -> str:
    """The whole page."""
    sections = [('answer', 'Answer'), ('plots', 'Plots'), ('tables', 'Tables')]
    nav_figs = ''.join(f'<a href="#{e(f.key)}">{e(f.title)}</a>' for f, _, _ in page.figures)
    nav = ''.join(f'<a href="#{k}">{t}</a>' for k, t in sections)
    banner = (
        f'<div class="banner" id="synthetic-banner">SYNTHETIC DATA: this bag was generated, not measured. '
        f'{e(page.synthetic_note)}</div>'
        if page.synthetic
        else ''
    )
    figs = ''.join(
        f'<figure id="{e(f.key)}"><h3>{e(f.title)}</h3><div class="plotly-fig">{div}</div>'
        f'<img class="print" src="{e(png)}" alt="{e(f.title)}"><figcaption>{e(f.caption)} '
        f'<a href="{e(png)}">PNG</a></figcaption></figure>'
        for f, div, png in page.figures
    )
    roots = ''.join(f'<li>{e(line)}</li>' for line in page.root_lines)
    notes = (
        '<div class="notes" id="analysis-notes"><h3>How the analysis adapted to the data</h3><ul>'
        + ''.join(f'<li>{e(line)}</li>' for line in page.notes)
        + '</ul></div>'
        if page.notes
        else ''
    )
    tables = ''.join(table_html(t, f'table-{i}') for i, t in enumerate(page.tables))
    return (
        '<!DOCTYPE html><html lang="en"><head><meta charset="utf-8">'
        f'<meta name="viewport" content="width=device-width"><title>{e(page.title)}</title>'
        f'<style>{_STYLE}</style><script>{plotly_js}</script></head><body>'
        f'<header><h1 style="margin:.2em 0;font-size:22px">{e(page.title)}</h1><nav>{nav}</nav></header>'
        f'{banner}<p class="note">bag: {e(page.bag)}; twin: {e(page.twin)}</p>{notes}'
        '<section id="answer"><h2>Answer</h2>'
        f'<div class="answer" id="verdict"><h3>What shakes the car</h3>{_verdict(page.verdict)}</div>'
        '<div class="answer" id="fix"><h3>What would fix '
        f'it</h3>{_fixes(page.fixes, page.fixes_source)}</div>'
        f'<div class="answer" id="twin"><h3>Does the twin agree?</h3>{_agreement(page.verdict)}</div>'
        f'<h3>Root cause per source</h3><ul>{roots}</ul></section>'
        f'<section id="plots"><h2>Plots</h2><nav class="note">{nav_figs}</nav>{figs}</section>'
        f'<section id="tables"><h2>Tables</h2>{tables}</section>'
        '</body></html>'
    )
