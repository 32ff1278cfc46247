"""``railtwin simulate PRESET (--speed-kmh V | --speed-profile FILE) --duration S --out BAG``.

Writes a rosbag2 bag with the 13 ``/sim/<location>/accel`` AccelBlock topics (2 kHz by default;
the channels the model does not predict are listed as unavailable in every block) and
``/sim/odom`` odometry (distance, speed) at 50 Hz. Stamps start at ``--start-ns``.
"""

from __future__ import annotations

import argparse
import json
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from railtwin.bag import STORAGES, BagWriter
from railtwin.blocks import sample_stamp_ns
from railtwin.cli.common import add_json_flag, print_json, print_table
from railtwin.cli.dynamics_args import add_preset_args, preset_from_args
from railtwin.cli.progress import progress
from railtwin.comfort import SperlingWindows
from railtwin.dynamics import (
    ConstantSpeed,
    RecordedSpeed,
    SimBlock,
    default_excitation,
    load_speed_profile,
)
from railtwin.dynamics.excitation import Excitation
from railtwin.dynamics.params import Preset
from railtwin.dynamics.speed import SpeedProfile
from railtwin.dynamics.vehicles import NONLINEAR_MODELS
from railtwin.errors import RailtwinError
from railtwin.layout import Layout, load_layout
from railtwin.odometry import OdomSample
from railtwin.topics import accel_topic, odom_topic
from railtwin.units import kmh_to_mps

if TYPE_CHECKING:
    from railtwin.dynamics.coupled import StreamSimulator
    from railtwin.dynamics.nonlinear import NonlinearSimulator
    from railtwin.dynamics.nonlinear.events import ContactEvents

