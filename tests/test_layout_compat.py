"""Issue 18 moved modules into runs/, strategies/ and paths/: every old module path
still imports, as the very same module object, with a DeprecationWarning, and the
public API list did not shrink."""

import importlib
import subprocess
import sys
import warnings

import pytest

import pegvib_opt
from pegvib_opt._compat import MOVED
from pegvib_opt.errors import ParameterError


def test_every_old_module_path_is_the_new_module_with_a_warning():
    # a fresh interpreter: in this one an old name may already sit in sys.modules
    code = (
        "import importlib, sys, warnings\n"
        "from pegvib_opt._compat import MOVED\n"
        "for old, new_name in sorted(MOVED.items()):\n"
        "    new = importlib.import_module(new_name)\n"
        "    warnings.simplefilter('error', DeprecationWarning)\n"
        "    try:\n"
        "        importlib.import_module(old)\n"
        "    except DeprecationWarning as w:\n"
        "        print('warned:', w)\n"
        "    warnings.simplefilter('ignore', DeprecationWarning)\n"
        "    assert importlib.import_module(old) is new, old\n"
        "    assert sys.modules[old] is new and new.__name__ == new_name, old\n"
    )
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    for old, new in MOVED.items():
        assert f"warned: {old} moved to {new}" in r.stdout, old


def test_old_attribute_paths_and_from_imports():
    with pytest.warns(DeprecationWarning):
        from pegvib_opt.search.strategy_field import polyline_first_hit  # noqa: F401
    new = importlib.import_module("pegvib_opt.strategies.field")
    assert polyline_first_hit is new.polyline_first_hit
    with warnings.catch_warnings():  # warned once per process, maybe already
        warnings.simplefilter("ignore", DeprecationWarning)
        assert pegvib_opt.path is importlib.import_module("pegvib_opt.paths.trajectories")
        assert pegvib_opt.search.strategies is importlib.import_module("pegvib_opt.strategies.evaluate")
    with pytest.raises(AttributeError):
        pegvib_opt.no_such_module  # noqa: B018


def test_public_api_resolves_and_did_not_shrink():
    # the 105 names of the public list before the move, each still importable
    assert len(pegvib_opt.__all__) >= 105 and len(set(pegvib_opt.__all__)) == len(pegvib_opt.__all__)
    for name in pegvib_opt.__all__:
        assert getattr(pegvib_opt, name) is not None, name
    assert pegvib_opt.LissajousPath.__module__ == "pegvib_opt.paths.trajectories"
    assert pegvib_opt.OffsetModel.__module__ == "pegvib_opt.strategies.offsets"


def test_config_keeps_only_toml_loading_and_set_and_forwards_moved_names():
    import pegvib_opt.config as config
    from pegvib_opt import schemas
    from pegvib_opt.runs._io import check_output_dir
    from pegvib_opt.schemas._base import grid_axis

    assert config.__all__ == ["load_toml", "parse_value", "apply_sets"]
    # --set is parsed and applied in config; the schema only types the result
    assert schemas._parse_value is config.parse_value
    raw = {"sweep": {"t_max_s": 60.0}}
    assert config.apply_sets(raw, ["sweep.t_max_s=30", "maps.a.k=[1, 2]"]) == {
        "sweep": {"t_max_s": 30}, "maps": {"a": {"k": [1, 2]}}}
    assert raw == {"sweep": {"t_max_s": 60.0}}  # not changed
    with pytest.raises(ParameterError, match="given twice"):
        config.apply_sets({}, ["a.b=1", "a.b=2"])
    with pytest.raises(ParameterError, match="is not a table"):
        config.apply_sets({"a": 1}, ["a.b=1"])
    with pytest.warns(DeprecationWarning, match="schemas._base.grid_axis"):
        assert config.axis is grid_axis
    with pytest.warns(DeprecationWarning, match="runs._io.check_output_dir"):
        assert config.check_output_dir is check_output_dir
    with pytest.raises(AttributeError):
        config.merge_defaults  # noqa: B018  (gone: the schemas fill every default)
