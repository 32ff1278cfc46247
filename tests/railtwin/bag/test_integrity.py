"""Bags railtwin writes carry chunk CRCs, damage is an error on read, metadata is checked.

Regression cases of issue 13: 8 (damage in a chunk gave a zstd traceback), 9 (a topic name that
is not a string gave a TypeError), 12 (chunk CRC 0 let damage pass: analyze lost blocks silently
and recover counted altered messages as good), 13 (a topic renamed in metadata.yaml was
analysed as missing, exit 0). The blocks are SYNTHETIC noise (helpers.block).
"""

from __future__ import annotations

import zlib
from pathlib import Path

import pytest
import zstandard
from mcap.reader import make_reader
from mcap.records import Chunk
from mcap.stream_reader import StreamReader
from railtwin.bag import BagReader, BagWriter, recover
from railtwin.bag.writer import partial_path
from railtwin.cli.main import main
from railtwin.errors import BagError

from .helpers import block

TOPIC = '/measured/floor/mid/accel'
N = 40


def _write(path: Path, **kw: object) -> None:
    with BagWriter(path, chunk_size=16 * 1024, **kw) as w:  # type: ignore[arg-type]  # ~6 blocks a chunk
        for k in range(N):
            w.write_block(TOPIC, block(200 * k))
        w.set_metadata('synthetic', 'true')


