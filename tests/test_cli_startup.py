"""Start-up: `simstack --help` and each command import only what they use.

No timing here (speed lives in benchmarks/startup.py); these check which modules
a fresh interpreter has loaded, which is what the start-up time is made of.
"""

import json
import subprocess
import sys

import pytest

import simstack.cli as cli

#: Imports that cost 0.1-0.5 s CPU each and that no command's parser needs.
HEAVY = ("scipy", "numba", "matplotlib", "zenoh", "mcap", "xarray", "netCDF4", "dask", "pandas")


def _modules_after(code: str) -> list[str]:
    out = subprocess.run([sys.executable, "-c", code + "\nimport sys, json; print(json.dumps(sorted(sys.modules)))"],
                         capture_output=True, text=True, check=True)
    return json.loads(out.stdout.splitlines()[-1])


def _registered() -> dict[str, str]:
    """command -> one-line help, as the modules themselves register them (all imported)."""
    action = cli.build_parser()._subparsers._group_actions[0]
    return {a.dest: a.help for a in action._choices_actions}


def test_the_index_lists_what_the_modules_register():
    """COMMAND_INDEX is what `simstack --help` shows without importing: it must not drift."""
    registered = _registered()
    indexed = {name: help_line for name, (_module, help_line) in cli.COMMAND_INDEX.items()}
    assert indexed == {name: registered[name] for name in indexed}
    assert set(registered) == set(indexed), "a command missing from COMMAND_INDEX is imported on every start"
    for name, (module, _help) in cli.COMMAND_INDEX.items():
        assert module in cli.COMMAND_MODULES
        sub = cli.build_parser(name)._subparsers._group_actions[0].choices
        assert name in sub and sub[name].get_default("func") is not None, name


def test_help_imports_no_subcommand_module_and_nothing_heavy():
    mods = _modules_after("import simstack.cli as c; c.build_parser('--help').format_help()")
    assert not [m for m in mods if m.split(".")[0] in HEAVY + ("numpy",)]
    assert not [m for m in cli.COMMAND_MODULES if m in mods]


@pytest.mark.parametrize("command", sorted({m for m, _ in cli.COMMAND_INDEX.values()}))
def test_building_a_commands_parser_imports_nothing_heavy(command):
    """Each command module registers with its heavy imports deferred to the handler."""
    name = next(n for n, (m, _) in cli.COMMAND_INDEX.items() if m == command)
    mods = _modules_after(f"import simstack.cli as c; c.build_parser({name!r})")
    assert command in mods
    assert not [m for m in mods if m.split(".")[0] in HEAVY], command


def test_help_and_unknown_command_through_main(capsys):
    with pytest.raises(SystemExit) as e:
        cli.main(["--help"])
    assert e.value.code == 0
    out = capsys.readouterr().out
    assert all(name in out for name in cli.COMMAND_INDEX)
    assert cli.main(["no-such-command"]) == 2  # a usage error is returned as exit 2, like any bad input
    assert "invalid choice: 'no-such-command'" in capsys.readouterr().err
