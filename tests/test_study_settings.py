"""Issue 18: one place per study for the meaning of its file. Each study's schema module
builds the typed settings object its workflow reads (``schemas.<study>.settings``, all of
them through ``schemas.study_settings``); the object is frozen, and a bad value is a
ParameterError naming the key, raised while the settings are built (before any work)."""

import dataclasses

import pytest

from pegvib_opt.errors import ParameterError
from pegvib_opt.schemas import STUDIES, load_study_config, study_defaults, study_settings

#: study -> the settings class its schema module builds
CLASSES = {"frequency_ratio": "Settings", "impact": "ImpactSettings",
           "placement": "PlacementSettings", "engagement": "EngagementSettings",
           "codesign": "CodesignSettings", "strategies": "Ctx"}


def test_every_study_has_a_settings_class():
    assert set(CLASSES) == set(STUDIES)


@pytest.mark.parametrize("study", list(STUDIES))
def test_schema_builds_a_frozen_settings_object_from_the_completed_file(study, tmp_path):
    import importlib

    mod = importlib.import_module(f"pegvib_opt.schemas.{study}")
    s = study_settings(study, {}, out=tmp_path, progress=True)
    assert type(s) is getattr(mod, CLASSES[study])
    # the completed file, every default filled in, is what the settings were built from
    assert s.cfg == load_study_config(study, {}) == study_defaults(study)
    with pytest.raises((dataclasses.FrozenInstanceError, AttributeError)):
        s.cfg = {}
    assert list(tmp_path.iterdir()) == []  # building settings writes nothing


@pytest.mark.parametrize(("study", "raw", "match"), [
    ("impact", {"robot": {"a1_m": 0.0}}, "a1_m"),
    ("placement", {"conditions": {"impact_law": "stronge"}}, "not available in optimise-placement"),
    ("engagement", {"bench": {"max_step_ms": 0.0}}, "max_step_ms"),
    ("codesign", {"impact": {"impact_law": "stronge", "mu": 0.2, "mu_prime": 0.3}},
     "mu_prime must equal mu"),
    ("strategies", {"study": {"main_ratio": 9.0}}, "main_ratio"),
    ("frequency_ratio", {"sweep": {"omega_rad_s": -1.0}}, "omega_rad_s"),
])
def test_bad_value_is_a_parameter_error_while_the_settings_are_built(study, raw, match):
    with pytest.raises(ParameterError, match=match):
        study_settings(study, raw)
