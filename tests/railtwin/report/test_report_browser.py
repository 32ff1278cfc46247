"""The report in a real headless browser: the answer first, the SYNTHETIC banner, every plot drawn.

The bundled bag is SYNTHETIC (its metadata says so); the analysis is limited to the floor/mid
stream to keep the test cheap.
"""

from __future__ import annotations

import itertools
from pathlib import Path

import pytest
from railtwin.cli.main import main

from tests.browser import browser_page, keep_screenshot

ROOT = Path(__file__).resolve().parents[3]
REFERENCE = ROOT / 'bags' / 'suspended_monorail_reference'


@pytest.mark.skipif(not (REFERENCE / 'metadata.yaml').exists(), reason='reference bag not bundled')
def test_report_shows_the_answer_banner_and_every_plot(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    report = tmp_path / 'report'
    argv = ['analyze', str(REFERENCE), '--twin', 'suspended_monorail', '--location', 'floor/mid']
    argv += ['--psd-peak', 'floor/mid', '--psd-segment-s', '8']
    assert main([*argv, '--report', str(report)]) == 0
    capsys.readouterr()
    with browser_page() as (page, errors):
        page.goto((report / 'index.html').as_uri(), timeout=240_000)  # a hang catcher only
        page.wait_for_function(
            "[...document.querySelectorAll('.plotly-fig')].every(d => d.querySelector('.main-svg'))",
            timeout=240_000,  # only catches a hang: the page renders in seconds on an idle machine
        )
        # The order of a report that answers first: banner, verdict, fixes, twin, then plots.
        ids = page.eval_on_selector_all(
            '#synthetic-banner, #verdict, #fix, #twin, #plots, #tables', 'e => e.map(x => x.id)'
        )
        assert ids == ['synthetic-banner', 'verdict', 'fix', 'twin', 'plots', 'tables']
        assert 'SYNTHETIC' in page.inner_text('#synthetic-banner')
        cause = page.inner_text('#verdict-cause')
        assert 'eccentricity' in cause
        assert 'carbody bounce' in cause
        fixes = page.inner_text('#fixes')
        assert 'wheel renewal' in fixes  # the seed's cure, among the ranked mitigations
        assert 'excitation.oor.amplitude' in fixes  # with the what-if that models it
        figures = page.eval_on_selector_all('figure', 'e => e.map(x => x.id)')
        for key in (
            'campbell-floor-mid',
            'order-cuts',
            'waterfall-floor-mid',
            'spectra-floor-mid',
            'rms-comfort',
            'time-history',
        ):
            assert key in figures
        for fig in figures:  # every plot drawn with data: at least one trace rendered
            assert page.eval_on_selector(f'#{fig} .plotly-graph-div', 'd => (d.data || []).length') > 0, fig
        # Labels of the Campbell map's guides are spread: none overlaps another in its column.
        boxes = page.eval_on_selector_all(
            '#campbell-floor-mid .annotation-text',
            'e => e.map(x => x.getBoundingClientRect()).map(r => [Math.round(r.left), r.top, r.bottom])',
        )
        assert len(boxes) >= 4  # order lines and modes
        columns: dict[int, list[tuple[float, float]]] = {}
        for left, top, bottom in boxes:
            columns.setdefault(left // 10, []).append((top, bottom))
        for spans in columns.values():
            spans.sort()
            for (_, bottom), (top, _) in itertools.pairwise(spans):
                assert top >= bottom - 1, 'overlapping labels'
        # The --psd-peak results, measured beside twin (main frequency and half-power bandwidth).
        tables = page.eval_on_selector_all('#tables h3', 'e => e.map(x => x.textContent)')
        assert 'Response PSD main peak (as seed 002)' in tables
        psd = page.eval_on_selector_all(
            '#tables h3:has-text("Response PSD main peak") + table tbody td', 'e => e.map(x => x.textContent)'
        )
        assert psd[0] == 'floor/mid'
        # The bag holds the measured streams only (the twin comes from the preset): measured f (Hz).
        assert 0.5 < float(psd[2]) < 15.0
        assert not errors
        keep_screenshot(page, 'report', full_page=True)
