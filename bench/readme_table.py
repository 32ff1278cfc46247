# ruff: noqa: E501  # one table row per f-string reads better than wrapped ones
"""The README's performance table from one ``make bench`` document: ``python bench/readme_table.py < bench.json``.

Every figure of the table comes from the one document given, so the table cannot mix runs.
"""

from __future__ import annotations

import json
import sys
from typing import Any

#: Targets of the dynamics rows (bench/dynamics.py's ``targets``).
TARGETS = {
    'suspended_monorail': '>= 2000x (all modes), >= 100x faster than RK45 at equal accuracy',
    'high_speed_slab_track': '>= 100x',
}


def _x(value: float | None) -> str:
    return 'n/a' if value is None else f'{value:g}x'


def _ladder(lad: dict[str, Any]) -> str:
    top = lad['max_rate_x_realtime']
    if lad.get('reached_ceiling'):
        return f'>= {_x(top)} (ceiling reached)'
    return f'{_x(top)} (next rung {_x(lad["first_failed_rate"])} failed)'


def _dynamics(name: str, d: dict[str, Any]) -> str:
    case = d[name]
    b = case['baselines_all_modes']
    allm, pruned = case['all_modes'], case['pruned']
    speed = f'{allm["realtime_factor_cpu"]:g}x real time ({allm["modes_run"]}/{allm["modes_total"]} modes)'
    if pruned['modes_run'] < pruned['modes_total']:
        speed += f'; pruned: {pruned["realtime_factor_cpu"]:g}x ({pruned["modes_run"]} modes, exact for the seed excitation)'
    parts = [f'exact FOH (cont2discrete + dlsim): {b["speedup_vs_exact_discretisation"]:g}x slower']
    for solver in ('rk45', 'lsoda'):
        eq, loose = b[f'{solver}_equal_accuracy'], b[f'{solver}_at_1_percent']
        parts.append(
            f'{solver.upper()} at {b["solver_target_deviation"]:.0e} (rtol {eq["rtol"]}): '
            f'{eq.get("speedup_of_twin", "n/a")}x slower, at 1 % (rtol {loose["rtol"]}): '
            f'{loose.get("speedup_of_twin", "n/a")}x slower'
        )
    return (
        f'| {name} simulation, 13 locations at 2 kHz, {case["speed_kmh"]:g} km/h | {speed}; twin deviation from '
        f'the exact answer {b["twin_deviation_from_exact"]:.1e} | {TARGETS.get(name, "")} | {"; ".join(parts)} (span {b["span_s"]:g} s) |'
    )


