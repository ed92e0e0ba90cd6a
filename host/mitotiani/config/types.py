"""The value types a config file may hold, strict as TOML is: no strings for numbers, no
numbers for booleans, only finite numbers; and the settings every table shares."""
from __future__ import annotations

from typing import Annotated

from pydantic import AfterValidator, ConfigDict, Field, ValidationInfo

# Every table refuses keys it does not know: a misspelt key is an error, not a default.
TABLE = ConfigDict(extra="forbid")

Number = Annotated[float, Field(strict=True, allow_inf_nan=False)]
NonNegative = Annotated[Number, Field(ge=0)]
Positive = Annotated[Number, Field(gt=0)]
Integer = Annotated[int, Field(strict=True)]
NonNegativeInteger = Annotated[Integer, Field(ge=0)]
Flag = Annotated[bool, Field(strict=True)]
Text = Annotated[str, Field(strict=True, min_length=1)]


def _file_name(name: str) -> str:
    """A name that becomes a file's: no folder separator, no NUL (no file system takes it)."""
    if "/" in name:
        raise ValueError(f"{name!r} contains '/' (it names the run's files)")
    if "\0" in name:
        raise ValueError(f"{name!r} contains a NUL character (it names the run's files)")
    return name


FileName = Annotated[Text, AfterValidator(_file_name)]
Point = tuple[Number, Number]
Matrix = tuple[tuple[Number, ...], ...]


def context(info: ValidationInfo) -> dict:
    """What parse_config tells the validators (the file's folder, the robots, the run's
    length); empty when a model is built in Python, e.g. by dataclasses.replace."""
    return info.context if isinstance(info.context, dict) else {}
