"""The CSV writer: every number reads back exactly, blocks stream, the file appears whole or not at all."""

from __future__ import annotations

import csv

import numpy as np
import pytest

from spacearm_pin.csv_table import format_block, write_csv_blocks, write_table_csv

from .cases import SEED, rng


def test_every_number_reads_back_exactly():
    gen = rng(50)
    values = gen.normal(size=30_000) * 10.0 ** gen.integers(-300, 300, size=30_000)
    values = np.concatenate([values, [0.0, -0.0, 1.0, -1.0, 5e-324, 1.7976931348623157e308, 0.1, 1e-5, 1e16]])
    table = values[: len(values) // 3 * 3].reshape(-1, 3)
    rows = list(csv.reader(format_block(table).decode().splitlines()))
    back = np.array([[float(cell) for cell in row] for row in rows])
    assert back.shape == table.shape
    bad = np.flatnonzero((back != table).any(axis=1))
    assert bad.size == 0, f"seed {SEED}: row {bad[:1]} {table[bad[:1]]} read back as {back[bad[:1]]}"


def test_non_finite_numbers_are_written_as_python_reads_them():
    text = format_block(np.array([[np.nan, np.inf, -np.inf, 2.5]])).decode()
    assert text == "nan,inf,-inf,2.5\n"
    assert format_block(np.zeros((0, 4))) == b""


def test_blocks_stream_into_one_file(tmp_path):
    gen = rng(51)
    blocks = [gen.normal(size=(n, 4)) for n in (3, 0, 5, 1)]
    out = write_csv_blocks(tmp_path / "t.csv", ["a", "b", "c", "d"], lambda: iter(blocks))
    back = np.loadtxt(out, delimiter=",", skiprows=1)
    np.testing.assert_array_equal(back, np.concatenate(blocks))
    assert out.read_text().splitlines()[0] == "a,b,c,d"


def test_a_failing_block_leaves_no_file(tmp_path):
    target = tmp_path / "t.csv"

    def blocks():
        yield np.ones((2, 2))
        raise RuntimeError("the computation failed")

    with pytest.raises(RuntimeError):
        write_csv_blocks(target, ["a", "b"], blocks)
    assert list(tmp_path.iterdir()) == []


def test_a_whole_table(tmp_path):
    table = np.arange(12, dtype=float).reshape(4, 3) / 7
    np.testing.assert_array_equal(np.loadtxt(write_table_csv(tmp_path / "w.csv", ["x", "y", "z"], table),
                                             delimiter=",", skiprows=1), table)  # fmt: skip


@pytest.mark.parametrize("shape", [(1, 1), (1, 5), (7, 1), (50, 18)])
def test_the_text_is_each_cells_shortest_form(shape):
    """Row by row, cell by cell (orjson on one float at a time): the same bytes as the flat serialisation."""
    import orjson

    gen = rng(52)
    table = gen.normal(size=shape) * 10.0 ** gen.integers(-8, 8, size=shape)
    expected = b"".join(b",".join(orjson.dumps(float(x)) for x in row) + b"\n" for row in table)
    assert format_block(table) == expected, f"seed {SEED}, shape {shape}"


def test_a_table_without_columns_is_its_empty_rows():
    """Found by review: the flat serialisation's comma step was zero for a table of no column."""
    import io

    from spacearm_pin.csv_table import CsvTableWriter

    handle = io.BytesIO()
    writer = CsvTableWriter(handle, [])
    writer.write(np.zeros((3, 0)))
    assert handle.getvalue() == b"\n\n\n\n" and writer.rows == 3  # the empty header, then three empty rows
