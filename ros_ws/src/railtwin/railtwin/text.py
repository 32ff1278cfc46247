"""Text from files, made safe for a terminal line: no control bytes, bounded length.

A file name, a variable name or a cell of a broken file can hold anything: control
characters that move the cursor or clear the screen, bytes that are not text, or half a
megabyte without a line break. Every such piece goes through :func:`printable` before it
is part of a message.
"""

from __future__ import annotations

from pathlib import Path

#: Longest piece of file content echoed in one message (characters).
ECHO_LIMIT = 60


def printable(text: str | bytes, limit: int | None = ECHO_LIMIT) -> str:
    r"""``text`` with control and undecodable characters escaped, cut to ``limit`` characters.

    Escapes follow Python's ``\xNN`` / ``\uNNNN`` notation, so that what is shown can be
    searched for in a hex dump; a cut text ends in ``...`` and says how long it was.
    """
    if isinstance(text, bytes):
        text = text.decode('utf-8', errors='backslashreplace')
    out = []
    for ch in text:
        code = ord(ch)
        if ch == '\t' or (ch.isprintable() and not 0xDC80 <= code <= 0xDCFF):  # noqa: PLR2004
            out.append(ch)
        elif 0xDC80 <= code <= 0xDCFF:  # noqa: PLR2004  # a byte kept by surrogateescape
            out.append(f'\\x{code - 0xDC00:02x}')
        elif code < 0x100:  # noqa: PLR2004
            out.append(f'\\x{code:02x}')
        else:
            out.append(f'\\u{code:04x}')
    safe = ''.join(out)
    if limit is not None and len(safe) > limit:
        return f'{safe[: max(limit - 3, 0)]}... ({len(text)} characters)'
    return safe


def read_text_file(path: Path, what: str, error: type[Exception]) -> str:
    """The UTF-8 text of a file; an unreadable or undecodable one raises ``error``.

    The message is one line: ``<path>: cannot read <what>: <reason>``.
    """
    try:
        return path.read_text(encoding='utf-8')
    except (OSError, UnicodeDecodeError) as err:
        msg = f'{path}: cannot read {what}: {err}'
        raise error(msg) from err