def table(doc: dict[str, Any]) -> str:
    """Markdown rows of the figures (targets filled in by hand where the bench has none)."""
    rows = ['| what | figure | target | baseline in the same run |', '|---|---|---|---|']
    t = doc.get('transport', {})
    if t.get('status') == 'ok':
        rows.append(
            f'| transport, 13 locations x 2 kHz, blocks of 100, SYNTHETIC source -> monitor | '
            f'{_ladder(t["block_100"])} | >= 20x | one sample per message: {_ladder(t["block_1"])} |'
        )
    n = doc.get('nodes', {})
    if n.get('status') == 'ok':
        one = n['at_1x']
        rows.append(
            f'| demo configuration (replay + /clock, sim_node, analysis_node, record, run_status) | {_ladder(n["demo_ladder"])} | >= 20x | transport |'
        )
        rows.append(
            f'| sim_node CPU at 1x, demo configuration | {100 * one["sim_node_cpu_share_of_one_core"]:.1f} % of one core | <= 10 % | |'
        )
        rows.append(
            f'| analysis_node CPU over DDS at 1x, demo configuration | {one["analysis_node_cpu_s_per_data_s"]:g} CPU-s per data-s | | |'
        )
    d = doc.get('dynamics', {})
    if d.get('status') == 'ok':
        rows += [
            _dynamics(name, d)
            for name in ('suspended_monorail', 'high_speed_slab_track', 'straddle_monorail')
        ]
    g = doc.get('bags', {})
    if g.get('status') == 'ok':
        rows.append(
            f'| `railtwin import`, 39 channels | {g["import_csv"]["x_real_time"]:g}x real time from CSV, '
            f'{g["import_arrays"]["x_real_time"]:g}x from arrays | | rosbags raw writer '
            f'{g["limit_rosbags_raw_write"]["x_real_time"]:g}x; recorder {g["recorder_write"]["x_real_time"]:g}x |'
        )
    a = doc.get('analysis', {})
    if a.get('status') == 'ok':
        c = a['cost']
        rows.append(
            f'| analysis engine in process, 78 channels (after the {c["warm_up_excluded_s"]:g} s warm-up) | {c["cpu_per_realtime_s"]:g} CPU-s per data-s | <= 0.05 | |'
        )
        rows.append(
            f'| detection latency | {a["latency_3_4_hz_s"]["value"]:g} s (3.4 Hz order-1 line), {a["latency_40_hz_s"]["value"]:g} s (40 Hz at the axle boxes) | <= 5 s, <= 1 s | |'
        )
        rows.append(
            f'| dominant-frequency error, 13 tones 1.7-84 Hz | {100 * a["frequency_error"]["max_relative_error"]:.2f} % | <= 1 % | |'
        )
    z = doc.get('analyze', {})
    if z.get('status') == 'ok':
        cmd, inp, ref = z['command'], z['in_process'], z['baseline_reference_path']
        met = '' if cmd['meets_target'] else ' (**not met**)'
        same = 'same outcome' if z['same_outcome'] else '**outcome differs**'
        rows.append(
            f'| `railtwin analyze`, 13 locations at 2 kHz, one core (SYNTHETIC run) | {cmd["x_realtime_best"]:g}x real time as a '
            f'command ({cmd["startup_cpu_s"]:g} CPU-s of it start-up); {inp["x_realtime_best"]:g}x in process | '
            f'>= {cmd["target_x_realtime"]:g}x{met} | reference path (rosbags decoding, windows one at a time): '
            f'{ref["x_realtime_best"]:g}x in process, {same} |'
        )
    rows += _straddle(doc.get('straddle', {})) + _nonlinear(doc.get('nonlinear', {}))
    rows += _calibration(doc.get('calibration', {})) + _campaign(doc.get('campaign', {}))
    rows += _live_view(doc.get('live_view', {})) + _import_formats(doc.get('import_formats', {}))
    return '\n'.join(rows)


def _straddle(s: dict[str, Any]) -> list[str]:
    if s.get('status') != 'ok':
        return []
    st, ivp, mem = s['streamed'], s['solve_ivp'], s['memory_peak']
    peaks = ', '.join(f'{v:g} MiB at {k.split("_")[0]} s' for k, v in mem.items())
    return [
        (
            f'| coupled straddle train (4 cars, spans in the state) at 43 km/h, 13 locations (y and z) at 2 kHz | '
            f'{st["realtime_factor_cpu"]:g}x real time (CPU), {st["realtime_factor_wall"]:g}x wall; memory peak {peaks} | '
            f'>= {s["target_real_time_factor"]:g}x, memory flat | {ivp["solver"]} on the same equations: {ivp["speed_up"]:g}x '
            f'slower, deviation {ivp["max_deviation_rel_peak"]:.1e} of the peak (span {ivp["simulated_s"]:g} s) |'
        )
    ]


def _nonlinear(n: dict[str, Any]) -> list[str]:
    if n.get('status') != 'ok':
        return []
    return [
        (
            f'| nonlinear engine: {n["case"]}, 2 kHz | {n["realtime_factor_cpu"]:g}x real time per CPU-second '
            f'({n["realtime_factor_wall"]:g}x wall); memory peak {n["tracemalloc_peak_bytes_5s"] / 1e6:.2f} MB at 5 s, '
            f'{n["tracemalloc_peak_bytes_20s"] / 1e6:.2f} MB at 20 s | {n["targets"]} | Radau (`solve_ivp`, rtol 1e-6, '
            f'span {n["radau_simulated_s"]:g} s): {n["speedup_vs_radau"]:g}x slower, peak deviation '
            f'{n["max_peak_deviation_rel"]:.1e} |'
        )
    ]


