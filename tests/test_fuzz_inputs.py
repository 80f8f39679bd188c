"""Property-based contract suite (issue 9 item 8): random bad values through every
CLI subcommand option and every key of every study file give exit status 2 (or a
ParameterError), one line naming the parameter, no traceback, within 10 s; valid
random values are never refused (except, with the estimate, by a stated work budget).

In-process calls, derandomized, few examples (the "ci" profile of conftest); the
re-runnable, exhaustive version is ``studies/fuzz_inputs.py``.
"""

import json
import math

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from pegvib_opt.errors import ParameterError
from pegvib_opt.schemas import STUDIES, load_study_config

from ._fuzz_cases import (
    VALID_SUBRANGE,
    bad_cli_texts,
    bad_study_values,
    cli_options,
    fast_args,
    run_cli,
    schema_leaves,
    with_value,
)

OPTIONS = cli_options()
LEAVES = [leaf for s in STUDIES for leaf in schema_leaves(s)]
FAST = settings(max_examples=25, deadline=None, derandomize=True,
                suppress_health_check=[HealthCheck.too_slow])


def test_every_single_evaluation_option_has_a_range():
    cmds = {o.command for o in OPTIONS}
    assert {"vibration-params", "sweep-time", "engage", "impact", "search-time"} <= cmds
    assert len(OPTIONS) >= 40


@FAST
@given(data=st.data())
def test_bad_cli_values_are_clean_one_line_errors(data):
    o = data.draw(st.sampled_from(OPTIONS), label="option")
    text = data.draw(st.sampled_from(bad_cli_texts(o)), label="value")
    r = run_cli([o.command, f"{o.option}={text}"])
    assert r.traceback is None, r.traceback
    assert r.clean_error, (r.code, r.stderr)
    assert o.option in r.stderr
    assert r.seconds < 10


@FAST
@given(data=st.data())
def test_repeated_single_valued_option_is_an_error(data):
    o = data.draw(st.sampled_from(OPTIONS), label="option")
    lo = o.lo if o.lo is not None else 0
    v = str(int(lo) + 1) if o.kind == "int" else repr(float(lo) + (1e-3 if o.lo_open else 0))
    r = run_cli([o.command, o.option, v, o.option, v])
    assert r.clean_error and "more than once" in r.stderr, r.stderr


def _valid_value(data, o):
    lo, hi = VALID_SUBRANGE.get((o.command, o.option), (o.lo, o.hi))
    lo = -1e3 if lo is None else lo
    hi = 1e3 if hi is None else hi
    if o.kind == "int":
        return str(data.draw(st.integers(int(lo), int(min(hi, 2**32) - 1)), label="value"))
    x = data.draw(st.floats(lo, hi, exclude_min=o.lo_open and lo == o.lo,
                            exclude_max=o.hi_open and hi == o.hi), label="value")
    return repr(x)


@settings(max_examples=15, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data())
def test_valid_cli_values_are_never_refused(data):
    o = data.draw(st.sampled_from(OPTIONS), label="option")
    v = _valid_value(data, o)
    extra = fast_args(o.command, o.option)
    r = run_cli([o.command, *extra, f"{o.option}={v}", "--json"])
    assert r.traceback is None, r.traceback
    assert r.code == 0 or "work budget" in r.stderr, r.stderr
    if r.code == 0:
        json.loads(r.stdout, parse_constant=_no_constants)


def _no_constants(name):
    raise AssertionError(f"{name} in --json output")


@pytest.mark.parametrize("argv", [
    ["vibration-params", "--uncertainty-mm", "1", "--tolerance-mm", "10", "--json"],
    ["sweep-time", "--t-max-s", "0.5", "--json"],
    ["engage", "--x-mm", "50", "--y-mm", "50", "--t-max-s", "1", "--json"],  # a timeout
])
def test_json_is_strict_and_says_why_a_value_is_missing(argv):
    r = run_cli(argv)
    assert r.code == 0, r.stderr
    out = json.loads(r.stdout, parse_constant=_no_constants)
    for k, v in out.items():
        if v is None and not k.endswith("_reason") and k != "binding_limit":
            assert isinstance(out.get(f"{k}_reason"), str), k
    if argv[0] == "vibration-params":
        assert out["omega_rad_s"] is None and "U fits inside T" in out["omega_rad_s_reason"]
    if argv[0] == "engage":
        assert out["outcome"] == "timeout" and out["engagement_time_s"] is None
        assert "did not engage" in out["final_offset_mm_reason"]


@pytest.mark.parametrize("argv", [
    ["sweep-time", "--uncertainty-mm", "900"],
    ["sweep-time", "--omega-rad-s", "1000", "--t-max-s", "3600"],
    ["engage", "--sample-rate-hz", "1000", "--t-max-s", "600"],
])
def test_requests_over_budget_are_refused_up_front(argv):
    r = run_cli(argv)
    assert r.clean_error and "work budget" in r.stderr and r.seconds < 5, r.stderr


