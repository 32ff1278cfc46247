"""``run_status``: one status line per second of a running twin session, and a final summary.

Watches ``/measured/odom``, the low-band spectra of one channel on ``/analysis/spectrum``
(measured and twin), ``/analysis/detections`` and ``/analysis/calibration``, and prints, once per
wall second, the speed, the dominant frequency of the watched channel in the measurement and in
the twin, how the twin's amplitude there compares with the measurement's (twin over measured at
the measured dominant line of the latest spectra: 1 is agreement), the online calibration's
state (values settled so far, when analysis_node calibrates) and the active findings. On
shutdown it prints the findings that were active at the end as one JSON line
(``{"findings": [...]}``).
"""

from __future__ import annotations

import json
import math
import sys
from typing import Any

import numpy as np
from nav_msgs.msg import Odometry
from railtwin.analysis.config import LOW_BAND
from railtwin.topics import CALIBRATION_TOPIC, DETECTION_TOPIC, SPECTRUM_TOPIC
from railtwin.units import mps_to_kmh
from railtwin_msgs.msg import Detection, Spectrum
from rclpy.clock import Clock
from rclpy.clock_type import ClockType
from rclpy.node import Node
from std_msgs.msg import String

from railtwin_ros.lifecycle import run_node
from railtwin_ros.params import ParamSpec, declare
from railtwin_ros.qos import LATCHED_QOS

SPECS = (
    ParamSpec(
        'channel',
        33,
        'layout channel whose dominant frequency is shown (33: floor/mid z)',
        minimum=1,
        read_only=True,
    ),
    ParamSpec('odom_topic', '/measured/odom', 'odometry of the run', read_only=True),
    ParamSpec('period', 1.0, 'wall time between status lines (s)', minimum=0.1, read_only=True),
)


def _value(value: float, fmt: str, width: int) -> str:
    return format(value, fmt).rjust(width) if math.isfinite(value) else '--'.rjust(width)


def status_line(  # noqa: PLR0917  # one line's fields
    speed_mps: float,
    channel: int,
    f_measured: float,
    f_twin: float,
    active: list[str],
    ratio: float = math.nan,
    calibration: str = '',
) -> str:
    """``v= 20.1 km/h  ch33 dominant: measured  3.45 Hz, twin  3.47 Hz  twin/measured 0.34  ...``.

    ``--`` before data; ``calibration`` is left out when empty (no online calibration).
    """
    calibrated = f'  calibration: {calibration}' if calibration else ''
    return (
        f'v={_value(mps_to_kmh(speed_mps), ".1f", 5)} km/h  ch{channel} dominant: measured '
        f'{_value(f_measured, ".2f", 5)} Hz, twin {_value(f_twin, ".2f", 5)} Hz  '
        f'twin/measured {_value(ratio, ".2f", 4)}{calibrated}  active: {", ".join(active) or "none"}'
    )


def amplitude_ratio(measured: Spectrum | None, twin: Spectrum | None) -> float:
    """Twin over measured amplitude at the measured dominant line (NaN without both spectra)."""
    if measured is None or twin is None or not len(measured.amplitude) or not len(twin.amplitude):
        return math.nan
    f = measured.dominant_frequency
    i = int(np.argmin(np.abs(np.asarray(measured.frequencies) - f)))
    j = int(np.argmin(np.abs(np.asarray(twin.frequencies) - f)))
    a = float(measured.amplitude[i])
    return float(twin.amplitude[j]) / a if a > 0 else math.nan


def calibration_state(record: dict[str, Any] | None) -> str:
    """The online calibration in a few words: what settled after how much signal."""
    if record is None:
        return ''
    settled = record.get('settled', [])
    after = f'after {float(record.get("seconds", 0.0)):.0f} s'
    return f'{len(settled)} value(s) settled {after}' if settled else f'nothing settled {after}'


class RunStatus(Node):
    """Prints what the session is doing."""

    def __init__(self) -> None:
        super().__init__('run_status')
        p = declare(self, SPECS)
        self._channel = int(p['channel'])
        self._speed = math.nan
        self._stamp_s = math.nan
        self._latest: dict[str, Spectrum] = {}
        self._active: dict[tuple[str, str, str], Detection] = {}
        self._calibration: dict[str, Any] | None = None
        self.create_subscription(Odometry, p['odom_topic'], self._on_odom, 10)
        self.create_subscription(Spectrum, SPECTRUM_TOPIC, self._on_spectrum, 100)
        self.create_subscription(Detection, DETECTION_TOPIC, self._on_detection, LATCHED_QOS)
        self.create_subscription(String, CALIBRATION_TOPIC, self._on_calibration, LATCHED_QOS)
        self.create_timer(float(p['period']), self._print, clock=Clock(clock_type=ClockType.STEADY_TIME))

    def _on_odom(self, msg: Odometry) -> None:
        self._speed = msg.twist.twist.linear.x
        self._stamp_s = msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9

    def _on_spectrum(self, msg: Spectrum) -> None:
        if msg.channel == self._channel and msg.band == LOW_BAND.name:
            self._latest[msg.source] = msg

    def _on_calibration(self, msg: String) -> None:
        try:
            self._calibration = json.loads(msg.data)
        except ValueError:
            self.get_logger().warning('calibration: a record that is not JSON', throttle_duration_sec=30.0)

    def _on_detection(self, msg: Detection) -> None:
        key = (msg.source, msg.kind_name, msg.label)
        if msg.state == Detection.STATE_ACTIVE:
            self._active[key] = msg
        else:
            self._active.pop(key, None)

    def _print(self) -> None:
        kinds = sorted({f'{k[1]} ({k[0]})' for k in self._active})
        measured, twin = self._latest.get('measured'), self._latest.get('sim')
        line = status_line(
            self._speed,
            self._channel,
            measured.dominant_frequency if measured is not None else math.nan,
            twin.dominant_frequency if twin is not None else math.nan,
            kinds,
            amplitude_ratio(measured, twin),
            calibration_state(self._calibration),
        )
        sys.stdout.write(line + '\n')
        sys.stdout.flush()

    def findings(self) -> list[dict[str, Any]]:
        """The findings active now, strongest first."""
        rows = [
            {
                'source': d.source,
                'kind': d.kind_name,
                'label': d.label,
                'frequency_hz': d.frequency,
                'wavelength_m': d.wavelength,
                'order': d.order,
                'speed_min_kmh': mps_to_kmh(d.speed_min),
                'speed_max_kmh': mps_to_kmh(d.speed_max),
                'mode_kind': d.mode_kind,
                'mode_frequency_hz': d.mode_frequency,
                'confidence': d.confidence,
                'summary': d.summary,
            }
            for d in self._active.values()
        ]
        return sorted(rows, key=lambda r: -float(r['confidence']))

    def close(self) -> None:
        """Print the final findings as one JSON line."""
        sys.stdout.write(json.dumps({'findings': self.findings()}, allow_nan=True) + '\n')
        sys.stdout.flush()


def main(args: list[str] | None = None) -> None:
    """Entry point of ``ros2 run railtwin_ros run_status``."""
    sys.exit(run_node(RunStatus, args))