ORDER = 44
ODOM_RATE = 50.0
SPERLING_WINDOW_S = 10.0
CHUNK_S = 1.0
#: Contact events listed in the summary (the counts cover all).
EVENTS_SHOWN = 20


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add the subcommand."""
    p = sub.add_parser('simulate', help='simulate the 13 sensor locations into a bag (/sim/... topics)')
    add_preset_args(p)
    speed = p.add_mutually_exclusive_group(required=True)
    speed.add_argument('--speed-kmh', type=float, metavar='V', help='constant speed (km/h)')
    speed.add_argument('--speed-profile', metavar='FILE', help='CSV with columns time_s,speed_kmh')
    p.add_argument('--duration', type=float, metavar='S', help='duration (s); default: the profile length')
    p.add_argument(
        '--route',
        metavar='FILE',
        type=Path,
        help="route file (CSV distance_m,curvature_per_m,cant_rad) in place of the preset's curve; "
        'nonlinear presets only (micro_suspended_monorail)',
    )
    p.add_argument('--out', required=True, metavar='BAG', help='output bag folder (must not exist)')
    p.add_argument(
        '--seed', type=int, default=0, help='seed of the irregularity and the sensor noise (default 0)'
    )
    p.add_argument('--rate', type=float, default=2000.0, help='sample rate (Hz, default 2000)')
    p.add_argument('--block-size', type=int, default=200, help='samples per AccelBlock message (default 200)')
    p.add_argument('--start-ns', type=int, default=0, help='stamp of the first sample (ns, default 0)')
    p.add_argument('--storage', choices=STORAGES, default='mcap', help='bag storage (default mcap)')
    add_json_flag(p)
    p.set_defaults(func=run)


@dataclass(frozen=True)
class _Plan:
    profile: SpeedProfile
    duration: float
    n_samples: int


def _plan(args: argparse.Namespace) -> _Plan:
    profile: SpeedProfile
    if args.speed_kmh is not None:
        if not args.speed_kmh >= 0:
            msg = f'--speed-kmh {args.speed_kmh:g}: must be >= 0'
            raise RailtwinError(msg)
        profile = ConstantSpeed(kmh_to_mps(args.speed_kmh))
        duration = args.duration
    else:
        recorded: RecordedSpeed = load_speed_profile(args.speed_profile)
        profile = recorded
        duration = args.duration if args.duration is not None else recorded.duration
    if duration is None or not duration > 0:
        msg = '--duration: give a duration > 0 s'
        raise RailtwinError(msg)
    if not args.rate > 0 or args.block_size < 1:
        msg = f'--rate {args.rate:g} Hz and --block-size {args.block_size} must be > 0'
        raise RailtwinError(msg)
    return _Plan(profile, float(duration), round(duration * args.rate))


def _slice(block: SimBlock, i0: int, i1: int) -> SimBlock:
    return SimBlock(
        block.first_sample_index + i0,
        block.sample_rate,
        block.time[i0:i1],
        block.distance[i0:i1],
        block.speed[i0:i1],
        block.outputs,
        block.accel[i0:i1],
    )


def _write_chunk(bag: BagWriter, block: SimBlock, layout: Layout, args: argparse.Namespace) -> None:
    for i0 in range(0, block.n_samples, args.block_size):
        part = _slice(block, i0, min(i0 + args.block_size, block.n_samples))
        stamp = sample_stamp_ns(args.start_ns, part.first_sample_index, args.rate)
        for loc, accel in part.to_accel_blocks(layout, stamp).items():
            bag.write_block(accel_topic('sim', loc), accel)
    step = max(1, round(args.rate / ODOM_RATE))
    first = block.first_sample_index
    for j in range(-first % step, block.n_samples, step):
        stamp = sample_stamp_ns(args.start_ns, first + j, args.rate)
        bag.write_odom(odom_topic('sim'), OdomSample(stamp, float(block.distance[j]), float(block.speed[j])))


def _simulator(
    preset: Preset, excitation: Excitation, args: argparse.Namespace
) -> tuple[StreamSimulator | NonlinearSimulator, list[int], ContactEvents | None]:
    """The simulator of the preset, the tyre elements and the contact-event detector (nonlinear)."""
    if preset.model not in NONLINEAR_MODELS:
        if args.route is not None:
            msg = f'--route {args.route}: preset {preset.name} is a vertical model without curves'
            raise RailtwinError(msg)
        # The straddle preset runs its train and beams as one system, as sim_node does.
        from railtwin.dynamics.coupled import simulator_for  # noqa: PLC0415  # numba: not for --help

        linear = simulator_for(preset, excitation, sample_rate=args.rate, seed=args.seed, wheel_loads=True)
        return linear, [], None
    from railtwin.dynamics.nonlinear import NonlinearSimulator  # noqa: PLC0415  # numba only here
    from railtwin.dynamics.nonlinear.events import ContactEvents  # noqa: PLC0415
    from railtwin.dynamics.nonlinear.presets import build_nonlinear  # noqa: PLC0415
    from railtwin.dynamics.nonlinear.route import Route  # noqa: PLC0415
    from railtwin.dynamics.nonlinear.system import PacejkaTyre  # noqa: PLC0415

    route = Route.from_csv(args.route) if args.route is not None else None
    model = build_nonlinear(preset, route)
    sim = NonlinearSimulator(model, excitation, sample_rate=args.rate, seed=args.seed)
    system = sim.model.system
    tyres = [i for i, e in enumerate(system.elements) if isinstance(e, PacejkaTyre)]
    return sim, tyres, ContactEvents(system)


def _events_summary(contacts: ContactEvents) -> dict[str, object]:
    """Counts of the lift-offs and impacts of a run, and the first of them (time and place)."""
    contacts.finish()
    return {
        'lift_off': sum(e.kind == 'lift_off' for e in contacts.events),
        'impact': sum(e.kind == 'impact' for e in contacts.events),
        'first': [
            {
                'element': e.element,
                'kind': e.kind,
                'start_s': e.start_s,
                'end_s': e.end_s,
                'start_m': e.start_m,
                'peak_force_n': e.peak_force_n,
            }
            for e in sorted(contacts.events, key=lambda e: e.start_s)[:EVENTS_SHOWN]
        ],
    }


def _mean(values: list[float]) -> float | None:
    return float(np.mean(values)) if values else None


def run(args: argparse.Namespace) -> int:
    """Simulate and write the bag; print a summary."""
    preset = preset_from_args(args)
    plan = _plan(args)
    excitation = default_excitation(preset, seed=args.seed)
    nonlinear = preset.model in NONLINEAR_MODELS  # lift-off is modelled there: 0 N is physical
    sim, tyres, contacts = _simulator(preset, excitation, args)
    layout = load_layout()
    chunk = max(args.block_size, round(CHUNK_S * args.rate) // args.block_size * args.block_size)
    sumsq = np.zeros(len(sim.outputs))
    floors = {k: j for j, k in enumerate(sim.outputs) if k[0].startswith('floor/')}
    ride = {
        k: SperlingWindows(args.rate, SPERLING_WINDOW_S, 'vertical' if k[1] == 'z' else 'lateral')
        for k in floors
    }
    min_load = np.inf
    meta = {
        'preset': preset.name,
        'overrides': {p.key: p.value for p in preset.params.values() if p.overridden},
        'seed': args.seed,
        'excitation': list(excitation.description),
        'route': str(args.route) if args.route is not None else None,
        'synthetic': True,
    }
    with (
        BagWriter(args.out, storage=args.storage) as bag,
        progress(plan.duration, desc='simulate', enabled=False if args.json else None) as bar,
    ):
        bag.set_metadata('railtwin.simulation', json.dumps(meta))
        done = 0
        while done < plan.n_samples:
            n = min(chunk, plan.n_samples - done)
            block = sim.step(n, plan.profile)
            _write_chunk(bag, block, layout, args)
            sumsq += np.sum(block.accel**2, axis=0)
            for key, j in floors.items():
                ride[key].push(block.accel[:, j])
            element_force = getattr(block, 'element_force', None)  # a NonlinearBlock
            if element_force is not None:
                min_load = min(min_load, float(np.min(element_force[:, tyres])))
                if contacts is not None:
                    contacts.push(block)  # type: ignore[arg-type]  # a NonlinearBlock
            elif block.wheel_load is not None:
                min_load = min(min_load, float(np.min(block.wheel_load)))
            done += n
            bar.update(n / args.rate)
        counts = dict(bag.counts)
    rms = {
        f'{loc} {axis}': float(np.sqrt(v / plan.n_samples))
        for (loc, axis), v in zip(sim.outputs, sumsq, strict=True)
    }
    summary = {
        'bag': str(args.out),
        'synthetic': True,
        'preset': preset.name,
        'duration_s': plan.n_samples / args.rate,
        'samples': plan.n_samples,
        'sample_rate_hz': args.rate,
        'distance_m': sim.distance,
        'excitation': list(excitation.description),
        'overrides': meta['overrides'],
        'route': meta['route'],
        'messages': counts,
        'rms_mps2': rms,
        'sperling_wz': {
            f'{loc} {axis}': {
                'windows': len(w.values),
                'mean': _mean(w.values),
                'max': max(w.values, default=None),
            }
            for (loc, axis), w in ride.items()
        },
        'min_wheel_load_n': min_load,
        'lift_off': min_load <= 0.0 if nonlinear else min_load < 0.0,
        'engine': 'nonlinear' if nonlinear else 'linear',
    }
    if contacts is not None:
        summary['contact_events'] = _events_summary(contacts)
    if min_load < 0.0 and not nonlinear:
        sys.stderr.write(
            f'railtwin simulate: warning: a wheel load went negative ({min_load:.4g} N): the linear '
            'contact model is not valid there (tyre lift-off / loss of contact)\n'
        )
    if args.json:
        print_json(summary)
        return 0
    print(
        f'wrote {args.out} (synthetic, simulated): {plan.n_samples} samples at {args.rate:g} Hz, '
        f'{sim.distance:.1f} m, '
        f'{sum(counts.values())} messages'
    )
    print_table(['channel', 'rms (m/s^2)'], [[k, v] for k, v in rms.items()])
    return 0
