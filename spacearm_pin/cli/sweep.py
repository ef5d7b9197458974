"""``spacearm sweep SPEC.toml``: a command over many samples of its parameters, on Dask or in process."""

from __future__ import annotations

import argparse
import re
import shlex
import sys
from pathlib import Path
from typing import Any

from ..text import json_text
from .common import UsageError

#: Option values that are paths (relative ones are taken from the spec's folder).
PATH_OPTIONS = ("waypoints", "urdf")
#: Swept parameter -> the command-line option that sets it (a link's: none, see :func:`_rerun`).
PARAMETER_OPTIONS = {
    "satellite.mass": "base_mass", "satellite.com": "base_com", "satellite.inertia": "base_inertia",
    "payload": "payload", "gravity": "gravity", "speed": "speed", "rate": "rate",
}  # fmt: skip


def _text(value: Any) -> str:
    if isinstance(value, list | tuple):
        return ",".join(_text(v) for v in value)
    return repr(value) if isinstance(value, float) else str(value)


def _argv(command: str, options: dict[str, Any]) -> list[str]:
    """The command line (after ``spacearm COMMAND``) of the spec's options."""
    argv: list[str] = []
    for key, value in options.items():
        if command == "torques" and key == "waypoints":
            argv.insert(0, _text(value))
            continue
        flag = "--" + key.replace("_", "-")
        if value is True:
            argv.append(flag)
        elif value is not False and value is not None:
            argv += [flag, _text(value)]
    return argv


def _spec_options(spec) -> dict[str, Any]:
    """The spec's options with relative paths taken from the spec's folder."""
    options = {}
    for key, value in spec.options.items():
        if key in PATH_OPTIONS and isinstance(value, str) and value.strip() and not Path(value).is_absolute():
            value = str((spec.path.parent / value).resolve())
        elif key == "model" and isinstance(value, str):  # verify's FILE.py or FILE.py:FUNCTION (not MODULE:FUNCTION)
            file, colon, function = value.rpartition(":") if ".py:" in value else (value, "", "")
            if file.endswith(".py") and not Path(file).is_absolute():
                value = str((spec.path.parent / file).resolve()) + colon + function
        options[key] = value
    return options


def _parse(spec, options: dict[str, Any]) -> argparse.Namespace:
    from . import build_parser

    try:
        return build_parser(spec.command).parse_args([spec.command, *_argv(spec.command, options)])
    except UsageError as exc:
        raise UsageError(f"{spec.path}: options: {exc}") from None
    except SystemExit:  # help = true (or "he", argparse's abbreviation) printed the help and exits 0
        raise UsageError(f"{spec.path}: options: help is no option of a sweep; expected the command's options "
                         f"(spacearm {spec.command} --help lists them)") from None  # fmt: skip


def _job_options(spec, args: argparse.Namespace) -> tuple[dict[str, Any], Any]:
    """The parsed options a worker needs, checked as the command checks them; and the nominal robot."""
    from .common import floating_robot, gravity_option, motion_robot, parse_vector, resolve_urdf

    urdf = resolve_urdf(args)
    robot = motion_robot(args)
    floating = floating_robot(args) if spec.command != "plan" else None
    o: dict[str, Any] = {"urdf": None if urdf is None else str(urdf), "gravity": gravity_option(args)}
    o["base"] = getattr(args, "base", "fixed")
    if floating is not None:
        o["base_mass"] = parse_vector(args.base_mass, length=1, name="--base-mass")[0] if args.base_mass else None
        o["base_inertia"] = (
            parse_vector(args.base_inertia, length=3, name="--base-inertia") if args.base_inertia else None
        )
        o["base_com"] = parse_vector(args.base_com, length=3, name="--base-com") if args.base_com else None
    nv = robot.model.nv
    if spec.command == "torques":
        from ..motion.profiles import read_waypoints

        waypoints = read_waypoints(args.waypoints, robot.joint_names, nv)
        timed = waypoints.times is not None
        if timed and (args.speed is not None or any(p.name == "speed" for p in spec.parameters)):
            raise UsageError(
                f"speed times waypoints without times, and {waypoints.path.name} has a t column: leave speed out"
            )
        if args.elbow is not None and waypoints.kind == "q":
            raise UsageError(
                f"elbow chooses the IK branch of x,y,z waypoints; {waypoints.path.name} gives joint angles"
            )
        o.update(
            {k: getattr(args, k) for k in ("waypoints", "frame", "path", "elbow", "payload", "track", "rate", "speed")}
        )
    elif spec.command == "simulate":
        o["torque"] = parse_vector(args.torque, length=nv, name="--torque")
        o["q0"] = parse_vector(args.q0, length=nv, name="--q0") if args.q0 is not None else None
        o["v0"] = parse_vector(args.v0, length=nv, name="--v0") if args.v0 is not None else None
        if floating is not None and args.model != "aba":
            raise UsageError("--base floating simulates with Pinocchio's ABA: leave out model")
        o.update({k: getattr(args, k) for k in ("duration", "dt", "rtol", "atol", "stop_at_limits", "model")})
    elif spec.command == "plan":
        from .motion import _check_plan_options

        _check_plan_options(args)
        o["start"] = parse_vector(args.start, length=3, name="--start")
        o["goal"] = parse_vector(args.goal, length=3, name="--goal")
        o.update({k: getattr(args, k) for k in ("method", "points", "step", "speed", "tol", "geometry_only", "frame")})
    else:
        checks = args.checks if args.checks is not None else frozenset({"joints", "diagnosis", "structure", "energy"})
        if args.no_structure:
            checks = checks - {"structure", "energy"}
        from ..verify.builtin import BUILTIN_MODELS
        from ..verify.limits import check_samples
        from ..verify.loader import model_from_spec

        check_samples(args.samples, nv)
        gravity_swept = any(p.name == "gravity" for p in spec.parameters)
        if args.model in ("paper", "closed-form") and (gravity_swept or any(o["gravity"] or ())):
            raise UsageError(f"model {args.model} with gravity: {args.model} models the paper's arm in micro-gravity")
        if args.model not in BUILTIN_MODELS:
            model_from_spec(args.model, nv, BUILTIN_MODELS)  # the file and its function exist, once, before the work
        o.update({k: getattr(args, k) for k in ("model", "samples", "seed", "rtol", "atol")})
        o["checks"] = sorted(checks)
    return o, robot


