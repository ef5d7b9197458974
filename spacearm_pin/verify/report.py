"""Rendering a :class:`~spacearm_pin.verify.results.VerificationReport`: text, JSON, Markdown."""

from __future__ import annotations

import re
import textwrap
from typing import Any

from .results import BASE_TREATMENT, PARTS, JointResult, VerificationReport


def _cell(text: object) -> str:
    """A Markdown table cell: ``|`` escaped, no line breaks."""
    return str(text).replace("\\", "\\\\").replace("|", "\\|").replace("\n", " ")


def _status(passed: bool | None, detail: str) -> str:
    if passed is None:
        return "inconclusive" if detail.startswith("inconclusive") else "n/a"
    return "ok" if passed else "FAIL"


def _pair_name(pair: tuple[int, int]) -> str:
    i, j = pair
    return f"qd{i}^2" if i == j else f"qd{i}*qd{j}"


def report_to_dict(report: VerificationReport) -> dict[str, Any]:
    """JSON-ready dictionary: ``pass``, ``samples``, ``per_joint`` and everything else found."""
    per_joint = []
    for jr in report.joints:
        entry: dict[str, Any] = {
            "joint": jr.joint,
            "name": jr.name,
            "ok": jr.ok,
            "scale": jr.scale,
            "worst_part": jr.worst_part,
            "total_max_abs": jr.total.max_abs,
        }
        for part in PARTS:
            pe = jr.parts[part]
            entry[f"{part}_max_abs"] = pe.max_abs
            entry[f"{part}_max_rel"] = pe.max_rel
            entry[f"{part}_worst_state"] = report.states.state(pe.state) if pe.state >= 0 else None
        entry["velocity_pairs_max_abs"] = {_pair_name(p): e for p, e in jr.pairs.items()}
        entry["accelerations_max_abs"] = {f"qdd{j}": e for j, e in jr.accelerations.items()}
        entry["nonquadratic_max_abs"] = jr.nonquadratic_max_abs
        entry["diagnosis"] = [str(t) for t in jr.diagnosis]
        entry["diagnosis_terms"] = [
            {"coefficient": t.coefficient, "factor": t.factor, "motion": t.motion, "typical": t.typical}
            for t in jr.diagnosis
        ]
        entry["diagnosis_r2"] = jr.diagnosis_r2
        entry["nonfinite_states"] = jr.nonfinite_states
        entry["first_nonfinite_state"] = report.states.state(jr.nonfinite_state) if jr.nonfinite_state >= 0 else None
        entry["correction"] = next((c.to_dict() for c in report.corrections if c.joint == jr.joint), None)
        per_joint.append(entry)
    return {
        "pass": report.passed,
        "model": report.model,
        "urdf": str(report.urdf),
        "samples": report.samples,
        "probes": len(report.states) - report.samples,
        "seed": report.states.seed,
        "rtol": report.rtol,
        "atol": report.atol,
        "gravity_m_s2": report.gravity,
        "base": report.base,
        "base_note": report.base_note,
        "residual": "model - reference",
        "joint_names": report.joint_names,
        "per_joint": per_joint,
        "structural": [c.to_dict() for c in report.structural],
        "seconds": report.seconds,
    }


def _state_text(report: VerificationReport, index: int) -> str:
    st = report.states.state(index)

    def vec(x: list[float]) -> str:
        return "[" + ", ".join(f"{y:.4g}" for y in x) + "]"

    return f"{st['label']} #{index}: q={vec(st['q'])} qd={vec(st['v'])} qdd={vec(st['a'])}"


