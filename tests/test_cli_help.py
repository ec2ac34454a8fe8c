"""The command line's help and errors: every subcommand's help opens with what it does, and a
typo is refused by the subcommand's own parser, with the nearest option it has."""

import pytest

from rodnlp.cli import main
from rodnlp.cli_parser import parser

COMMANDS = ["solve", "sweep", "modes", "simulate", "flutter", "sensitivity", "vogel", "design", "branch",
            "critical", "reproduce", "calibrate", "study run", "study collect"]


@pytest.mark.parametrize("cmd", COMMANDS)
def test_every_subcommand_says_what_it_does(cmd, capsys):
    with pytest.raises(SystemExit):
        main(cmd.split() + ["--help"])
    out = capsys.readouterr().out
    usage, _, rest = out.partition("\n\n")
    assert usage.startswith(f"usage: rodnlp {cmd}") and rest.split("\n")[0].endswith(".")


def test_a_typo_gets_the_subcommands_usage_and_a_guess(capsys):
    with pytest.raises(SystemExit) as e:
        main(["sweep", "--specimen", "R3", "--sped", "5", "60"])
    err = capsys.readouterr().err
    assert e.value.code == 2 and err.startswith("usage: rodnlp sweep")
    assert "unrecognized arguments: --sped 5 60 (did you mean --speed?)" in err
    with pytest.raises(SystemExit):
        main(["solve", "--cauchy", "3", "extra"])
    err = capsys.readouterr().err
    assert "usage: rodnlp solve" in err and "did you mean" not in err
    assert parser().prog == "rodnlp"