def prepare(spec_path: str | Path):
    """Read and check a spec, as the command checks its options: ``(spec, options, job, samples, urdf_text)``.

    Raises:
        SweepSpecError, UsageError and the command's input errors: before any work.
    """
    from ..model.arm import is_paper_arm
    from ..sweep.commands import OUTPUTS, SweepJob
    from ..sweep.draws import sample_values
    from ..sweep.spec import read_spec

    spec = read_spec(spec_path)
    options = _spec_options(spec)
    parsed = _parse(spec, options)
    try:
        job_options, robot = _job_options(spec, parsed)
    except UsageError as exc:
        raise UsageError(f"{spec.path}: options: {exc}") from None
    urdf = job_options["urdf"]
    from ..model.urdf_file import default_urdf_path

    urdf_text = Path(urdf or default_urdf_path()).read_text(encoding="utf-8")
    if any(p.link is not None for p in spec.parameters):
        from ..sweep.links import check_links, inertia_problem

        links = [frame.name for frame in robot.model.frames if frame.type.name == "BODY"]
        check_links(spec.path, urdf_text, spec.parameters, links)
        samples = sample_values(spec, inertia_problem(urdf_text))
    else:
        samples = sample_values(spec)
    files = {}
    if spec.command == "torques":
        files[job_options["waypoints"]] = Path(job_options["waypoints"]).read_text(encoding="utf-8-sig")
    job = SweepJob(
        spec.command, job_options,
        tuple((p.name, tuple(p.columns), p.link, None if p.link is None else p.name.rpartition(".")[2])
              for p in spec.parameters),
        spec.outputs or OUTPUTS[spec.command], robot.model.nv, urdf_text, files, is_paper_arm(robot),
    )  # fmt: skip
    return spec, options, job, samples, urdf_text