def _joint_lines(report: VerificationReport, jr: JointResult) -> list[str]:
    status = "ok" if jr.ok else "FAIL"
    lines = [
        f"  joint {jr.joint} ({jr.name}): {status}   scale {jr.scale:.4g}"
        + "   "
        + "  ".join(f"{p} {jr.parts[p].max_abs:.3g} ({jr.parts[p].max_rel:.2g})" for p in PARTS)
    ]
    if not jr.ok:
        part = jr.worst_part
        lines.append(f"    worst: {part} part, at {_state_text(report, jr.parts[part].state)}")
        if jr.nonfinite_states:
            lines.append(
                f"    the model's tau{jr.joint} is NaN or inf on {jr.nonfinite_states} of {len(report.states)} "
                f"states, first at {_state_text(report, jr.nonfinite_state)}"
            )
        bad_pairs = sorted(((e, p) for p, e in jr.pairs.items()), reverse=True)[:3]
        if part == "velocity":
            lines.append("    velocity pairs: " + ", ".join(f"{_pair_name(p)} {e:.3g}" for e, p in bad_pairs))
        if jr.nonquadratic_max_abs > report.rtol * jr.scale + report.atol:
            lines.append(
                f"    the velocity part is not quadratic in qd: |f(q,2qd,0) - 4 f(q,qd,0)| up to "
                f"{jr.nonquadratic_max_abs:.3g}"
            )
        if jr.diagnosis:
            terms = " ".join(f"{'+' if t.coefficient >= 0 else '-'} {str(t).lstrip('-')}" for t in jr.diagnosis)
            r2 = f"{jr.diagnosis_r2:.4f}" if jr.diagnosis_r2 is not None else "-"
            lines.append(f"    hint (fit, R^2 {r2}): tau{jr.joint} residual (model - Pinocchio) ≈ {terms.lstrip('+ ')}")
        lines += next((c.text_lines() for c in report.corrections if c.joint == jr.joint), [])
    return lines


def _gravity_hint(report: VerificationReport) -> str:
    """What zero gravity means, for the base of the report: a hint only where ``--gravity`` is accepted."""
    if any(report.gravity):
        return ""
    if report.base != BASE_TREATMENT:  # the free satellite is in orbit: the CLI refuses --gravity
        return " (zero: the free satellite is in orbit; no gravity terms to check)"
    return " (zero: pass --gravity GX,GY,GZ to check gravity terms)"


#: Narrowest width [characters] the text is wrapped to.
MIN_TEXT_WIDTH = 60
#: Where a structural check's continuation lines start (after its status column).
_STATUS_LINE = re.compile(r"^    (ok|FAIL|inconclusive|n/a) +")
#: A sign between spaces, before a term.
_SIGN = re.compile(r"(?<= )([+-]) (?=\S)")


def wrap_text(text: str, width: int) -> str:
    """Wrap each line at ``width`` (at least :data:`MIN_TEXT_WIDTH`) characters, at spaces only.

    Continuation lines are indented 4 more than their line (a structural check's, under its
    detail, after the status column), so that the report stays readable on a narrow terminal; a
    single token longer than the width (a long path) is kept whole.
    """
    width = max(MIN_TEXT_WIDTH, width)
    out = []
    for line in text.split("\n"):
        if len(line) <= width:
            out.append(line)
            continue
        indent = len(line) - len(line.lstrip(" "))
        status = _STATUS_LINE.match(line)
        hang = status.end() if status else indent + 4
        glued = _SIGN.sub("\\1\0", line[indent:])  # a sign stays with its term ("- 0.004·sin(q2)")
        wrapped = textwrap.wrap(
            glued,
            width,
            initial_indent=" " * indent,
            subsequent_indent=" " * hang,
            break_long_words=False,
            break_on_hyphens=False,
        )
        out += [w.replace("\0", " ") for w in wrapped]
    return "\n".join(out)


def correction_markdown(correction: Any) -> list[str]:
    """A joint's correction in Markdown, its terms and corrected equation as LaTeX math."""
    how = "exactly" if correction.exact else f"by a fit (R² {correction.fit_r2:.6f})"
    out = ["", f"What the model has against the correct equation ({how}):", ""]
    out += [f"- {t.kind}{f' (factor {t.factor})' if t.factor else ''}: $${t.latex}$$" for t in correction.terms]
    return [*out, "", "Corrected:", "", f"$${correction.corrected_latex}$$", ""]