@FAST
@given(data=st.data())
def test_bad_study_values_are_one_line_errors_naming_the_key(data):
    leaf = data.draw(st.sampled_from(LEAVES), label="key")
    value = data.draw(st.sampled_from(bad_study_values(leaf)), label="value")
    cfg = with_value(leaf.study, leaf, value)
    with pytest.raises(ParameterError) as ei:
        load_study_config(leaf.study, cfg, source="fuzz.toml")
    msg = str(ei.value)
    assert "\n" not in msg and msg.startswith("fuzz.toml: ")
    assert leaf.key in msg or leaf.path[-1] in msg, (leaf.key, msg)


@FAST
@given(data=st.data())
def test_unknown_keys_are_refused(data):
    leaf = data.draw(st.sampled_from(LEAVES), label="key")
    cfg = with_value(leaf.study, leaf, leaf.default)
    node = cfg
    for p in leaf.path[:-1]:
        node = node[p]
    node[leaf.path[-1] + "_typo"] = leaf.default if leaf.default is not None else 1.0
    with pytest.raises(ParameterError, match="unknown key"):
        load_study_config(leaf.study, cfg)


@FAST
@given(data=st.data())
def test_valid_study_values_are_never_refused(data):
    numeric = [lf for lf in LEAVES if lf.kind in ("real", "int", "optreal")]
    leaf = data.draw(st.sampled_from(numeric), label="key")
    lo = -1e3 if leaf.lo is None else leaf.lo
    hi = 1e3 if leaf.hi is None else leaf.hi
    if leaf.kind == "int":
        v = data.draw(st.integers(int(math.ceil(lo)), int(hi) - (1 if hi == 2**32 else 0)))
    else:
        v = data.draw(st.floats(lo, hi, exclude_min=True, exclude_max=True))
    try:
        cfg = load_study_config(leaf.study, with_value(leaf.study, leaf, v))
    except ParameterError as exc:
        # cross-key checks: the stated work budget, or an order the key itself must keep
        assert any(w in str(exc) for w in ("work budget", "must be <", "lo < hi", "singular",
                                           "must include the study amplitude")), str(exc)
        return
    node = cfg
    for p in leaf.path[:-1]:
        node = node[p]
    assert node[leaf.path[-1]] == v


STUDY_COMMANDS = {"frequency_ratio": "study-frequency-ratio", "impact": "study-impact",
                  "placement": "optimise-placement", "engagement": "study-engagement",
                  "codesign": "study-codesign", "strategies": "study-strategies"}


def _toml_text(v):
    import tomli_w

    if isinstance(v, float) and not math.isfinite(v):
        return "nan" if math.isnan(v) else ("inf" if v > 0 else "-inf")
    return tomli_w.dumps({"v": v}).split("=", 1)[1].strip()


@FAST
@given(data=st.data())
def test_study_commands_refuse_bad_set_values_before_any_work(data, tmp_path_factory):
    """Every study command, driven through --set with a bad value of a random key."""
    leaf = data.draw(st.sampled_from([lf for lf in LEAVES if lf.kind != "str"]), label="key")
    value = data.draw(st.sampled_from([v for v in bad_study_values(leaf)
                                       if not isinstance(v, dict)]), label="value")
    out = tmp_path_factory.mktemp("o") / "out"
    r = run_cli([STUDY_COMMANDS[leaf.study], "--out", str(out), "--no-progress",
                 "--set", f"{leaf.key}={_toml_text(value)}"])
    assert r.traceback is None, r.traceback
    assert r.clean_error, r.stderr
    assert leaf.path[-1] in r.stderr, r.stderr
    assert not out.exists() and r.seconds < 10


@pytest.mark.parametrize("command", list(STUDY_COMMANDS.values()))
@pytest.mark.parametrize("fault", ["file", "file/sub", "/proc/pegvib_out", "/sys/pegvib_out"])
def test_output_folder_faults_in_process(command, fault, tmp_path):
    (tmp_path / "file").write_text("x")
    out = fault if fault.startswith("/") else str(tmp_path / fault)
    r = run_cli([command, "--out", out, "--no-progress"])
    assert r.clean_error and "output folder" in r.stderr, r.stderr
    assert r.seconds < 10


@settings(max_examples=10, deadline=None, derandomize=True)
@given(study=st.sampled_from(list(STUDY_COMMANDS)))
def test_check_config_accepts_every_packaged_file_and_init_copies_it(study, tmp_path_factory):
    d = tmp_path_factory.mktemp("cfg")
    assert run_cli(["init-config", study, str(d / "x.toml")]).code == 0
    r = run_cli(["check-config", str(d / "x.toml"), "--study", study])
    assert r.code == 0 and "valid" in r.stdout


@pytest.mark.parametrize("study", list(STUDIES))
def test_every_key_refuses_every_listed_bad_value(study):
    """Exhaustive companion of the random test: each key of the schema × each bad value."""
    accepted = []
    for leaf in [lf for lf in LEAVES if lf.study == study]:
        for value in bad_study_values(leaf):
            try:
                load_study_config(study, with_value(study, leaf, value), source="f.toml")
            except ParameterError as exc:
                assert "\n" not in str(exc) and leaf.path[-1] in str(exc), str(exc)
            else:
                accepted.append((leaf.key, value))
    assert not accepted
