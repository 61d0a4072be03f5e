"""Every command line prints its help: argparse expands '%' in help texts, so a stray one
(say a formatted percentage) breaks ``--help`` and nothing else shows it."""

import importlib

import pytest

from puppet.cli import COMMANDS
from puppet.cli import main as puppet_main

MODULES = ["sim.train", "sim.evaluate", "sim.export", "sim.push_limit", "sim.symmetrize",
           "sim.warmstart", "sim.reference.preview", "puppet.operator.screenshot",
           "puppet.transport.echo", "sim.frozen_trials"]


def _help_exit_code(main, argv) -> int:
    with pytest.raises(SystemExit) as exit_:
        main(argv)
    return exit_.value.code


@pytest.mark.parametrize("module", MODULES)
def test_module_help(module, capsys):
    assert _help_exit_code(importlib.import_module(module).main, ["--help"]) == 0
    assert "usage:" in capsys.readouterr().out


@pytest.mark.parametrize("command", [None, *COMMANDS])
def test_puppet_help(command, capsys):
    argv = ["--help"] if command is None else [command, "--help"]
    assert _help_exit_code(puppet_main, argv) == 0
    out = capsys.readouterr().out
    assert "usage: puppet" in out
    assert command is None or command in out
