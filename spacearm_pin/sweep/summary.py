"""What a sweep's table says: per output its spread, the share past each limit, the worst sample.

Percentiles are numpy's (linear interpolation) over the samples that have the output (no
error, not NaN). A margin ``1 - value / limit`` below zero is past its limit; a ``verdict`` or
``within_limits`` that is false counts as past too. The worst sample is the one with the
smallest margin (any output's), else (``verify``) the largest ``worst_error``, else the
largest value of the first output.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from .commands import BOOLEAN

#: Percentiles of each output in the summary.
PERCENTILES = (5, 25, 50, 75, 95)
#: Output panels drawn by ``--plot`` (histograms), at most.
MAX_PLOTTED = 9
#: Swept parameters the smallest margin is drawn against, at most.
MAX_AGAINST = 3


def _numbers(values: Sequence[Any]) -> np.ndarray:
    return np.array([np.nan if v is None else float(v) for v in values], dtype=float)


def summarize(
    table, parameter_columns: Sequence[str], output_columns: Sequence[str], rerun: Callable[[dict], str] | None = None
) -> dict[str, Any]:
    """The summary of a joined table (JSON-ready).

    Args:
        table: the sweep's :class:`pyarrow.Table`, one row per sample.
        parameter_columns: its parameter columns.
        output_columns: its output columns.
        rerun: the command line that reruns a sample, from its parameters.
    """
    n = table.num_rows
    errors = table.column("error").to_pylist()
    failed = [(s, e) for s, e in zip(table.column("sample").to_pylist(), errors, strict=True) if e is not None]
    outputs: dict[str, Any] = {}
    margins: dict[str, np.ndarray] = {}
    for column in output_columns:
        values = table.column(column).to_pylist()
        if column in BOOLEAN:
            known = [v for v in values if v is not None]
            outputs[column] = {
                "samples": len(known),
                "share_false": (known.count(False) / len(known)) if known else None,
            }
            continue
        x = _numbers(values)
        ok = x[np.isfinite(x)]
        entry: dict[str, Any] = {"samples": int(ok.size)}
        if ok.size:
            entry.update({"min": float(ok.min()), **{f"p{p}": float(np.percentile(ok, p)) for p in PERCENTILES},
                          "max": float(ok.max())})  # fmt: skip
        if column.endswith("_margin") or "_margin_" in column:
            entry["share_past_limit"] = float(np.mean(ok < 0.0)) if ok.size else None
            margins[column] = x
        outputs[column] = entry
    worst = _worst(table, output_columns, margins)
    summary: dict[str, Any] = {
        "samples": n,
        "failed": len(failed),
        "first_errors": [{"sample": s, "error": e} for s, e in failed[:3]],
        "outputs": outputs,
    }
    if worst is not None:
        row = {c: table.column(c)[worst].as_py() for c in table.column_names}
        params = {c: row[c] for c in parameter_columns}
        summary["worst"] = {
            "sample": row["sample"],
            "why": worst_reason(row, margins, output_columns),
            "parameters": params,
            "outputs": {c: row[c] for c in output_columns},
            "command": None if rerun is None else rerun(params),
        }
    return summary


def _worst(table, output_columns: Sequence[str], margins: dict[str, np.ndarray]) -> int | None:
    if table.num_rows == 0:
        return None
    if margins:
        stacked = np.vstack(list(margins.values()))
        if np.any(np.isfinite(stacked)):
            smallest = np.nanmin(np.where(np.isfinite(stacked), stacked, np.inf), axis=0)
            return int(np.argmin(smallest))
    for column in ("worst_error", *output_columns):
        if column in output_columns and column not in BOOLEAN:
            x = _numbers(table.column(column).to_pylist())
            if np.any(np.isfinite(x)):
                return int(np.nanargmax(x))
    return None


def worst_reason(row: dict[str, Any], margins: dict[str, np.ndarray], output_columns: Sequence[str]) -> str:
    """Why a sample is the worst: its smallest margin, or its largest error."""
    known = {c: row[c] for c in margins if row[c] is not None and np.isfinite(row[c])}
    if known:
        column = min(known, key=lambda c: known[c])
        return f"smallest margin: {column} = {known[column]:.4g}"
    for column in ("worst_error", *output_columns):
        if column in output_columns and column not in BOOLEAN and row[column] is not None:
            return f"largest {column} = {row[column]:.4g}"
    return "no output"


def format_summary(summary: dict[str, Any], out: str) -> str:
    """Terminal text of :func:`summarize`."""
    lines = [f"{summary['samples']} samples ({summary['failed']} failed) in {out}"]
    lines += [f"  sample {e['sample']} failed: {e['error']}" for e in summary["first_errors"]]
    head = f"{'output':<22} {'min':>11} {'p5':>11} {'p50':>11} {'p95':>11} {'max':>11}  past limit"
    lines.append(head)
    for column, entry in summary["outputs"].items():
        if "share_false" in entry:
            share = entry["share_false"]
            lines.append(f"{column:<22} {'false in':>11} {'' if share is None else f'{share:.1%}':>11}")
            continue
        if not entry["samples"]:
            lines.append(f"{column:<22} {'(none)':>11}")
            continue
        cells = " ".join(f"{entry[k]:>11.4g}" for k in ("min", "p5", "p50", "p95", "max"))
        past = entry.get("share_past_limit")
        lines.append(f"{column:<22} {cells}  {'' if past is None else f'{past:.1%}'}")
    worst = summary.get("worst")
    if worst is not None:
        shown = ", ".join(
            f"{k} = {v:.6g}" if isinstance(v, float) else f"{k} = {v}" for k, v in worst["parameters"].items()
        )
        lines.append(f"worst: sample {worst['sample']} ({worst['why']}){': ' + shown if shown else ''}")
        if worst["command"]:
            lines.append(f"rerun: {worst['command']}")
    return "\n".join(lines)


def plot_sweep(table, parameter_columns: Sequence[str], output_columns: Sequence[str], path: str | Path) -> Path:
    """The outputs' distributions and the smallest margin of each sample against each swept parameter.

    Panels: the per-joint outputs of one kind overlaid (one histogram per joint), each other number
    output, then (when there are margins) each sample's smallest margin against up to
    :data:`MAX_AGAINST` swept parameters, the limit at zero.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ..atomic import write_atomic

    numeric = [c for c in output_columns if c not in BOOLEAN]
    groups: dict[str, list[str]] = {}
    for column in numeric:  # peak_torque_j1.. together
        head, _, tail = column.rpartition("_j")
        groups.setdefault(head if head and tail.isdigit() else column, []).append(column)
    margins = [c for c in numeric if "margin" in c]
    against = list(parameter_columns[:MAX_AGAINST]) if margins else []
    names = list(groups)[:MAX_PLOTTED]
    panels = len(names) + len(against)
    cols = min(3, max(1, panels))
    rows = max(1, -(-panels // cols))
    fig, axes = plt.subplots(rows, cols, figsize=(4.2 * cols, 3.2 * rows), squeeze=False)
    flat = list(axes.ravel())
    for ax, name in zip(flat, names, strict=False):
        drawn = False
        for column in groups[name]:
            x = _numbers(table.column(column).to_pylist())
            x = x[np.isfinite(x)]
            label = column if len(groups[name]) > 1 else None
            if not x.size:
                continue
            drawn = True
            if np.ptp(x) <= 1e-9 * max(1e-300, float(np.max(np.abs(x)))):  # all equal: a line at the value
                ax.axvline(float(x[0]), lw=2, label=label, color=None if label else "#4477aa")
            else:
                ax.hist(x, bins=min(40, max(5, int(np.sqrt(x.size)))), histtype="step" if label else "bar",
                        label=label, color=None if label else "#4477aa")  # fmt: skip
        if "margin" in name:
            ax.axvline(0.0, color="#cc3311", lw=1.2, ls="--")
        ax.set_title(name, fontsize=9)
        ax.set_ylabel("samples")
        if not drawn:  # every sample failed: the rows have errors, no value
            ax.text(0.5, 0.5, "no value (every sample failed)", ha="center", va="center", transform=ax.transAxes)
        elif len(groups[name]) > 1:
            ax.legend(fontsize=7)
    smallest = np.nanmin(
        np.vstack([np.where(np.isfinite(m := _numbers(table.column(c).to_pylist())), m, np.inf) for c in margins])
        if margins else np.full((1, table.num_rows), np.inf), axis=0,
    )  # fmt: skip
    for ax, parameter in zip(flat[len(names) :], against, strict=False):
        p = _numbers(table.column(parameter).to_pylist())
        shown = np.isfinite(smallest)
        ax.plot(p[shown], smallest[shown], ".", ms=4, color="#4477aa")
        ax.axhline(0.0, color="#cc3311", lw=1.2, ls="--")
        ax.set_xlabel(parameter)
        ax.set_ylabel("smallest margin (1 - value / limit)")
        if not shown.any():  # a log axis of no point cannot be drawn
            ax.text(0.5, 0.75, "no margin (every sample failed)", ha="center", va="center", transform=ax.transAxes)
        elif np.all(p[np.isfinite(p)] > 0) and np.nanmax(p) > 20 * np.nanmin(p):
            ax.set_xscale("log")
        ax.set_title(f"smallest margin against {parameter}", fontsize=9)
    for ax in flat[panels:]:
        ax.axis("off")
    fig.tight_layout()
    try:
        return write_atomic(path, lambda tmp: fig.savefig(tmp, format="png", dpi=100))
    finally:
        plt.close(fig)
