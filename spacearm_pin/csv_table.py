"""Numeric CSV tables written fast and exactly: every number in its shortest round-trip form.

``np.savetxt`` formats every number through Python's ``%`` operator, about 0.4 us a number:
for a profile of 60 001 rows and 18 columns that was most of the command's time. Here a block
of rows is serialised by ``orjson`` (C, the Ryu algorithm: the shortest decimal that reads
back as the same double, so ``float(text) == value`` for every cell) as one flat JSON list
whose every C-th comma becomes a line end; about 5 times faster than ``savetxt`` and exact
where ``%.12g`` rounds to 12 digits.

:class:`CsvTableWriter` streams a table in blocks into one output file, atomically
(:func:`write_csv_blocks`, through :func:`~spacearm_pin.atomic.write_atomic`).
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Sequence
from pathlib import Path
from typing import IO

import numpy as np

#: Rows per block when a whole table is written (bounds the text held at once).
BLOCK_ROWS = 65_536
_COMMA, _LINE_FEED = ord(","), ord("\n")


def format_block(table: np.ndarray) -> bytes:
    """CSV rows (each ending in a line feed) of a 2-D float table, numbers in shortest round-trip form.

    Args:
        table: numbers, shape (N, C); non-finite ones are written ``nan``, ``inf``, ``-inf``.

    Returns:
        The rows as ASCII bytes in orjson's shortest form (``1.5``, ``-0.0``, ``0.00001``,
        ``2.9947009473236547e-6``, ``2.5e+20``; Python's repr for a table holding nan or inf):
        what ``float()``, ``numpy.loadtxt`` and spreadsheets read back exactly.
    """
    table = np.ascontiguousarray(table, dtype=np.float64)
    if table.ndim != 2:
        raise ValueError(f"expected a 2-D table, got shape {table.shape}")
    if table.shape[0] == 0 or table.shape[1] == 0:
        return b"\n" * table.shape[0]
    if not np.all(np.isfinite(table)):  # JSON has no nan or inf: Python's repr writes them
        return "".join(",".join(map(repr, row)) + "\n" for row in table.tolist()).encode()
    return bytes(_rows_view(table)) + b"\n"


def _rows_view(table: np.ndarray) -> memoryview:
    """The rows of a finite C-contiguous 2-D table without the last line end, as a view of the text.

    The table is serialised flat (``[a,b,c,d]``) and every C-th comma becomes a line end in place,
    one byte for one: replacing ``],[`` of the 2-D form by a line end rebuilt the whole text (14-24 ms
    less for 60 001 rows of 18 numbers in a fresh process, ``python tools/csv_formatting.py``; the
    comma mask and the text's writable copy take about 1.4 times the text's size besides it).
    """
    if table.shape[1] == 0:
        return memoryview(b"\n" * (table.shape[0] - 1))
    import orjson

    text = bytearray(orjson.dumps(table.reshape(-1), option=orjson.OPT_SERIALIZE_NUMPY))
    characters = np.frombuffer(text, dtype=np.uint8)
    commas = np.flatnonzero(characters == _COMMA)  # no number's text holds one
    characters[commas[table.shape[1] - 1 :: table.shape[1]]] = _LINE_FEED
    return memoryview(text)[1:-1]  # "[a,b\nc,d]": the rows between the brackets


class CsvTableWriter:
    """A CSV table written block by block into an open binary file.

    Args:
        handle: the file, opened for writing bytes.
        columns: the header's column names.
    """

    def __init__(self, handle: IO[bytes], columns: Sequence[str]):
        self.handle = handle
        self.columns = list(columns)
        self.rows = 0
        handle.write((",".join(self.columns) + "\n").encode())

    def write(self, block: np.ndarray) -> None:
        """Append rows, shape (N, len(columns))."""
        block = np.asarray(block, dtype=float)
        if block.ndim != 2 or block.shape[1] != len(self.columns):
            raise ValueError(f"expected rows of {len(self.columns)} numbers, got shape {block.shape}")
        if block.shape[0] and np.all(np.isfinite(block)):
            self.handle.write(_rows_view(np.ascontiguousarray(block)))
            self.handle.write(b"\n")
        else:
            self.handle.write(format_block(block))
        self.rows += block.shape[0]


def write_csv_blocks(path: str | Path, columns: Sequence[str], blocks: Callable[[], Iterable[np.ndarray]]) -> Path:
    """Write a CSV table atomically from blocks of rows (a temporary file, then a rename).

    Args:
        path: the output file (devices such as ``/dev/null`` are written in place).
        columns: column names.
        blocks: a function returning the blocks, each shape (N_i, len(columns)); called once,
            while the temporary file is open (so that the blocks are computed as they are written).

    Returns:
        The path written.
    """
    from .atomic import write_atomic

    def write(tmp: Path) -> None:
        with open(tmp, "wb", buffering=1 << 20) as handle:
            writer = CsvTableWriter(handle, columns)
            for block in blocks():
                writer.write(block)

    return write_atomic(path, write)


def write_table_csv(path: str | Path, columns: Sequence[str], table: np.ndarray) -> Path:
    """Write a numeric table, shape (N, len(columns)), as CSV with a header, atomically."""
    table = np.asarray(table, dtype=float)
    return write_csv_blocks(
        path, columns, lambda: (table[i : i + BLOCK_ROWS] for i in range(0, max(len(table), 1), BLOCK_ROWS))
    )
