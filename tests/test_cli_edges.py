"""Consistent edges of the command line (issue 24): inputs echoed as given, mm beside mm,
events as JSON lines, only the options a command can use, errors in the option's unit,
and search-worker reading the packaged study file with --set like the study command."""

import json

import pytest

from pegvib_opt.cli import build_parser
from pegvib_opt.cli import main as cli_main


def _help(cmd):
    return build_parser()._subparsers._group_actions[0].choices[cmd].format_help()


def test_storage_and_dask_options_only_where_the_study_uses_them():
    from pegvib_opt._args import DASK_COMMANDS, STORAGE_COMMANDS

    for cmd in ("study-impact", "optimise-placement", "study-engagement", "study-strategies",
                "study-frequency-ratio", "study-codesign"):
        h = _help(cmd)
        assert ("--storage" in h) == (cmd in STORAGE_COMMANDS), cmd
        assert ("--dask-scheduler" in h) == (cmd in DASK_COMMANDS), cmd
    assert cli_main(["study-impact", "--storage", "x.journal"]) == 2  # not offered: usage error


def test_engage_events_are_json_lines(capsys):
    assert cli_main(["engage", "--x-mm", "4", "--y-mm", "4", "--events"]) == 0
    out = capsys.readouterr().out.splitlines()
    i = out.index("events:")
    events = [json.loads(line) for line in out[i + 1:]]
    assert events and all(set(e) == {"t_s", "event"} for e in events)
    assert [e["t_s"] for e in events] == sorted(e["t_s"] for e in events)
    assert cli_main(["engage", "--x-mm", "4", "--y-mm", "4", "--events", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["events"] == events


def test_codesign_eval_echoes_its_inputs_and_gives_lengths_in_mm(capsys):
    assert cli_main(["codesign-eval", "--alpha-deg", "30", "--chamfer-width-mm", "2.2",
                     "--hole-x-mm", "500", "--hole-y-mm", "400", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["alpha_deg"] == 30 and repr(out["alpha_deg"]) in ("30", "30.0")
    assert out["hole_x_mm"] == 500 and out["hole_y_mm"] == 400
    assert "hole_x_m" not in out and "hole_y_m" not in out
    # the metre spelling of earlier releases still works and gives the same design
    assert cli_main(["codesign-eval", "--alpha-deg", "30", "--hole-x-m", "0.5",
                     "--hole-y-m", "0.4", "--json"]) == 0
    again = json.loads(capsys.readouterr().out)
    assert again == out


@pytest.mark.parametrize("argv, option, unit", [
    (["--path", "spiral", "--pitch-mm", "50"], "--pitch-mm", "mm"),
    (["--path", "raster", "--spacing-mm", "50", "--orientation-deg", "30"], "--spacing-mm", "deg"),
])
def test_search_time_errors_are_in_the_options_units(capsys, argv, option, unit):
    assert cli_main(["search-time", *argv]) == 2
    err = capsys.readouterr().err
    assert option in err and "(got 50)" in err and unit in err
    assert "_m " not in err and " m " not in err and " rad" not in err


def test_search_worker_defaults_to_the_packaged_file_and_takes_set():
    h = _help("search-worker")
    assert "--set" in h and "studies/frequency_ratio.toml" not in h


def test_the_cli_offers_exactly_the_library_path_families():
    from pegvib_opt._args import PATH_FAMILIES
    from pegvib_opt.paths import FAMILIES
    from pegvib_opt.schemas.strategies import _FAMILIES

    assert PATH_FAMILIES == tuple(FAMILIES) == _FAMILIES
    for cmd in ("search-time", "export-path"):
        for fam in PATH_FAMILIES:
            assert fam in _help(cmd)
