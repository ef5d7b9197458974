"""One sample of a sweep through the library functions behind its command.

:func:`run_sample` computes what ``spacearm torques|simulate|plan|verify`` computes for the
sample's parameters (the same functions, called the same way, with one Pinocchio thread) and
keeps the outputs asked for. A sample whose input the command refuses, or whose computation
fails (the integrator gives up), is a row with its ``error`` (and no outputs), not a crash.

Outputs (columns; ``_jK`` one per joint, margins ``1 - value / limit``, negative past the limit):

* torques: ``peak_torque`` (``peak_torque_jK`` [N m or N]), ``torque_margin``
  (``torque_margin_jK`` against the URDF's effort limit), ``peak_power`` [W] and
  ``power_margin`` (table 1's 2000 W, the arm only), ``tip_speed`` (``peak_tip_speed`` [m/s]) and
  ``tip_speed_margin`` (table 1's 0.3 m/s), ``miss`` [m] (the frame's largest distance from a
  Cartesian waypoint: in the inertial frame with the satellite free) and ``miss_margin`` (against
  table 1's +-50 mm), ``base_rotation`` [rad] (the satellite's largest rotation), ``within_limits``;
* simulate: ``final_q`` (``final_q_jK``), ``base_rotation`` [rad], ``base_displacement`` [m],
  ``energy_error`` [J] (fixed base), ``limit_events`` (joint-range events);
* torques and simulate: ``contact`` (the motion touches: the command's contact check along the
  whole motion, :mod:`~spacearm_pin.motion.contacts`, with the spec's ``collision_pairs``) and
  ``contact_depth`` [m] (the first contact's penetration, 0 without one); no value for a robot
  whose URDF has no ``<collision>`` element;
* plan: ``points``, ``miss`` (the plan's final error [m]), ``duration`` [s] (timed plans);
* verify: ``verdict`` (passed), ``worst_error`` [N m] (largest ``|model - reference|`` of any
  joint), ``worst_joint``.

"""

from __future__ import annotations

import contextlib
import math
import tempfile
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

#: The outputs of each command (see the module docstring).
OUTPUTS: dict[str, tuple[str, ...]] = {
    "torques": ("peak_torque", "torque_margin", "peak_power", "power_margin", "tip_speed", "tip_speed_margin",
                "miss", "miss_margin", "base_rotation", "within_limits", "contact", "contact_depth"),
    "simulate": ("final_q", "base_rotation", "base_displacement", "energy_error", "limit_events", "contact",
                 "contact_depth"),
    "plan": ("points", "miss", "duration"),
    "verify": ("verdict", "worst_error", "worst_joint"),
}  # fmt: skip
#: Outputs that are one column per joint.
PER_JOINT = {"peak_torque": "peak_torque", "torque_margin": "torque_margin", "final_q": "final_q"}
#: Outputs that are booleans (else numbers).
BOOLEAN = ("within_limits", "verdict", "contact")
#: Output name -> its column when it is not the name.
COLUMN = {"tip_speed": "peak_tip_speed"}
#: Columns every row has besides its parameters and outputs.
META_COLUMNS = ("sample", "error", "warning")


@dataclass(frozen=True)
class SweepJob:
    """Everything a worker needs for a chunk of samples (plain data: it travels to Dask workers).

    Attributes:
        command: the command swept.
        options: its parsed options (``urdf``: path or ``None`` for the arm, ``gravity``,
            ``base``, ``base_mass``, ``base_inertia``, ``base_com``, and the command's own).
        parameters: (name, columns, link, link key) of each swept parameter.
        outputs: the outputs kept.
        nv: the robot's joint count.
        urdf_text: the URDF's text (for link parameters, and for workers without the file).
        files: input files (waypoints): path -> text, written where a worker lacks them.
        table1: the robot is the paper's arm (table 1's limits apply, as for the normal command).
    """

    command: str
    options: dict[str, Any]
    parameters: tuple[tuple[str, tuple[str, ...], str | None, str | None], ...]
    outputs: tuple[str, ...]
    nv: int
    urdf_text: str | None = None
    files: dict[str, str] = field(default_factory=dict)
    table1: bool = False

    @property
    def output_columns(self) -> list[str]:
        """The rows' output columns, in order."""
        out = []
        for name in self.outputs:
            if name in PER_JOINT:
                out += [f"{PER_JOINT[name]}_j{k + 1}" for k in range(self.nv)]
            else:
                out.append(COLUMN.get(name, name))
        return out

    @property
    def parameter_columns(self) -> list[str]:
        """The rows' parameter columns, in the spec's order."""
        return [c for _, columns, _, _ in self.parameters for c in columns]

    @property
    def columns(self) -> list[str]:
        """Every column of a row: ``sample``, the parameters, the outputs, ``error``, ``warning``."""
        return ["sample", *self.parameter_columns, *self.output_columns, "error", "warning"]


