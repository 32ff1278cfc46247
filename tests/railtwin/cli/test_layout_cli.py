"""``railtwin layout`` prints the layout; a bad layout file is one line on stderr and exit 2."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from railtwin.cli.main import main


def test_layout_json_lists_39_channels_and_the_topics(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(['layout', '--json']) == 0
    data = json.loads(capsys.readouterr().out)
    assert len(data['channels']) == 39
    floor = next(loc for loc in data['locations'] if loc['location'] == 'floor/mid')
    assert floor['measured_topic'] == '/measured/floor/mid/accel'
    assert floor['channels'] == [31, 32, 33]


def test_layout_table_marks_inferred_channels(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(['layout']) == 0
    lines = capsys.readouterr().out.splitlines()
    inferred = [line.split()[0] for line in lines if line.rstrip().endswith('inferred')]
    assert inferred == [str(n) for n in range(25, 31)]


def test_bad_layout_file_is_one_line_and_exit_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    bad = tmp_path / 'bad.csv'
    bad.write_text(
        'channel,location,axis,direction,sensitivity_mv_per_g,inferred,description\n'
        '1,floor/mid,q,longitudinal,100,false,x\n',
        encoding='utf-8',
    )
    assert main(['layout', '--layout', str(bad)]) == 2
    captured = capsys.readouterr()
    assert captured.out == ''
    assert captured.err.count('\n') == 1
    assert "bad.csv:2: unknown axis 'q'" in captured.err