def report_to_text(report: VerificationReport, width: int | None = None) -> str:
    """Terminal text of a report, wrapped at ``width`` characters when given (see :func:`wrap_text`)."""
    verdict = "PASS" if report.passed else "FAIL"
    lines = [
        f"{verdict}: model {report.model} vs Pinocchio on {report.urdf.name}: {report.samples} random states "
        f"+ {len(report.states) - report.samples} probes (seed {report.states.seed}), rtol {report.rtol:g}, "
        f"atol {report.atol:g}",
        f"  base: {report.base}" + (f"; {report.base_note}" if report.base_note else ""),
        f"  gravity: {report.gravity} m/s^2" + _gravity_hint(report),
        "  errors: max abs [N m or N] (relative to the joint's largest reference torque); "
        "residual = model - reference (Pinocchio)",
    ]
    for jr in report.joints:
        lines += _joint_lines(report, jr)
    if report.structural:
        lines.append("  structural checks:")
        for c in report.structural:
            lines.append(f"    {_status(c.passed, c.detail):<12} {c.name}: {c.detail.removeprefix('inconclusive: ')}")
    lines.append(f"  ({report.seconds:.2f} s)")
    text = "\n".join(lines)
    return text if width is None else wrap_text(text, width)


def report_to_markdown(report: VerificationReport) -> str:
    """Markdown report for humans: summary table, details, structural checks."""
    verdict = "**PASS**" if report.passed else "**FAIL**"
    out = [
        f"# Dynamics verification: `{report.model}`",
        "",
        f"{verdict} against Pinocchio on `{report.urdf}`: {report.samples} seeded random states plus "
        f"{len(report.states) - report.samples} structured probes (seed {report.states.seed}); "
        f"tolerance rtol {report.rtol:g} of each joint's largest reference torque, atol {report.atol:g}; "
        f"gravity {report.gravity} m/s²; base {report.base}"
        + (f" ({report.base_note})" if report.base_note else "")
        + ". Residual = model − reference (Pinocchio).",
        "",
        "| joint | ok | scale | " + " | ".join(f"{p} max abs (rel)" for p in PARTS) + " |",
        "|---|---|---|" + "---|" * len(PARTS),
    ]
    for jr in report.joints:
        cells = " | ".join(f"{jr.parts[p].max_abs:.3g} ({jr.parts[p].max_rel:.2g})" for p in PARTS)
        out.append(f"| {jr.joint} {_cell(jr.name)} | {'yes' if jr.ok else '**no**'} | {jr.scale:.4g} | {cells} |")
    for jr in report.failing:
        out += ["", f"## Joint {jr.joint} ({_cell(jr.name)})", ""]
        out += [line.strip() for line in _joint_lines(report, jr)[1:] if not line.startswith("     ")]
        out += next((correction_markdown(c) for c in report.corrections if c.joint == jr.joint), [])
        out += ["", "| velocity term | max abs error |", "|---|---|"]
        out += [f"| {_pair_name(p)} | {e:.3g} |" for p, e in jr.pairs.items()]
        out += ["", "| acceleration term | max abs error |", "|---|---|"]
        out += [f"| qdd{j} | {e:.3g} |" for j, e in jr.accelerations.items()]
    if report.structural:
        out += ["", "## Structural checks", "", "| check | result | detail |", "|---|---|---|"]
        for c in report.structural:
            result = {"ok": "pass", "FAIL": "**fail**"}.get(_status(c.passed, c.detail), _status(c.passed, c.detail))
            out.append(f"| {c.name} | {result} | {_cell(c.detail)} |")
    out += [
        "",
        "The hints are least-squares fits over trigonometric candidate terms: a hint, not a proof.",
        "",
    ]
    return "\n".join(out)
