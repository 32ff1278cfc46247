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
    return '\n'.join(rows)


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
