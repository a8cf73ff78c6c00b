"""Every numeric or boolean setting of every command that takes --set, drawn from the config dataclasses
themselves (a field added later is covered without a new test), refuses a value of the wrong kind (junk,
NaN or ±inf, a fraction for an integer): one line naming the setting, exit 2, nothing written, before any
work."""
import dataclasses
import typing

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from flexarm.app.cli import main
from flexarm.app.presets import P3, SimulateConfig
from flexarm.ocp.plans import P1
from flexarm.robustness.campaign import QUICK

COMMANDS = {("plan", "p1"): P1, ("simulate",): SimulateConfig(), ("track", "tvlqr"): P3,
            ("robustness", "--quick"): QUICK}
"""Each command that takes --set, with the config its defaults are."""


def settings_of(config, prefix=""):
    """(key, kind) of every number, number tuple and boolean of a config, nested options as dotted keys."""
    hints = typing.get_type_hints(type(config))
    for f in dataclasses.fields(config):
        value, text = getattr(config, f.name), str(hints[f.name])
        if dataclasses.is_dataclass(value):
            if f.name != "params":  # the arm is --param's, tested in test_trust
                yield from settings_of(value, f"{prefix}{f.name}.")
        elif "bool" in text:
            yield prefix + f.name, "bool"
        elif "tuple[str" in text or text in ("<class 'str'>", "str | None"):
            continue
        elif "int" in text and "tuple" not in text and "float" not in text:
            yield prefix + f.name, "int"
        elif "float" in text or "int" in text:
            yield prefix + f.name, "number"


CASES = [(argv, key, kind) for argv, config in COMMANDS.items() for key, kind in settings_of(config)]
JUNK = st.text(alphabet="abqxyz!?#", min_size=1, max_size=6)
NOT_FINITE = st.sampled_from(["nan", "inf", "-inf", "1e999"])


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(case=st.sampled_from(CASES), junk=JUNK, fraction=st.floats(0.01, 0.99), not_finite=NOT_FINITE,
       pick=st.integers(0, 2))
def test_a_value_of_the_wrong_kind_is_refused_by_name(case, junk, fraction, not_finite, pick, tmp_path_factory,
                                                      capsys):
    argv, key, kind = case
    # junk text; for a number also NaN or ±inf (no setting means anything by them); for an int a fraction
    value = junk if kind == "bool" else [junk, not_finite, f"{3 + fraction!r}" if kind == "int" else junk][pick]
    out = tmp_path_factory.mktemp("o") / "run"
    code = main([*argv, "--set", f"{key}={value}", "--out", str(out)])
    err = capsys.readouterr().err.strip()
    assert code == 2, (argv, key, value)
    assert len(err.splitlines()) == 1 and key.partition(".")[0] in err, err
    assert not out.exists()


def test_every_command_has_settings_drawn():
    assert {argv for argv, _, _ in CASES} == set(COMMANDS) and len(CASES) > 60


# ---- every flag of every command, drawn from the commands' settings dataclasses ----------------------

from flexarm.app import cli  # noqa: E402
from flexarm.app.flags import flag_of, repeated  # noqa: E402

VALID = {"plan": {"problem": "p1"}, "track": {"controller": "tvlqr"}, "benchmark": {"board": "performance-v2"},
         "plot": {"dir": "."}, "score": {"trace": "given.npz"}, "export": {"target": "suite", "controller": "champion"}}
"""Valid values of the settings a command cannot run without, where no bad value is drawn."""


def bad_values(field, annotation):
    """A strategy of values the field must refuse, from its annotation and metadata; None for a switch."""
    kind = typing.get_args(annotation)[0] if type(None) in typing.get_args(annotation) else annotation
    meta, junk = field.metadata, st.text(alphabet="abqxyz!?#", min_size=1, max_size=6)
    not_finite = st.sampled_from(["nan", "inf", "-inf", "1e999"])
    if kind is bool:
        return None
    if repeated(annotation):  # NAME=VALUE, once each
        return st.sampled_from(["", " ", "novalue", "=1"])
    if typing.get_origin(kind) is typing.Literal:
        return junk | st.just("")
    if typing.get_origin(kind) is tuple:  # a fixed count of numbers
        n = len(typing.get_args(kind))
        return st.sampled_from([",".join(["1"] * (n - 1)), ",".join(["1"] * (n + 1)), ",".join(["x"] * n), ""])
    if kind in (int, float):
        out = junk | not_finite | st.just("")
        if not meta.get("sets"):  # a command's own number: none is no value (a config's may mean no bound)
            out |= st.just("none")
        if kind is int:
            out |= st.floats(0.01, 0.99).map(lambda f: repr(3 + f))
        if meta.get("low") is not None:
            out |= st.integers(1, 5).map(lambda k: str(meta["low"] - k))
        if meta.get("above") is not None:
            out |= st.integers(0, 5).map(lambda k: str(meta["above"] - k))
        return out
    if meta.get("path") == "in":
        return st.sampled_from(["", "no/such/file.npz"])
    if meta.get("path") == "out":
        return st.sampled_from(["", " ", "afile/out"])  # below a file: nothing can be made there
    return st.sampled_from(["", " "])


FLAGS = [(name, f, bad) for name, (cls, _) in cli.COMMANDS.items() for f in dataclasses.fields(cls)
         if (bad := bad_values(f, typing.get_type_hints(cls)[f.name])) is not None]


def argv_of(name, values: dict) -> list[str]:
    """The command line of ``name`` giving ``values`` (setting -> text), positionals first."""
    cls = cli.COMMANDS[name][0]
    fields = {f.name: f for f in dataclasses.fields(cls)}
    args = [name]
    for key, value in values.items():
        f = fields[key]
        args += [value] if f.metadata["positional"] else [flag_of(f), value]
    return args


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.data())
def test_a_bad_value_for_any_flag_is_refused_before_any_work(data, tmp_path_factory, monkeypatch, capsys):
    """For every field of every command's settings (a field added later is covered without a new test):
    junk, an empty value, NaN or ±inf, a fraction for an integer, a value below the field's declared
    range, an unknown choice, a wrong count of numbers, a missing input or an output below a file. Each is
    one line, exit 2, no traceback, nothing written, and the command's work never starts."""
    name, field, bad = data.draw(st.sampled_from(FLAGS))
    value = data.draw(bad)
    where = tmp_path_factory.mktemp("cwd")
    (where / "afile").write_text("x")
    (where / "given.npz").write_text("x")
    monkeypatch.chdir(where)

    def never(settings, clock):
        raise AssertionError(f"{name} started its work with {field.name} = {value!r}")

    monkeypatch.setitem(cli.COMMANDS, name, (cli.COMMANDS[name][0], never))
    values = {**VALID.get(name, {}), field.name: value}
    code = cli.main(argv_of(name, values))
    err = capsys.readouterr().err.strip()
    assert code == 2, (name, field.name, value, err)
    assert len(err.splitlines()) == 1 and "Traceback" not in err, err
    assert flag_of(field) in err or f"argument {field.name}" in err, err  # named as written (argparse: its dest)
    assert sorted(p.name for p in where.iterdir()) == ["afile", "given.npz"]


@pytest.mark.parametrize("name", list(cli.COMMANDS))
def test_every_commands_help_is_printed(name, capsys):
    assert cli.main([name, "--help"]) == 0
    assert f"usage: flexarm {name}" in capsys.readouterr().out


def test_every_flag_of_every_command_is_drawn():
    assert {name for name, _, _ in FLAGS} == set(cli.COMMANDS) - {"presets"} and len(FLAGS) > 80
