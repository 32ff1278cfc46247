"""The live page in a real headless browser, fed SYNTHETIC snapshots by the real server.

What keeps the page responsive: a plot is redrawn only when its data changed, and a plot out of
view waits until it scrolls into view (or ``HIDDEN_REFRESH_MS``); every plot is drawn once at
load, and the twin's spectra are drawn beside the measured ones (dashed).
"""

from __future__ import annotations

import threading
from collections.abc import Iterator
from typing import Any

import pytest
from railtwin.live.server import LiveServer

from tests.browser import browser_page

#: Nine locations, as the bundled run records; the page's grid puts most of them below the fold.
LOCATIONS = (
    *(f'{p}/{q}' for p in ('bogie1', 'bogie2') for q in ('axle1', 'axle2', 'frame')),
    'floor/front',
    'floor/mid',
    'floor/rear',
)
FREQS = [0.25 * i for i in range(80)]
#: The spectrum plots Plotly has drawn (each has an svg of its own).
DRAWN_PLOTS = "[...document.querySelectorAll('.spectrum')].filter(d => d.querySelector('.main-svg')).length"
#: Bounds that only catch a hang.
TIMEOUT_MS = 60_000


class _Snapshots:
    """SYNTHETIC page data: every spectrum's amplitude is the version number (thread-safe)."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self.version = 1

    def bump(self) -> None:
        with self._lock:
            self.version += 1

    def __call__(self) -> dict[str, object]:
        with self._lock:
            v = self.version
        spectra = [
            {
                'source': src, 'location': loc, 'channel': 3 * k + 3, 'axis': 'z', 'speed_kmh': 20.0,
                'dominant_hz': 3.4, 'frequencies': FREQS, 'amplitude': [float(v)] * len(FREQS),
            }
            for k, loc in enumerate(LOCATIONS)
            for src in ('measured', 'sim')
        ]  # fmt: skip
        speed = {src: {'stamp_s': 1.0, 'speed_kmh': 20.0} for src in ('measured', 'sim')}
        return {
            'updates': v, 'watch_channel': 33, 'newest_spectrum_s': {}, 'time_ref_s': 0.0, 'speed': speed,
            'spectra': spectra, 'maps': {}, 'spectrograms': {}, 'traces': {}, 'findings': [],
            'diagnostics': [],
        }  # fmt: skip


@pytest.fixture
def served() -> Iterator[tuple[str, _Snapshots]]:
    snaps = _Snapshots()
    server = LiveServer(snaps, port=0)
    server.start()
    try:
        yield server.url, snaps
    finally:
        server.stop()


def _shown(page: Any, location: str) -> list[tuple[str, str, float]]:
    """(trace name, dash, first amplitude) of every trace the location's plot shows."""
    return [
        (str(n), str(d), float(y))
        for n, d, y in page.eval_on_selector(
            f'.spectrum[data-location="{location}"]',
            'd => d.data.map(t => [t.name, t.line.dash, t.y[0]])',
        )
    ]


def test_out_of_view_plots_wait_and_unchanged_plots_are_not_redrawn(served: tuple[str, _Snapshots]) -> None:
    url, snaps = served
    with browser_page(width=1400, height=400) as (page, errors):
        page.goto(url, timeout=TIMEOUT_MS)
        # Every plot is drawn once at load, in view or not.
        page.wait_for_function(
            f'{DRAWN_PLOTS} === {len(LOCATIONS)}',
            timeout=TIMEOUT_MS,
        )
        last = LOCATIONS[-1]  # sorted last: the bottom of the grid, out of view by more than the margin
        assert page.eval_on_selector(
            f'.spectrum[data-location="{last}"]',
            'd => d.getBoundingClientRect().top > innerHeight + MARGIN_PX',
        )
        # The twin's spectra beside the measured ones, dashed.
        assert {(n.split()[0], d) for n, d, _ in _shown(page, last)} == {
            ('measured', 'solid'),
            ('twin', 'dash'),
        }
        # Unchanged data: later updates redraw nothing.
        page.wait_for_function(
            'Number(document.body.dataset.updates) === 1 && document.body.dataset.drawn === "0"'
        )
        # New data: the plots in view follow at the next poll, the one out of view keeps what it had.
        snaps.bump()
        page.wait_for_function('Number(document.body.dataset.updates) === 2', timeout=TIMEOUT_MS)
        assert {y for _, _, y in _shown(page, LOCATIONS[0])} == {2.0}
        assert {y for _, _, y in _shown(page, last)} == {1.0}
        assert 0 < int(page.evaluate('document.body.dataset.drawn')) < len(LOCATIONS)
        # Scrolled into view, it shows the newest data.
        page.eval_on_selector(f'.spectrum[data-location="{last}"]', 'd => d.scrollIntoView()')
        page.wait_for_function(
            f'document.querySelector(\'.spectrum[data-location="{last}"]\').data[0].y[0] === 2',
            timeout=5_000,  # the observer's callback comes with the next frame; the poll is 500 ms
        )
        assert not errors
