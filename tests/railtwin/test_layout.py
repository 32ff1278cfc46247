"""The sensor layout: the bundled 39-channel table and the refusal of malformed files."""

from __future__ import annotations

from pathlib import Path

import pytest
from railtwin.errors import LayoutError
from railtwin.layout import STANDARD_GRAVITY, load_layout, parse_layout
from railtwin.topics import accel_topic, accel_topics, odom_topic, parse_accel_topic

EXPECTED_LOCATIONS = [
    'bogie1/axle1',
    'bogie1/axle2',
    'bogie1/frame',
    'bogie1/air_spring_left',
    'bogie1/air_spring_right',
    'bogie2/axle1',
    'bogie2/axle2',
    'bogie2/frame',
    'bogie2/air_spring_left',
    'bogie2/air_spring_right',
    'floor/mid',
    'floor/front',
    'floor/rear',
]

HEADER = 'channel,location,axis,direction,sensitivity_mv_per_g,inferred,description'


def test_bundled_layout_has_39_channels_in_13_triaxial_locations() -> None:
    layout = load_layout()
    assert [c.number for c in layout.channels] == list(range(1, 40))
    assert list(layout.locations) == EXPECTED_LOCATIONS
    for loc in layout.locations:
        assert [c.axis for c in layout.at(loc)] == ['x', 'y', 'z']


def test_sensitivities_follow_seed_002_table_2() -> None:
    layout = load_layout()
    # Axle boxes: -20 / 20 / -20 mV/g; every other location 100 / 100 / -100 mV/g.
    for loc in layout.locations:
        expected = (-20, 20, -20) if 'axle' in loc else (100, 100, -100)
        assert tuple(c.sensitivity_mv_per_g for c in layout.at(loc)) == expected, loc


def test_only_channels_25_to_30_are_inferred() -> None:
    inferred = [c.number for c in load_layout().channels if c.inferred]
    assert inferred == list(range(25, 31))


def test_volts_convert_with_the_signed_sensitivity() -> None:
    layout = load_layout()
    # 0.1 V on a -100 mV/g channel is -1 g along the vehicle axis.
    assert layout.channel(33).volts_to_mps2(0.1) == pytest.approx(-STANDARD_GRAVITY)
    assert layout.channel(2).volts_to_mps2(0.02) == pytest.approx(STANDARD_GRAVITY)


def test_topic_names_derive_from_the_layout() -> None:
    layout = load_layout()
    topics = accel_topics(layout, 'measured')
    assert topics['bogie2/air_spring_right'] == '/measured/bogie2/air_spring_right/accel'
    assert accel_topic('sim', 'floor/mid') == '/sim/floor/mid/accel'
    assert odom_topic('sim') == '/sim/odom'
    assert parse_accel_topic('/sim/floor/mid/accel') == ('sim', 'floor/mid')
    assert parse_accel_topic('/sim/odom') is None
    assert parse_accel_topic('/other/floor/mid/accel') is None


def _text(*rows: str) -> str:
    return '\n'.join(['# comment', HEADER, *rows]) + '\n'


GOOD = '1,floor/mid,x,longitudinal,100,false,mid floor'


@pytest.mark.parametrize(
    ('rows', 'match'),
    [
        (
            (GOOD, '1,floor/mid,y,lateral,100,false,again'),
            r'bad\.csv:4: duplicate channel 1 \(first on line 3\)',
        ),
        (('1,floor/mid,w,lateral,100,false,x',), r"bad\.csv:3: unknown axis 'w'"),
        (('1,floor/mid,x,longitudinal,,false,x',), r"bad\.csv:3: field 'sensitivity_mv_per_g' is empty"),
        (('1,floor/mid,x,longitudinal,100,false',), r'bad\.csv:3: expected 7 fields, found 6'),
        (
            ('1,floor/mid,x,longitudinal,abc,false,x',),
            r"bad\.csv:3: sensitivity_mv_per_g 'abc' is not a number",
        ),
        (('1,floor/mid,x,longitudinal,0,false,x',), r'bad\.csv:3: sensitivity_mv_per_g must not be zero'),
        (('one,floor/mid,x,longitudinal,100,false,x',), r"bad\.csv:3: channel 'one' is not an integer"),
        (('1,floor/mid,x,vertical,100,false,x',), r"bad\.csv:3: direction 'vertical' does not match axis x"),
        (('1,floor/mid,x,longitudinal,100,maybe,x',), r'bad\.csv:3: inferred must be true or false'),
        (
            (GOOD, '2,floor/mid,x,longitudinal,100,false,x'),
            r'bad\.csv:4: location floor/mid has axis x twice',
        ),
        (
            ('1,/floor,x,longitudinal,100,false,x',),
            r"bad\.csv:3: location '/floor' is not a relative topic name",
        ),
        ((), r'bad\.csv: layout file has a header but no channels'),
    ],
)
def test_malformed_layout_is_refused_naming_the_line(rows: tuple[str, ...], match: str) -> None:
    with pytest.raises(LayoutError, match=match):
        parse_layout(_text(*rows), source='bad.csv')


def test_missing_header_column_is_named() -> None:
    with pytest.raises(LayoutError, match=r'bad\.csv:1: header lacks column\(s\) inferred'):
        parse_layout('channel,location,axis,direction,sensitivity_mv_per_g,description\n', source='bad.csv')


def test_unreadable_layout_file_names_the_path(tmp_path: Path) -> None:
    missing = tmp_path / 'nope.csv'
    with pytest.raises(LayoutError, match=r'nope\.csv: cannot read layout file'):
        load_layout(missing)


def test_a_good_custom_layout_loads(tmp_path: Path) -> None:
    path = tmp_path / 'mine.csv'
    path.write_text(_text(GOOD, '2,floor/mid,z,vertical,-100,false,mid floor'), encoding='utf-8')
    layout = load_layout(path)
    assert layout.locations == ('floor/mid',)
    assert layout.find('floor/mid', 'z') == layout.channel(2)
    assert layout.find('floor/mid', 'y') is None
