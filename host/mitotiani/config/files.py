"""Reading a config file into the model: TOML in, a checked ExperimentConfig or one
ConfigError out."""
from __future__ import annotations

import tomllib
from importlib import resources
from pathlib import Path

from pydantic import TypeAdapter, ValidationError

from mitotiani.config.errors import ConfigError, from_validation_error
from mitotiani.config.experiment import ExperimentConfig

DEFAULT_CONFIG = "paper"


def read_toml(path: str | Path | None) -> tuple[dict, str, Path]:
    """The TOML dict of a config file, or of the bundled paper config when path is None."""
    if path is None:
        res = resources.files("mitotiani.data") / f"{DEFAULT_CONFIG}.toml"
        text, source, base = res.read_text(), f"{DEFAULT_CONFIG}.toml (bundled)", Path.cwd()
    else:
        p = Path(path)
        if not p.is_file():
            raise ConfigError("--config", f"file {p} does not exist")
        source, base = str(p), p.parent
        try:
            text = p.read_bytes().decode("utf-8")
        except UnicodeDecodeError as exc:
            raise ConfigError("<file>", f"not UTF-8 text: byte 0x{exc.object[exc.start]:02x} at "
                              f"position {exc.start} (save the file as UTF-8)", source) from None
        except OSError as exc:
            raise ConfigError("--config", f"cannot read {p}: {exc.strerror}") from None
    try:
        return tomllib.loads(text), source, base
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError("<file>", f"not valid TOML: {exc}", source) from exc


def validate(model: type, data: dict, source: str, base: Path | None):
    """`data` as a `model`; relative paths in it are taken from `base` (the file's folder)."""
    if not isinstance(data, dict):
        raise ConfigError("<file>", f"expected a table of tables, got {data!r}", source)
    try:
        return TypeAdapter(model).validate_python(
            data, context={"base": base or Path.cwd(), "source": source})
    except ValidationError as exc:
        raise from_validation_error(exc, model, source) from None


def parse_config(data: dict, source: str = "<dict>", base: Path | None = None) -> ExperimentConfig:
    """The experiment config of a TOML dict, with every key and value checked."""
    return validate(ExperimentConfig, data, source, base)
