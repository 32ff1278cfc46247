"""The report page escapes every string that came from a file and answers before it plots."""

from __future__ import annotations

import math

from railtwin.analysis.results import quality_table
from railtwin.analysis.verdict import Verdict
from railtwin.report.page import PageInput, render

EVIL = '<script>alert(1)</script>'


def test_strings_from_files_are_escaped_and_the_banner_comes_first() -> None:
    verdict = Verdict(
        cause='none', cause_text=f'no line on {EVIL}', label='', wavelength=math.nan,
        speed_range_kmh=(math.nan, math.nan), resonance=None, confidence=0.0, where=(EVIL,),
        twin_agrees=False, disagreements=(EVIL,),
    )  # fmt: skip
    page = PageInput(
        title=EVIL, bag=f'/bags/{EVIL}', twin='none', synthetic=True, synthetic_note=EVIL,
        verdict=verdict, fixes=(), fixes_source=EVIL, root_lines=(EVIL,),
        tables=(quality_table({f'/measured/{EVIL}': {'gaps': 1}}),), figures=(),
    )  # fmt: skip
    text = render(page, plotly_js='/* plotly */')
    assert EVIL not in text
    assert text.count('&lt;script&gt;alert(1)&lt;/script&gt;') >= 8
    assert text.index('id="synthetic-banner"') < text.index('id="verdict"') < text.index('id="plots"')


def test_no_banner_for_a_measured_bag() -> None:
    verdict = Verdict('none', 'nothing', '', math.nan, (math.nan, math.nan), None, 0.0, (), None)
    page = PageInput(
        't',
        'b',
        'none',
        synthetic=False,
        synthetic_note='',
        verdict=verdict,
        fixes=(),
        fixes_source='',
        root_lines=(),
        tables=(),
        figures=(),
    )
    text = render(page, plotly_js='')
    assert 'synthetic-banner' not in text
    assert 'No twin streams' in text


def test_analysis_notes_come_before_the_answer_escaped() -> None:
    verdict = Verdict('none', 'nothing', '', math.nan, (math.nan, math.nan), None, 0.0, (), None)
    note = f'/measured/{EVIL}: high band 20-400 Hz dropped: 250 Hz carries up to 100 Hz'
    page = PageInput(
        't', 'b', 'none', synthetic=False, synthetic_note='', verdict=verdict, fixes=(), fixes_source='',
        root_lines=(), tables=(), figures=(), notes=(note, 'b: sample rate overridden at import: 500 Hz'),
    )  # fmt: skip
    text = render(page, plotly_js='')
    assert EVIL not in text
    assert text.index('id="analysis-notes"') < text.index('id="verdict"')
    assert 'sample rate overridden at import: 500 Hz' in text
    assert text.count('<li>', text.index('id="analysis-notes"'), text.index('id="verdict"')) == 2