def _calibration(c: dict[str, Any]) -> list[str]:
    if c.get('status') != 'ok':
        return []
    whole, fit, res = c['stages']['calibrate (all stages)'], c['per_evaluation'], c['resonance_speed_kmh']
    return [
        (
            f'| `railtwin calibrate` of the bundled SYNTHETIC reference run | {whole["cpu_s"]:g} CPU-s '
            f'({whole["wall_s"]:g} s wall); resonance speed {res["before"]:g} -> {res["after"]:g} km/h against '
            f'{res["measured"]:g} measured | < 30 CPU-s | the same fit in the time domain: '
            f'{fit["speed_up"]:g}x slower per evaluation ({fit["time_domain_cpu_s"]:g} against '
            f'{fit["frequency_domain_cpu_s"]:g} CPU-s) |'
        )
    ]


def _campaign(c: dict[str, Any]) -> list[str]:
    if c.get('status') != 'ok':
        return []
    one, two, base, eff = (
        c['workers_1'],
        c['workers_2'],
        c['baseline_serial_in_process'],
        c['scaling_efficiency'],
    )
    met = '' if eff['meets_target'] else ' (**not met**)'
    return [
        (
            f'| campaign on dask ({c["inputs"]}) | 1 worker {one["runs_per_minute"]:g} runs/min, 2 workers '
            f'{two["runs_per_minute"]:g} runs/min; scaling efficiency {eff["value"]:g} | >= {eff["target"]:g}{met} | '
            f'serial in one process: {base["runs_per_minute"]:g} runs/min |'
        )
    ]


def _live_view(v: dict[str, Any]) -> list[str]:
    if v.get('status') != 'ok':
        return []
    parts = [
        f'{t["rate"]:g}x: redraw {t["page_tick_ms"]["median"]} ms'
        + (f' ({t["page_plots_drawn"]["median"]:g} plots)' if 'page_plots_drawn' in t else '')
        + f', `/state.json` {t["page_fetch_ms"]["median"]} ms, '
        f'page behind the clock {t["page_lag_record_s"]["median"]} s of record, traces '
        f'{100 * t["trace_completeness"]:.0f} % of 50 Hz'
        for t in v['trials']
    ]
    base = v['baseline_trial']
    rows = [
        (
            f'| live view (bundled run -> analysis_node -> live_view -> headless Chromium; medians) | {"; ".join(parts)} '
            f'| redraw within the 500 ms poll | analysis_node alone at {base["rate"]:g}x: '
            f'{base["cpu_share"].get("analysis_node", "n/a")} of a core |'
        )
    ]
    split = v['split_spectra']['summary']
    cells = [f'{k}: {s["cpu_s_per_data_s_mean"]} CPU-s per data-s' for k, s in split.items()]
    rows.append(
        f'| analysis_node with `split_spectra` (102 topics) | {"; ".join(cells)} | | the split off, interleaved |'
    )
    return rows


def _import_formats(f: dict[str, Any]) -> list[str]:
    if f.get('status') != 'ok':
        return []
    tp, mem = f['throughput'], f['peak_memory_20min']
    speed = ', '.join(
        f'{name} {fig["x_real_time"]:g}x ({fig["import_over_raw"]:g} of the raw read)'
        for name, fig in tp.items()
        if isinstance(fig, dict)
    )
    peaks = ', '.join(
        f'{key}: import {fig["peak_rss_mb"]:g} MB, analyze {fig.get("analyze", {}).get("peak_rss_mb", "n/a")} MB'
        for key, fig in mem.items()
        if isinstance(fig, dict)
    )
    return [
        (
            f'| `railtwin import`, {tp["channels"]} channels at {tp["rate_hz"]:g} Hz, {tp["seconds"]:g} s per format | '
            f"{speed} | | each format's library reading the file alone (the fraction above) |"
        ),
        (
            f'| peak RSS of import and analyze, {mem["minutes"]:g}-minute recordings, {mem["channels"]} channels | {peaks} | '
            'flat in the length (streamed) | |'
        ),
    ]


def main() -> int:
    """Print the table of the document on stdin, and the run's machine and load."""
    doc = json.load(sys.stdin)
    m = doc['machine']
    sys.stdout.write(
        f'run started {doc["started"]}, {doc.get("total_seconds", "?")} s, {m["cpus"]} CPUs, Python {m["python"]}, nice {m.get("nice", "?")}; '
        f'1-minute load average {doc["load_average_1min_at_start"]} at start, {doc.get("load_average_1min_at_end")} at end; '
        f'failed sections: {doc.get("failed_sections")}\n\n'
    )
    sys.stdout.write(table(doc) + '\n')
    return 0


if __name__ == '__main__':
    sys.exit(main())
