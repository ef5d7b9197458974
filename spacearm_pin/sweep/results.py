"""A sweep's rows on disk: a Parquet part per finished chunk, then one table (Parquet and CSV).

While a sweep runs, ``RESULTS.parquet.parts/`` holds ``sweep.json`` (what the sweep is: its
spec's fingerprint and columns) and a ``chunk-FIRST-LAST.parquet`` per finished chunk, each
written to a temporary and renamed (:func:`~spacearm_pin.atomic.write_atomic`, at once even
inside the command's all-or-nothing block): an interrupted sweep (Ctrl-C, a killed process,
a scheduler gone) keeps every finished chunk, and a part is whole or absent. ``--resume``
reads the parts and computes only the samples no part holds. At the end the parts are joined,
sorted by sample, written as ``RESULTS.parquet`` and ``RESULTS.csv``, and what the sweep wrote in
the parts folder is removed, then the folder if nothing else is in it.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from ..exceptions import SpacearmError
from .commands import BOOLEAN

#: The part folder's description file.
DESCRIPTION = "sweep.json"
#: What writes the part folders (a folder without it is not ours).
GENERATOR = "spacearm sweep"
#: The names of the finished chunks' parts.
PART_GLOB = "chunk-*.parquet"


class ResumeError(SpacearmError):
    """A part folder that does not belong to this sweep, or ``--resume`` without one.

    Attributes:
        folder: the part folder.
        reason: what is wrong and how to go on.
    """

    def __init__(self, folder: str | Path, reason: str):
        self.folder, self.reason = str(folder), reason
        super().__init__(f"{folder}: {reason}")


def fingerprint(description: dict[str, Any]) -> str:
    """A digest of what determines the rows (the job and the samples)."""
    return hashlib.sha256(json.dumps(description, sort_keys=True, default=repr).encode()).hexdigest()


def _type(column: str):
    import pyarrow as pa

    if column in ("sample",):
        return pa.int64()
    if column in ("error", "warning"):
        return pa.string()
    if column in BOOLEAN:
        return pa.bool_()
    return pa.float64()


def schema(columns: Sequence[str]):
    """The Parquet schema of the rows: ``sample`` int64, ``error``/``warning`` strings, booleans, floats."""
    import pyarrow as pa

    return pa.schema([(c, _type(c)) for c in columns])


def table_of(rows: Sequence[dict[str, Any]], columns: Sequence[str]):
    """Rows (dicts) as a :class:`pyarrow.Table` with :func:`schema`."""
    import pyarrow as pa

    return pa.Table.from_pylist([{c: row.get(c) for c in columns} for row in rows], schema=schema(columns))


class PartStore:
    """The part folder of a sweep writing ``out`` (see the module docstring).

    Args:
        out: the final Parquet file.
        columns: the rows' columns.
        key: :func:`fingerprint` of the sweep.
        samples: every sample's parameters (column -> value), in order: a part's rows must be
            samples of this sweep with these parameters (``None``: not checked).
    """

    def __init__(self, out: str | Path, columns: Sequence[str], key: str,
                 samples: Sequence[dict[str, Any]] | None = None):  # fmt: skip
        self.out = Path(out)
        self.folder = self.out.with_name(self.out.name + ".parts")
        self.columns, self.key, self.samples = list(columns), key, samples

    def _description(self) -> dict[str, Any] | None:
        from ..atomic import input_problem

        if input_problem(self.folder / DESCRIPTION) is not None:  # a FIFO there would block the read
            return None
        try:
            data = json.loads((self.folder / DESCRIPTION).read_text(encoding="utf-8"))
        except (OSError, ValueError):
            return None
        return data if isinstance(data, dict) and data.get("generator") == GENERATOR else None

    def open(self, resume: bool) -> set[int]:
        """Start (or, with ``resume``, continue) the part folder; the samples already done.

        Raises:
            ResumeError: ``resume`` without a part folder of this sweep; a part folder there
                without ``resume``; a folder that is not a sweep's.
        """
        from ..atomic import at_once, write_text_atomic

        exists = self.folder.exists() or self.folder.is_symlink()
        description = self._description() if exists else None
        if exists and description is None:
            raise ResumeError(
                self.folder, "exists and is not a sweep's part folder: move it away or choose another --out"
            )
        if not resume:
            if exists:
                raise ResumeError(
                    self.folder, "holds an interrupted sweep's finished samples: add --resume to compute only the "
                    "missing ones (or remove the folder to start again)",
                )  # fmt: skip
            self.folder.mkdir()
            description = {"generator": GENERATOR, "fingerprint": self.key, "columns": self.columns}
            try:
                with at_once():
                    write_text_atomic(self.folder / DESCRIPTION, json.dumps(description, indent=2))
            except BaseException:  # a full disk: the empty folder just made would block the next run
                self.folder.rmdir()
                raise
            return set()
        if description is None:
            raise ResumeError(
                self.folder, "--resume: no interrupted sweep here (nothing to resume); leave --resume out"
            )
        if description.get("fingerprint") != self.key:
            raise ResumeError(
                self.folder, "--resume: these parts are of another sweep (its spec, options, inputs or samples "
                "differ); resume with the same spec, or remove the folder to start again",
            )  # fmt: skip
        return {int(i) for i in self.read().column("sample").to_pylist()}

    def write(self, rows: Sequence[dict[str, Any]]) -> Path:
        """Write one finished chunk's rows as a part (renamed into place at once)."""
        import pyarrow.parquet as pq

        from ..atomic import at_once, write_atomic

        first, last = rows[0]["sample"], rows[-1]["sample"]
        table = table_of(rows, self.columns)
        with at_once():
            return write_atomic(
                self.folder / f"chunk-{first:09d}-{last:09d}.parquet", lambda tmp: pq.write_table(table, tmp)
            )

    def read(self):
        """Every part's rows, sorted by sample, one row per sample."""
        import pyarrow as pa
        import pyarrow.compute as pc

        parts = [self._read_part(p) for p in sorted(self.folder.glob(PART_GLOB))]
        table = pa.concat_tables(parts) if parts else schema(self.columns).empty_table()
        table = table.take(pc.sort_indices(table, [("sample", "ascending")]))
        samples = table.column("sample").to_pylist()
        keep = [i for i, s in enumerate(samples) if i == 0 or samples[i - 1] != s]  # a chunk run twice: once
        return table.take(keep) if len(keep) != len(samples) else table

    def _read_part(self, part: Path):
        """One part's rows; a part that is not one of ours (unreadable, other columns) is a :class:`ResumeError`."""
        import pyarrow as pa
        import pyarrow.parquet as pq

        try:
            table = pq.read_table(part, schema=schema(self.columns))
        except (OSError, ValueError, pa.ArrowException) as exc:
            reason = str(exc).splitlines()[0] if str(exc).strip() else type(exc).__name__
            raise ResumeError(part, f"is not a part of this sweep ({reason}); move it out of {self.folder.name} "
                              "(its sample(s) are then computed again)") from None  # fmt: skip
        if table.column_names != self.columns or table.column("sample").null_count:
            raise ResumeError(part, f"is not a part of this sweep (its columns differ); move it out of "
                              f"{self.folder.name} (its sample(s) are then computed again)")  # fmt: skip
        problem = self._sample_problem(table)
        if problem is not None:
            raise ResumeError(part, f"is not a part of this sweep ({problem}); move it out of {self.folder.name} "
                              "(its sample(s) are then computed again)")  # fmt: skip
        return table

    def _sample_problem(self, table) -> str | None:
        """Why a part's rows are not samples of this sweep (a sample number or parameter differs), or ``None``."""
        if self.samples is None:
            return None
        count = len(self.samples)
        parameters = {c: table.column(c).to_pylist() for c in (self.samples[0] if count else ())}
        for row, number in enumerate(table.column("sample").to_pylist()):
            if not 0 <= number < count:
                return f"sample {number}, expected 0 to {count - 1}"
            for column, value in self.samples[number].items():
                if parameters[column][row] != value:
                    return f"sample {number} has {column} = {parameters[column][row]!r}, this sweep's is {value!r}"
        return None

    def remove(self) -> None:
        """Remove what the sweep wrote in the part folder (ours: it has our description), then the folder if empty.

        Only regular files named ``sweep.json`` and ``chunk-*.parquet`` go: anything else put there
        (a file, a symbolic link), and a part folder that is a symbolic link, stay.
        """
        if self._description() is None:
            return
        for path in [*self.folder.glob(PART_GLOB), self.folder / DESCRIPTION]:
            if not path.is_symlink() and path.is_file():  # a link put there is not ours
                path.unlink()
        if not self.folder.is_symlink():
            with contextlib.suppress(OSError):  # not empty: a file of the user's is kept
                self.folder.rmdir()


def write_results(table, parquet: str | Path, csv: str | Path | None) -> None:
    """Write the joined table as Parquet and CSV (numbers in their shortest exact form, empty for NaN/none)."""
    import pyarrow.parquet as pq

    from ..atomic import write_atomic

    write_atomic(parquet, lambda tmp: pq.write_table(table, tmp))
    if csv is None:
        return
    columns = table.column_names
    data = [table.column(c).to_pylist() for c in columns]

    def cell(value: Any) -> str:
        if value is None:
            return ""
        if isinstance(value, bool):
            return "true" if value else "false"
        if isinstance(value, float):
            return "" if math.isnan(value) else repr(value)
        if isinstance(value, str):
            return '"' + value.replace('"', '""') + '"' if any(ch in value for ch in ',"\n\r') else value
        return str(value)

    def write(tmp: Path) -> None:
        with open(tmp, "w", encoding="utf-8", newline="") as handle:
            handle.write(",".join(columns) + "\n")
            for i in range(table.num_rows):
                handle.write(",".join(cell(col[i]) for col in data) + "\n")

    write_atomic(csv, write)
