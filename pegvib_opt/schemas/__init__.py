"""One pydantic schema per study file: the single source of every default, and the one
place that says what the file means.

:func:`load_study_config` validates the whole file (every section, the Optuna one
included) before any computation and returns the complete nested dict, defaults
filled in::

    cfg = load_study_config("engagement", config)

Each schema module also parses that dict once into the typed, frozen settings object
its workflow reads (``schemas.<study>.settings(raw, ...)``; all of them through
:func:`study_settings`)::

    s = study_settings("engagement", config)   # an EngagementSettings

A bad file is one :class:`~pegvib_opt.errors.ParameterError` line naming the file,
the key path, the value and the valid range. The default files ship inside the
package (``pegvib_opt/configs/<study>.toml``, see :func:`packaged_config`).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from importlib import resources
from pathlib import Path
from typing import Any

from pydantic import BaseModel, ValidationError

from .. import config as _config
from ..errors import ParameterError
from ._base import format_validation_error

__all__ = ["STUDIES", "study_name", "schema", "load_study_config", "study_defaults",
           "packaged_config", "apply_overrides", "effective_config_toml", "infer_study",
           "study_settings"]

#: study name -> "module:class" of its schema
STUDIES = {
    "frequency_ratio": "frequency_ratio:FrequencyRatioConfig",
    "impact": "impact:ImpactConfig",
    "placement": "placement:PlacementConfig",
    "engagement": "engagement:EngagementConfig",
    "codesign": "codesign:CodesignConfig",
    "strategies": "strategies:StrategiesConfig",
}
_ALIASES = {
    "frequency-ratio": "frequency_ratio", "study-frequency-ratio": "frequency_ratio",
    "study-impact": "impact", "optimise-placement": "placement",
    "optimize-placement": "placement", "study-engagement": "engagement",
    "study-codesign": "codesign", "study-strategies": "strategies",
}


def study_name(name: str) -> str:
    """Canonical study name (``frequency-ratio`` and the command names are accepted)."""
    n = _ALIASES.get(name, name)
    if n not in STUDIES:
        raise ParameterError(f"study must be one of {', '.join(s.replace('_', '-') for s in STUDIES)}"
                             f" (got {name!r})")
    return n


def schema(study: str) -> type[BaseModel]:
    """The pydantic model of a study file."""
    import importlib

    mod, cls = STUDIES[study_name(study)].split(":")
    return getattr(importlib.import_module(f".{mod}", __name__), cls)


def _dump(model: BaseModel) -> dict[str, Any]:
    to = getattr(model, "to_config", None)
    return to() if to is not None else model.model_dump()


def _read(path: str | Path) -> dict[str, Any]:
    return _config.load_toml(path)


def load_study_config(study: str, config: Mapping[str, Any] | str | Path | None = None, *,
                      source: str | None = None) -> dict[str, Any]:
    """Validate a study configuration and return it complete (defaults filled in).

    ``config`` is the parsed TOML (a mapping), a path to a TOML file, or ``None`` for
    the packaged default file. ``source`` names the file in error messages.
    """
    cls = schema(study)
    if config is None:
        config = packaged_config(study)
    if isinstance(config, (str, Path)):
        source = source or str(config)
        config = _read(config)
    if not isinstance(config, Mapping):
        raise ParameterError(f"{source or 'config'}: a study configuration must be a table "
                             f"(got {type(config).__name__})")
    try:
        model = cls.model_validate(dict(config))
    except ValidationError as exc:
        raise ParameterError(format_validation_error(exc, cls, source or "config")) from None
    except ParameterError as exc:  # raised by a library check inside a validator
        raise ParameterError(f"{source or 'config'}: {exc}") from None
    return _dump(model)


def study_settings(study: str, config: Mapping[str, Any] | None = None, *,
                   out: str | Path | None = None, progress: bool = False) -> Any:
    """The typed, frozen settings object the study's workflow reads, built by its schema
    module's ``settings`` from ``config`` (the parsed TOML; ``None``: the defaults).
    ``out`` is the output folder for the studies whose settings name files in it
    (frequency-ratio, strategies; default: a folder that is never written)."""
    import importlib
    import tempfile

    name = study_name(study)
    mod = importlib.import_module(f".{STUDIES[name].split(':')[0]}", __name__)
    raw = {} if config is None else config
    folder = Path(out) if out is not None else Path(tempfile.gettempdir()) / "pegvib-opt-preflight"
    if name == "frequency_ratio":
        return mod.settings(raw, folder, progress)
    if name == "strategies":
        return mod.settings(raw, folder)
    if name == "engagement":
        return mod.settings(raw, progress=progress)
    return mod.settings(raw)


def study_defaults(study: str) -> dict[str, Any]:
    """The complete default configuration of a study (from its schema)."""
    return _dump(schema(study)())


def packaged_config(study: str) -> Path:
    """Path of the default study file shipped inside the package."""
    ref = resources.files("pegvib_opt") / "configs" / f"{study_name(study)}.toml"
    return Path(str(ref))


def infer_study(path: str | Path, table: Mapping[str, Any]) -> str:
    """The study a file belongs to: from its name, else from its sections."""
    stem = Path(path).stem.replace("-", "_")
    if stem in STUDIES:
        return stem
    cands = [s for s in STUDIES if set(table) and set(table) <= set(schema(s).model_fields)]
    if len(cands) == 1:
        return cands[0]
    raise ParameterError(f"cannot tell which study {str(path)!r} is for "
                         f"(candidates: {', '.join(cands) or 'none'}); give --study")


#: ``--set`` parsing lives in :mod:`pegvib_opt.config` (issue 18); the old private name
_parse_value = _config.parse_value


def apply_overrides(study: str, config: Mapping[str, Any], sets: Sequence[str], *,
                    source: str = "config") -> dict[str, Any]:
    """Apply ``--set section.key=value`` overrides and validate the result.

    The overrides are parsed and applied by :func:`pegvib_opt.config.apply_sets`; the
    value is then typed through the schema (``--set sweep.omega_rad_s=abc`` is
    refused); a key given twice is an error.
    """
    cfg = load_study_config(study, config, source=source)
    return load_study_config(study, _config.apply_sets(cfg, sets), source=f"{source} with --set")


def _drop_none(d: Any) -> Any:
    if isinstance(d, Mapping):
        return {k: _drop_none(v) for k, v in d.items() if v is not None}
    if isinstance(d, (list, tuple)):
        return [_drop_none(v) for v in d]
    return d


def effective_config_toml(study: str, cfg: Mapping[str, Any], *, header: str = "") -> str:
    """The complete configuration as TOML text (keys whose value is "unset" omitted)."""
    import tomli_w

    head = "".join(f"# {line}\n" for line in header.splitlines())
    return head + tomli_w.dumps(_drop_none(dict(cfg)))
