"""Bad input raises the documented exceptions, with the key and the CLI's message."""

from __future__ import annotations

import re

import pytest

import auxlayer
from conftest import PAPER, run_cli

IDENTITY = "[[1,0,0,0,0],[0,1,0,0,0],[0,0,1,0,0],[0,0,0,1,0],[0,0,0,0,1]]"

# (overrides, exception, key, value, expected)
CASES = [
    (["trigger.c1=-1.0"], auxlayer.ScenarioError, "trigger.c1", "-1", "a positive number"),
    (["auxiliary.betta=2.0"], auxlayer.ScenarioError, "auxiliary.betta", "2.0", "one of `beta`, `design`"),
    (['solver.method="rk4"'], auxlayer.ScenarioError, "solver.method", '"rk4"', '"adaptive" or "euler"'),
    (["physical.pinned=[]"], auxlayer.ScenarioError, "physical.pinned", None, None),
    (["physical.edges=[[1,1],[1,2],[2,3],[3,4],[4,5]]"], auxlayer.ScenarioError, "physical.edges", "[1, 1]", None),
    (["physical.edges=[[1,2],[3,4],[4,5]]"], auxlayer.ScenarioError, "physical.edges", None, "a connected graph"),
    # Two initial values but edges naming agents up to 5: the edge is named (the fix of a
    # message that used to blame connectivity).
    (["physical.initial=[1.0, 2.0]"], auxlayer.ScenarioError, "physical.edges", None, None),
    (["physical.initial=[1.0, 2.0, 3.0, 4.0, 5.0, 6.0]"], auxlayer.ScenarioError, "physical.initial", None, None),
    (["trigger.kind=\"sometimes\""], auxlayer.ScenarioError, "trigger.kind", None, "one of \"continuous\""),
    (
        ['auxiliary.design="explicit"', f"auxiliary.H={IDENTITY}", f"auxiliary.K={IDENTITY}", f"auxiliary.G={IDENTITY}"],
        auxlayer.DesignError, None, None, None,
    ),
]


def in_cli_terms(message: str) -> str:
    """A Python message as the command line words it (`--set KEY=...` for a key of the
    overrides)."""
    message = re.sub(r' \(set in the overrides as "([^"]+)"\)', r" (set on the command line with --set \1=...)", message)
    return message.replace("(note: the override ", "(note: --set ").replace(
        "give the section whole in the overrides, e.g. '", "give the section whole, e.g. --set '"
    )


@pytest.mark.parametrize("overrides,exc,key,value,expected", CASES, ids=lambda c: str(c))
def test_bad_input_raises_with_its_key_and_the_cli_message(cli, overrides, exc, key, value, expected):
    args = []
    for o in overrides:
        args += ["--set", o]
    p = run_cli(cli, "run", str(PAPER), "--no-plots", "--out", "/dev/null/none", *args)
    assert p.returncode == 1
    with pytest.raises(exc) as e:
        auxlayer.Scenario.from_file(PAPER, overrides)
    assert p.stderr.strip() == f"error: {in_cli_terms(str(e.value))}"
    if exc is auxlayer.ScenarioError:
        # Every case here is an override's fault, and the message says so.
        assert ' (set in the overrides as "' in str(e.value), str(e.value)
        assert e.value.key == key
        if value is not None:
            assert e.value.value == value
        if expected is not None:
            assert expected in e.value.expected
    # The same through with_overrides on a valid scenario.
    with pytest.raises(exc) as e2:
        auxlayer.Scenario.from_file(PAPER).with_overrides(overrides)
    assert str(e2.value) == str(e.value)


def test_with_overrides_on_an_unknown_key_raises_and_names_it():
    sc = auxlayer.Scenario.from_file(PAPER)
    with pytest.raises(auxlayer.ScenarioError) as e:
        sc.with_overrides({"trigger.c4": 1.0})
    assert e.value.key == "trigger.c4"
    assert e.value.value == "1.0"
    assert "unknown field" in str(e.value)
    with pytest.raises(auxlayer.ScenarioError) as e:
        sc.with_overrides({"no_such_section.beta": 1.0})
    assert e.value.key == "no_such_section"
    with pytest.raises(TypeError):
        sc.with_overrides({"auxiliary.beta": None})


def test_errors_are_value_errors_and_pickle():
    import pickle

    assert issubclass(auxlayer.ScenarioError, ValueError)
    assert issubclass(auxlayer.DesignError, auxlayer.AuxlayerError)
    e = auxlayer.ScenarioError("`a` = 1: expected b", "a", "1", "b")
    again = pickle.loads(pickle.dumps(e))
    assert (str(again), again.key, again.value, again.expected) == (str(e), "a", "1", "b")


def test_text_that_is_not_toml_raises_a_scenario_error_without_key():
    with pytest.raises(auxlayer.ScenarioError) as e:
        auxlayer.Scenario.from_toml("t_end = = 3")
    assert e.value.key is None
    assert str(e.value).startswith("<string>: not valid TOML")


def test_a_missing_file_raises_os_error_with_the_cli_message(cli, tmp_path):
    missing = tmp_path / "missing.toml"
    p = run_cli(cli, "run", str(missing), "--no-plots")
    with pytest.raises(OSError) as e:
        auxlayer.Scenario.from_file(missing)
    assert p.stderr.strip() == f"error: {in_cli_terms(str(e.value))}"


def test_a_bad_override_string_raises():
    with pytest.raises(auxlayer.ScenarioError) as e:
        auxlayer.Scenario.from_file(PAPER, ["auxiliary.beta"])
    assert "expected KEY=VALUE" in str(e.value)


def test_a_message_names_a_key_of_the_overrides_not_a_command_line_flag():
    with pytest.raises(auxlayer.ScenarioError) as e:
        auxlayer.Scenario.from_file(PAPER, {"auxiliary.betta": 2.0})
    assert '(set in the overrides as "auxiliary.betta")' in str(e.value)
    assert "--set" not in str(e.value) and "command line" not in str(e.value)


def test_the_network_section_is_kept_unread(cli, tmp_path):
    """The package runs no nodes: `[network]` is kept as written (the command line checks
    it, as the README says)."""
    path = tmp_path / "net.toml"
    path.write_text(PAPER.read_text() + "\n[network]\ntime_scael = 2\n")
    sc = auxlayer.Scenario.from_file(path)
    assert "time_scael = 2" in sc.to_toml()
    p = run_cli(cli, "check", str(path))
    assert p.returncode == 1
    assert "`network.time_scael` = 2: unknown field" in p.stderr
    assert "a misspelling of `time_scale`?" in p.stderr