@pytest.fixture(scope='module')
def bag(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp('integrity') / 'run'
    _write(path)
    return path


def _damaged(bag: Path, tmp_path: Path, how: str, chunk: int = 2) -> Path:
    """A copy of the bag with the middle of one chunk's compressed data damaged."""
    out = tmp_path / 'damaged'
    out.mkdir()
    (out / 'metadata.yaml').write_bytes((bag / 'metadata.yaml').read_bytes())
    data = bytearray((bag / 'run.mcap').read_bytes())
    with (bag / 'run.mcap').open('rb') as f:
        summary = make_reader(f).get_summary()
    assert summary is not None
    index = summary.chunk_indexes[chunk]
    middle = index.chunk_start_offset + index.chunk_length // 2
    if how == 'zeros':
        data[middle : middle + 64] = bytes(64)
    else:
        data[middle] ^= 0x10
    (out / 'run.mcap').write_bytes(bytes(data))
    return out


def _blocks(path: Path) -> list[int]:
    with BagReader(path) as reader:
        return [b.first_sample_index for _, b in reader.blocks()]


def test_every_chunk_of_a_written_bag_has_its_crc(bag: Path) -> None:
    with (bag / 'run.mcap').open('rb') as f:
        chunks = [r for r in StreamReader(f, emit_chunks=True).records if isinstance(r, Chunk)]
    assert len(chunks) > 3
    assert all(c.uncompressed_crc == zlib.crc32(zstandard.decompress(c.data)) for c in chunks)
    assert all(c.uncompressed_crc != 0 for c in chunks)


@pytest.mark.parametrize('how', ['zeros', 'bit'])
def test_damage_inside_a_chunk_is_an_error_not_fewer_blocks(bag: Path, tmp_path: Path, how: str) -> None:
    damaged = _damaged(bag, tmp_path, how)
    with pytest.raises(BagError, match=r'damaged.*cannot read messages') as err:
        _blocks(damaged)
    assert '\n' not in str(err.value)


def test_analyze_of_a_damaged_bag_is_one_line_and_exit_2(
    bag: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    damaged = _damaged(bag, tmp_path, 'zeros')
    code = main(['analyze', str(damaged), '--json'])
    captured = capsys.readouterr()
    assert code == 2
    assert len(captured.err.strip().splitlines()) == 1, captured.err
    assert 'checksum' in captured.err or 'cannot read messages' in captured.err
    assert captured.out == ''  # no partial result that looks complete


def test_recover_skips_a_corrupt_chunk_and_saves_only_good_messages(bag: Path, tmp_path: Path) -> None:
    damaged = _damaged(bag, tmp_path, 'bit')
    report = recover(damaged, tmp_path / 'fixed')
    assert report.corrupt_records == 1
    assert report.unverified_chunks == 0
    assert not report.truncated
    with BagReader(bag) as good:
        original = {b.first_sample_index: b for _, b in good.blocks()}
    with BagReader(tmp_path / 'fixed') as fixed:
        saved = [b for _, b in fixed.blocks()]
    assert 0 < len(saved) < N
    assert all(b.equals(original[b.first_sample_index]) for b in saved)  # nothing altered passes


def _fail_midway(path: Path, storage: str) -> None:
    with BagWriter(path, storage=storage) as w:  # type: ignore[arg-type]
        w.write_block(TOPIC, block(0))
        msg = 'midway'
        raise RuntimeError(msg)


@pytest.mark.parametrize('storage', ['mcap', 'sqlite3'])
def test_one_behaviour_for_names_and_metadata(tmp_path: Path, storage: str) -> None:
    path = tmp_path / 'run'
    writer = BagWriter(path, storage=storage)  # type: ignore[arg-type]
    with writer:
        writer.write_block(TOPIC, block(0))
        assert not path.exists()  # under the temporary name until complete
        assert partial_path(path).is_dir()
    assert not partial_path(path).exists()
    suffix = '.mcap' if storage == 'mcap' else '.db3'
    assert sorted(p.name for p in path.iterdir()) == ['metadata.yaml', f'run{suffix}']
    with BagReader(path) as reader:
        assert reader.message_counts == {TOPIC: 1}
    with pytest.raises(RuntimeError, match='midway'):
        _fail_midway(tmp_path / 'failed', storage)
    assert not (tmp_path / 'failed').exists()
    assert not partial_path(tmp_path / 'failed').exists()


def test_in_place_bag_shows_no_metadata_until_closed(tmp_path: Path) -> None:
    path = tmp_path / 'rec'
    with BagWriter(path, in_place=True, flush_interval=None) as w:
        w.write_block(TOPIC, block(0))
        w.flush()
        assert (path / 'rec.mcap').stat().st_size > 0
        assert not (path / 'metadata.yaml').exists()
    assert (path / 'metadata.yaml').exists()


def _with_metadata(bag: Path, tmp_path: Path, old: str, new: str) -> Path:
    out = tmp_path / 'edited'
    out.mkdir()
    (out / 'run.mcap').write_bytes((bag / 'run.mcap').read_bytes())
    text = (bag / 'metadata.yaml').read_text()
    assert old in text
    (out / 'metadata.yaml').write_text(text.replace(old, new))
    return out


@pytest.mark.parametrize(
    ('new', 'reason'),
    [
        ('name: 5', '5 is not a valid ROS topic name'),
        ('name: /x y', "'/x y' is not a valid ROS topic name"),
        ('name: /measured/floor/mid/acc', "lists '/measured/floor/mid/acc' that the file does not hold"),
    ],
)
def test_metadata_that_contradicts_itself_or_the_file_is_refused(
    bag: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str], new: str, reason: str
) -> None:
    edited = _with_metadata(bag, tmp_path, f'name: {TOPIC}', new)
    for argv in (['bag', 'info', str(edited)], ['analyze', str(edited)]):
        code = main(argv)
        captured = capsys.readouterr()
        assert code == 2
        lines = captured.err.strip().splitlines()
        assert len(lines) == 1, captured.err
        assert reason in lines[0]


def test_a_message_count_that_differs_from_the_file_is_refused(bag: Path, tmp_path: Path) -> None:
    edited = _with_metadata(bag, tmp_path, f'message_count: {N}\n', f'message_count: {N + 1}\n')
    with pytest.raises(BagError, match=f'lists {N + 1} messages on {TOPIC} but its file gave {N}'):
        BagReader(edited).__enter__()


def test_a_time_span_that_differs_from_the_file_is_noted_and_the_data_wins(bag: Path, tmp_path: Path) -> None:
    with BagReader(bag) as reader:
        start, end = reader.start_ns, reader.end_ns
        assert reader.notes == []
    edited = _with_metadata(
        bag, tmp_path, f'nanoseconds_since_epoch: {start}', f'nanoseconds_since_epoch: {start + 40}'
    )
    with BagReader(edited) as reader:
        assert (reader.start_ns, reader.end_ns) == (start, end)
        assert len(reader.notes) == 1
        assert 'starting_time and duration' in reader.notes[0]


def test_damage_in_the_summary_section_is_an_error(bag: Path, tmp_path: Path) -> None:
    """The schemas and channels readers decode with live in the summary, under its own CRC."""
    data = bytearray((bag / 'run.mcap').read_bytes())
    # The footer: summary_start, summary_offset_start (u64), summary_crc (u32), then the magic.
    start = int.from_bytes(data[-28:-20], 'little')
    data[start + 40] ^= 0x01  # inside the schema record
    out = tmp_path / 'damaged'
    out.mkdir()
    (out / 'metadata.yaml').write_bytes((bag / 'metadata.yaml').read_bytes())
    (out / 'run.mcap').write_bytes(bytes(data))
    with pytest.raises(BagError, match='damaged MCAP summary'):
        BagReader(out).__enter__()
    with pytest.raises(BagError, match='damaged MCAP summary'):
        BagReader(out / 'run.mcap').__enter__()  # a bare file too
