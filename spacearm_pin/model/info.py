"""A summary of a URDF: joints, links, totals, inertia warnings and the parser cross-check."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from .crosscheck import crosscheck_parsers
from .inertia import check_inertias, rms_extent
from .params import read_urdf_params
from .urdf_checks import JOINT_DOF
from .urdf_numbers import urdf_numbers


def _num(x: float | None) -> float | None:
    """JSON-safe float: infinities and NaN become ``None``."""
    return None if x is None or not np.isfinite(x) else float(x)


def robot_info(urdf: str | Path | None = None) -> dict[str, Any]:
    """Describe a URDF as a JSON-ready dictionary.

    Args:
        urdf: path of the URDF; ``None`` means the paper's arm.

    Returns:
        A dictionary with ``robot``, ``urdf``, ``dof`` (degrees of freedom: 1 per revolute,
        continuous or prismatic joint, 3 per planar, 6 per floating joint), ``joints`` (type, axis, limits [rad,
        m, N m, N, rad/s, m/s]), ``links`` (mass [kg], CoM [m] and inertia [kg m^2] in the
        link frame, RMS mass extent [m]), ``total_mass_kg``, ``moving_mass_kg`` (without the
        root link and the links fixed to it: the arm without its satellite), ``total_length_m``,
        ``inertia_warnings`` (strings, each naming its link),
        the URDF's own numbers a derivation starts from (``origin_rpy_rad`` and ``urdf_axis`` of
        each joint; ``inertial_origin_rpy_rad`` and ``urdf_inertia_kg_m2``, the six values of
        ``<inertia>`` in the axes of the inertial frame, of each link), ``parsers_agree`` and
        ``parser_mismatches``, ``gravity_m_s2`` (zero: the toolkit's default) and ``mimic_joints``
        (each ``<mimic>`` of the URDF: ``joint``, ``mimics``, ``multiplier``, ``offset``; Pinocchio
        ignores them, so every command moves such a joint as an independent one).
    """
    params = read_urdf_params(urdf)
    cross = crosscheck_parsers(params)
    written_joints, written_links = urdf_numbers(params.path)
    joints = [
        {
            "name": j.name,
            "type": j.type,
            "parent": j.parent,
            "child": j.child,
            "origin_xyz_m": [float(x) for x in j.origin[:3, 3]],
            "origin_rpy_rad": written_joints[j.name].origin.rpy,
            "axis": [float(x) for x in j.axis],
            "urdf_axis": written_joints[j.name].axis,
            "lower": _num(j.lower),
            "upper": _num(j.upper),
            "effort": _num(j.effort),
            "velocity": _num(j.velocity),
        }
        for j in params.joints.values()
    ]
    links = [
        {
            "name": link.name,
            "mass_kg": link.mass,
            "com_m": [float(x) for x in link.com],
            "inertia_kg_m2": [[float(x) for x in row] for row in link.inertia],
            "rms_extent_m": [_num(x) for x in rms_extent(link)],
            "inertial_origin_rpy_rad": written_links[link.name].origin.rpy,
            "urdf_inertia_kg_m2": written_links[link.name].inertia,
        }
        for link in params.links.values()
    ]
    return {
        "robot": params.name,
        "urdf": str(params.path),
        "dof": sum(JOINT_DOF.get(j.type, 0) for j in params.joints.values()),
        "joints": joints,
        "links": links,
        "total_mass_kg": params.total_mass,
        "moving_mass_kg": params.moving_mass,
        "total_length_m": params.total_length,
        "inertia_warnings": [str(i) for i in check_inertias(params, warn=False)],
        "parsers_agree": cross.passed,
        "parser_values_compared": cross.compared,
        "parser_mismatches": [str(m) for m in cross.mismatches],
        "gravity_m_s2": [0.0, 0.0, 0.0],
        "mimic_joints": _mimic_joints(params.path),
    }


def _mimic_joints(path: Any) -> list[dict[str, Any]]:
    """The URDF's ``<mimic>`` elements (checked numbers: :mod:`.urdf_checks`), in the file's order."""
    import xml.etree.ElementTree as ET

    out = []
    for joint in ET.parse(path).getroot().iter("joint"):
        mimic = joint.find("mimic")
        if mimic is not None:
            multiplier, offset = float(mimic.get("multiplier", "1")), float(mimic.get("offset", "0"))
            out.append({"joint": joint.get("name"), "mimics": mimic.get("joint"), "multiplier": multiplier,
                        "offset": offset})  # fmt: skip
    return out


def _r(x: float | None) -> str:
    """A number as in the URDF: the shortest text that reads back as the same float (``-`` for none)."""
    return "-" if x is None else repr(float(x))


def _vec(values: list[float]) -> str:
    return "(" + ", ".join(_r(v) for v in values) + ")"


def _table(header: list[str], rows: list[list[str]]) -> list[str]:
    """Left-aligned columns two spaces apart, as wide as their widest cell."""
    widths = [max(len(r[c]) for r in [header, *rows]) for c in range(len(header))]
    return ["  ".join(cell.ljust(w) for cell, w in zip(row, widths, strict=True)).rstrip() for row in [header, *rows]]


def format_info(info: dict[str, Any]) -> str:
    """Render :func:`robot_info` as text for a terminal: every URDF number as written (``repr``)."""
    dof = f"{info['dof']} degree{'' if info['dof'] == 1 else 's'} of freedom"
    lines = [f"robot {info['robot']}  ({info['urdf']})", dof, ""]
    lines += _table(
        ["joint", "type", "axis", "lower", "upper", "effort", "velocity"],
        [
            [j["name"], j["type"], _vec(j["urdf_axis"]) if j["type"] != "fixed" else "-"]
            + [_r(j[k]) for k in ("lower", "upper", "effort", "velocity")]
            for j in info["joints"]
        ],
    )
    lines += ["", "joint origins (the child frame in the parent link's frame, as in the URDF):"]
    lines += _table(
        ["joint", "parent -> child", "xyz [m]", "rpy [rad]"],
        [
            [j["name"], f"{j['parent']} -> {j['child']}", _vec(j["origin_xyz_m"]), _vec(j["origin_rpy_rad"])]
            for j in info["joints"]
        ],
    )
    lines += ["", "links (inertia about the CoM, in the axes of the inertial frame rotated by its rpy):"]
    lines += _table(
        ["link", "mass [kg]", "CoM xyz [m]", "inertial rpy [rad]", "ixx iyy izz [kg m^2]", "ixy ixz iyz [kg m^2]"],
        [
            [
                link["name"],
                _r(link["mass_kg"]),
                _vec(link["com_m"]),
                _vec(link["inertial_origin_rpy_rad"]),
                " ".join(_r(link["urdf_inertia_kg_m2"][k]) for k in ("ixx", "iyy", "izz")),
                " ".join(_r(link["urdf_inertia_kg_m2"][k]) for k in ("ixy", "ixz", "iyz")),
            ]
            for link in info["links"]
        ],
    )
    lines += [
        "",
        f"total mass   {info['total_mass_kg']:.6g} kg ({info['moving_mass_kg']:.6g} kg moved by the joints: "
        f"all but the root link and the links fixed to it)",
        f"total length {info['total_length_m']:.6g} m (longest root-to-leaf chain of joint offsets)",
        "gravity      0 (micro-gravity; load_robot(gravity=...) for ground tests)",
        f"parsers      {'Pinocchio and yourdfpy agree' if info['parsers_agree'] else 'DISAGREE'}"
        f" on {info['parser_values_compared']} numbers",
    ]
    lines += [f"  mismatch: {m}" for m in info["parser_mismatches"]]
    for m in info.get("mimic_joints", ()):
        lines.append(f"mimic        {m['joint']} = {m['multiplier']:g} * {m['mimics']} + {m['offset']:g} in the URDF; "
                     "Pinocchio ignores <mimic>: every command moves it as an independent joint")  # fmt: skip
    if info["inertia_warnings"]:
        lines.append("inertia warnings (data kept as given):")
        lines += [f"  {w}" for w in info["inertia_warnings"]]
    else:
        lines.append("inertia      every link is physically consistent")
    return "\n".join(lines)