def cmd_sweep(args: argparse.Namespace) -> int:
    """``spacearm sweep``: run the spec's samples, write the table, print the summary."""
    from .. import progress
    from ..exceptions import SpacearmError
    from ..sweep.results import PartStore, fingerprint
    from ..sweep.summary import format_summary
    from .common import check_outputs

    if args.scheduler is not None and args.workers is not None:
        raise UsageError("--scheduler and --workers: the scheduler's cluster has its own workers; give one of them")
    from ..sweep.engine import MAX_WORKERS_PER_CORE, cpu_count, max_local_workers

    if args.workers is not None and args.workers > max_local_workers():
        raise UsageError(f"--workers {args.workers}: expected 1 to {max_local_workers()} local worker processes "
                         f"(MAX_WORKERS_PER_CORE = {MAX_WORKERS_PER_CORE} on {cpu_count()} core(s))")  # fmt: skip
    spec, options, job, samples, urdf_text = prepare(args.spec)
    urdf = job.options["urdf"]
    job_options = job.options
    out = Path(args.out) if args.out is not None else Path(spec.path.stem + ".parquet")
    if out.suffix != ".parquet":
        raise UsageError(f"--out {args.out!r}: expected a .parquet file (its .csv twin is written beside it)")
    csv = out.with_suffix(".csv")
    from ..sweep.worst import worst_urdf_path

    worst_urdf = worst_urdf_path(out) if any(p.link for p in spec.parameters) else None
    _check_derived_outputs(args, out, csv, worst_urdf)
    inputs = [spec.path, urdf, job_options.get("waypoints")]
    check_outputs({"--out": str(out), "--out (CSV)": str(csv), "--plot": args.plot,
                   "--out (worst URDF)": None if worst_urdf is None else str(worst_urdf)}, inputs=inputs)  # fmt: skip
    _check_scheduler(args)
    key = fingerprint({"job": job.__dict__, "samples": samples})
    store = PartStore(out, job.columns, key, samples)
    done = store.open(args.resume)
    progress.configure(not args.json, "spacearm sweep")
    executor = _executor(args, len(samples) - len(done))
    from ..sweep.first_samples import EverySampleFailsError

    try:
        if args.scheduler is None:  # before the local workers start
            _first_samples(job, samples, store, done, spec.path)
        if args.scheduler is not None or len(done) < len(samples):  # no local workers for nothing
            progress.stage(f"{len(samples) - len(done)} of {len(samples)} samples on {executor.description}")
            with executor:
                from ..sweep.run import run_sweep

                if args.scheduler is not None:  # once the scheduler answered (a wrong address: said at once)
                    _first_samples(job, samples, store, done, spec.path)
                run_sweep(job, samples, store, done, executor, spec.chunk)
    except EverySampleFailsError:
        if not args.resume:
            store.remove()  # the parts folder just made (its description only): nothing is left
        raise
    except KeyboardInterrupt as exc:  # Ctrl-C, SIGTERM, SIGHUP: the finished chunks stay, for --resume
        from ..interrupts import forget_interrupts, interrupt_signal, signal_name

        signum = interrupt_signal(exc)
        forget_interrupts()
        print(
            f"spacearm: interrupted by {signal_name(signum)}; {_kept(store, samples, args.resume)}",
            file=sys.stderr,
            flush=True,
        )
        return 128 + signum
    except SpacearmError as exc:  # the cluster failed: say what is kept
        from ..sweep.engine import SweepRuntimeError

        raise SweepRuntimeError(f"{exc}; {_kept(store, samples, args.resume)}") from None
    table = store.read()
    if table.num_rows != len(samples):
        from ..sweep.engine import SweepRuntimeError

        raise SweepRuntimeError(f"{table.num_rows} of {len(samples)} samples came back; run again with --resume")
    from ..atomic import OutputError

    try:
        summary = _finish(args, spec, options, job, table, urdf_text, out, csv, worst_urdf)
    except OutputError as exc:  # a full disk at the end: every sample is in the parts, which --resume joins
        raise OutputError(exc.path, f"{exc.reason}; all {len(samples)} samples are kept in {store.folder}: make room "
                          "and run the same command with --resume to write the results") from None  # fmt: skip
    store.remove()
    print(json_text(summary) if args.json else format_summary(summary, f"{out} and {csv}"))
    return 0


def _finish(args, spec, options, job, table, urdf_text: str, out: Path, csv: Path, worst_urdf: Path | None) -> dict:
    """Summarize the rows and write the outputs (the worst sample's URDF, the plot, the table last); the summary."""
    from ..sweep.results import write_results
    from ..sweep.summary import plot_sweep, summarize

    def rerun(params: dict[str, Any]) -> str:
        return _rerun(spec, options, params, worst_urdf)

    summary = summarize(table, job.parameter_columns, job.output_columns, rerun)
    if worst_urdf is not None and "worst" in summary:
        from ..atomic import write_text_atomic
        from ..sweep.worst import worst_urdf_text

        changes = [(p.link, p.name.rpartition(".")[2], _value(p, summary["worst"]["parameters"]))
                   for p in spec.parameters if p.link is not None]  # fmt: skip
        write_text_atomic(worst_urdf, worst_urdf_text(urdf_text, changes, out))
    if args.plot:
        plot_sweep(table, job.parameter_columns, job.output_columns, args.plot)
    from ..atomic import at_once

    with at_once():  # the table last: a failure before it leaves the parts, which --resume joins
        write_results(table, out, csv)
    return {"command": spec.command, "results": str(out), "csv": str(csv), **summary}


