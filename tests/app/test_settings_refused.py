"""Every numeric or boolean setting of every command that takes --set, drawn from the config dataclasses
themselves (a field added later is covered without a new test), refuses a value of the wrong kind (junk,
NaN or ±inf, a fraction for an integer): one line naming the setting, exit 2, nothing written, before any
work."""
import dataclasses
import typing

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
