"""Write the report folder: ``index.html`` (self-contained, interactive) and one PNG per figure."""

from __future__ import annotations

from pathlib import Path

from railtwin.errors import RailtwinError
from railtwin.report.interactive import plotly_js, to_div
from railtwin.report.outcome import Outcome
from railtwin.report.page import PageInput, render
from railtwin.report.plots import PlotInput, build_figures
from railtwin.report.static import to_png


def write_report(directory: Path, outcome: Outcome, plots: PlotInput, title: str) -> list[Path]:
    """Write the plots and index.html into ``directory`` (created); the files written.

    Raises:
        RailtwinError: The directory cannot be created or written.
    """
    try:
        directory.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        msg = f'{directory}: cannot create the report folder: {err}'
        raise RailtwinError(msg) from err
    written: list[Path] = []
    figures = []
    try:
        for fig in build_figures(plots):
            png = to_png(fig, directory / f'{fig.key}.png')
            written.append(png)
            figures.append((fig, to_div(fig), png.name))
        page = PageInput(
            title=title,
            bag=outcome.bag,
            twin=outcome.twin,
            synthetic=outcome.synthetic,
            synthetic_note=outcome.synthetic_note,
            verdict=outcome.verdict,
            fixes=outcome.fixes,
            fixes_source=outcome.fixes_source,
            root_lines=outcome.root_lines(),
            tables=outcome.tables(),
            figures=figures,
            notes=outcome.notes,
        )
        index = directory / 'index.html'
        index.write_text(render(page, plotly_js()), encoding='utf-8')
    except OSError as err:
        msg = f'{directory}: cannot write the report: {err}'
        raise RailtwinError(msg) from err
    written.append(index)
    return written