def _first_samples(job, samples: list, store, done: set[int], spec_path: Path) -> None:
    """Sample 0 (and its probe) in this process, written as parts (:mod:`~spacearm_pin.sweep.first_samples`).

    Raises:
        EverySampleFailsError: the spec's options fail every sample alike.
    """
    from .. import progress
    from ..sweep.first_samples import run_first_samples

    if 0 not in done:
        progress.stage("sample 0 in this process, to check the options before the workers get the rest")
    for row in run_first_samples(job, samples, done, spec_path):
        store.write([row])
        done.add(row["sample"])


def _check_derived_outputs(args: argparse.Namespace, out: Path, csv: Path, worst_urdf: Path | None) -> None:
    """Refuse, before any work, to replace a file the sweep did not write at a name it derives.

    The CSV twin, the default ``--out`` and the worst sample's URDF are not named on the command
    line: an existing file there is replaced only when it is a sweep's (a sweep's table; a
    worst-sample URDF with its mark), never a file of the user's.

    Raises:
        UsageError: naming the file and how to go on.
    """
    from ..sweep.worst import is_worst_urdf

    for path in (out, csv, worst_urdf):  # a FIFO or a device: the sweep's outputs and its parts folder need files
        if path is not None and path.exists() and not path.is_file():
            raise UsageError(f"--out {args.out!r}: {path} is not a regular file; expected a .parquet file name "
                             "(a sweep writes its .csv twin, a parts folder and, with link parameters, its "
                             ".worst.urdf beside it)")  # fmt: skip
    for path, named in ((out, args.out is not None), (csv, False)):  # the default --out and the twin: not named
        if not named and path.is_file() and not _is_sweep_table(path):
            raise UsageError(
                f"{path} exists and is not a sweep's results (a sweep replaces only its own table and CSV twin); "
                "move it away, or give --out a .parquet name whose .csv twin is free"
            )
    if worst_urdf is not None and worst_urdf.is_file() and not is_worst_urdf(worst_urdf):
        raise UsageError(
            f"{worst_urdf} exists and is not a sweep's worst-sample URDF (a sweep replaces only the one it wrote, "
            "marked on its second line); move it away, or give --out another .parquet name"
        )


def _is_sweep_table(path: Path) -> bool:
    """True for a table a sweep wrote (Parquet or CSV): columns ``sample`` first, ``error, warning`` last."""
    if path.suffix == ".csv":
        try:
            with open(path, encoding="utf-8", errors="replace") as handle:
                header = handle.readline(1 << 20).rstrip("\r\n")
        except OSError:
            return False
        names = header.split(",")
    else:
        import pyarrow as pa
        import pyarrow.parquet as pq

        try:
            names = pq.read_schema(path).names
        except (OSError, pa.ArrowException):
            return False
    return len(names) >= 3 and names[0] == "sample" and names[-2:] == ["error", "warning"]


def _kept(store, samples: list, resumed: bool) -> str:
    """What an interrupted sweep leaves, and how to go on (a parts folder of ours with no part is removed)."""
    kept = store.read().num_rows
    if kept == 0 and not resumed:
        store.remove()
        return "no sample had finished: nothing kept"
    return (f"{kept} of {len(samples)} samples kept in {store.folder}: run the same command with --resume to "
            "compute only the missing ones")  # fmt: skip


def _value(parameter, params: dict[str, Any]) -> Any:
    return params[parameter.columns[0]] if len(parameter.columns) == 1 else tuple(params[c] for c in parameter.columns)


def _rerun(spec, options: dict[str, Any], params: dict[str, Any], worst_urdf: Path | None) -> str:
    """The normal command line of one sample: the spec's options with the sample's parameters."""
    chosen = dict(options)
    for p in spec.parameters:
        if p.link is not None:
            chosen.pop("robot", None)
            chosen["urdf"] = str(worst_urdf)
        else:
            chosen[PARAMETER_OPTIONS[p.name]] = _value(p, params)
    return shlex.join(["spacearm", spec.command, *_argv(spec.command, chosen)])


def _check_scheduler(args: argparse.Namespace) -> None:
    """Refuse a ``--scheduler`` that is not a Dask address, before any work."""
    if args.scheduler is not None and not re.fullmatch(r"(tcp|tls)://[^\s/]+:[0-9]{1,5}", args.scheduler):
        raise UsageError(f"--scheduler {args.scheduler!r}: expected a Dask scheduler's address, tcp://HOST:PORT")


def _executor(args: argparse.Namespace, todo: int):
    """The engine: the cluster at ``--scheduler``, or a local cluster of ``--workers`` (default: the cores)."""
    from ..sweep.engine import DaskCluster, cpu_count

    if args.scheduler is not None:
        return DaskCluster(scheduler=args.scheduler)
    workers = args.workers if args.workers is not None else max(1, min(cpu_count(), todo))
    return DaskCluster(workers=workers)
