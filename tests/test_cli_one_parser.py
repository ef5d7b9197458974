"""``main`` builds only the named subcommand's parser: the same parse, the same errors, as with all of them."""

from __future__ import annotations

import pytest

from spacearm_pin.cli import _SUBCOMMANDS, UsageError, build_parser, main

LINES = [
    ["torques", "w.csv", "--rate", "1000", "--base", "floating", "--track", "inertial", "--method", "reactionless"],
    ["verify", "--model", "closed-form", "--samples", "10", "--gravity", "0,0,-9.81"],
    ["simulate", "--torque", "-1,0,0", "--q0", "-0.5,0,0"],
    ["plan", "--method", "linear", "--start", "2,0,0.3", "--goal", "2,0.5,0.5"],
    ["sweep", "spec.toml", "--workers", "2"],
    ["reproduce", "--jobs", "1"],
    ["derive", "--robot", "ur5", "--numbers"],
    ["info", "--list-robots"],
    ["view", "--demo", "--for", "1"],
]


@pytest.mark.parametrize("argv", LINES, ids=[line[0] for line in LINES])
def test_one_parser_parses_as_all_of_them(argv):
    alone, every = build_parser(argv[0]).parse_args(argv), build_parser().parse_args(argv)
    assert vars(alone) == vars(every)


def test_every_subcommand_has_its_builder():
    assert {action.dest for action in build_parser()._subparsers._group_actions[0]._get_subactions()} == set(
        _SUBCOMMANDS
    )


@pytest.mark.parametrize("argv", [["torques", "--rate", "-1"], ["torques"], ["verify"], ["torqes", "w.csv"]])
def test_the_same_errors(argv, capsys):
    messages = []
    for named in (argv[0] if argv[0] in _SUBCOMMANDS else None, None):
        with pytest.raises(UsageError) as info:
            build_parser(named).parse_args(argv)
        messages.append(str(info.value))
    assert messages[0] == messages[1]
    assert main(argv) == 2
    assert capsys.readouterr().err.startswith("spacearm: error: ")