def run_chunk(job: SweepJob, chunk: list[tuple[int, dict[str, float]]]) -> list[dict[str, Any]]:
    """The rows of a chunk of ``(index, parameters)`` samples, in order (the task of the engine)."""
    return [run_sample(job, index, sample) for index, sample in chunk]


def run_sample(job: SweepJob, index: int, sample: dict[str, float]) -> dict[str, Any]:
    """One row: the sample's parameters, its outputs (``None`` where none, as after an error), error, warning."""
    return sample_row(job, index, sample)[0]


def sample_row(job: SweepJob, index: int, sample: dict[str, float]) -> tuple[dict[str, Any], Exception | None]:
    """:func:`run_sample`'s row, and the exception behind its ``error`` (``None``: no error)."""
    from ..finite import quiet_floating_point
    from ..text import one_line
    from .runners import RUNNERS

    row: dict[str, Any] = {"sample": index, **sample}
    error, failure = None, None
    with warnings.catch_warnings(record=True) as caught, tempfile.TemporaryDirectory(prefix="spacearm-sweep-") as tmp:
        warnings.simplefilter("always")
        try:
            with quiet_floating_point():
                values = RUNNERS[job.command](job, _Sample(job, sample, Path(tmp)))
        except (KeyboardInterrupt, SystemExit, MemoryError):
            raise
        except Exception as exc:  # a refused input or a failed computation: the row says which
            error, failure = f"{type(exc).__name__}: {one_line(str(exc))}", exc
            values = {}
    for column in job.output_columns:  # none (Parquet null, CSV empty, JSON null) where there is no value
        value = values.get(column)
        row[column] = None if value is None or (isinstance(value, float) and not math.isfinite(value)) else value
    row["error"] = error
    messages = list(dict.fromkeys(one_line(str(w.message)) for w in caught))
    row["warning"] = "; ".join(messages) if messages else None
    return row, failure


class _Sample:
    """The options of a sample: the spec's, with the sample's parameters in their place."""

    def __init__(self, job: SweepJob, sample: dict[str, float], tmp: Path):
        self.job, self.tmp = job, tmp
        self.values: dict[str, Any] = {}
        self.links: list[tuple[str, str, Any]] = []
        for name, columns, link, what in job.parameters:
            value = sample[columns[0]] if len(columns) == 1 else tuple(sample[c] for c in columns)
            if link is not None:
                self.links.append((link, str(what), value))
            else:
                self.values[name] = value

    def option(self, name: str, parameter: str | None = None) -> Any:
        """The sample's value of ``parameter`` if swept, else the spec's option ``name``."""
        if parameter is not None and parameter in self.values:
            return self.values[parameter]
        return self.job.options.get(name)

    def urdf(self) -> Path | None:
        """The sample's URDF: the spec's, or its text with the links' inertials changed."""
        original = self.job.options.get("urdf")
        same = original is None or (self.job.urdf_text is not None and _has_text(original, self.job.urdf_text))
        if not self.links and same:
            return None if original is None else Path(original)
        from .links import with_link_parameters

        text = self.job.urdf_text or ""
        if self.links:
            text = with_link_parameters(text, self.links)
        path = self.tmp / (Path(original).name if original else "spacearm.urdf")
        path.write_text(text, encoding="utf-8")
        return path

    def file(self, path: str) -> Path:
        """An input file: the spec's, or its text written here when this worker lacks it."""
        text = self.job.files.get(path)
        if text is None or _has_text(path, text):
            return Path(path)
        copy = self.tmp / Path(path).name
        copy.write_text(text, encoding="utf-8")
        return copy

    def robot(self):
        """The sample's robot (fixed base, its gravity)."""
        from ..model.batch import check_one_dof_joints
        from ..model.robot import load_robot

        gravity = self.option("gravity", "gravity")
        if gravity is not None:
            from ..verify.limits import check_gravity

            check_gravity(list(gravity), "gravity")
        robot = load_robot(self.urdf(), gravity=gravity, with_visuals=False)
        check_one_dof_joints(robot.model)
        return robot

    def floating(self):
        """The sample's robot on its free satellite (``None`` for a fixed base)."""
        if self.job.options.get("base") != "floating":
            return None
        from ..model.floating import load_floating_robot

        return load_floating_robot(
            self.urdf(), base_mass=self.option("base_mass", "satellite.mass"),
            base_inertia=self.option("base_inertia", "satellite.inertia"),
            base_com=self.option("base_com", "satellite.com"), with_visuals=False,
        )  # fmt: skip


def _has_text(path: str | Path, text: str) -> bool:
    with contextlib.suppress(OSError, UnicodeDecodeError):
        return Path(path).read_text(encoding="utf-8") == text
    return False
