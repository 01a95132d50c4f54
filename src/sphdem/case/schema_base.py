"""Shared field types of the case schema."""
from typing import Annotated

from pydantic import BaseModel, ConfigDict, Field

from ..errors import CaseError  # noqa: F401 - the schema's error, raised by every case module

Positive = Annotated[float, Field(gt=0, allow_inf_nan=False)]
NonNegative = Annotated[float, Field(ge=0, allow_inf_nan=False)]
Finite = Annotated[float, Field(allow_inf_nan=False)]


class Section(BaseModel):
    # strict: a boolean or a string is never taken for a number (TOML gives every value its type)
    model_config = ConfigDict(extra="forbid", validate_assignment=True, strict=True)
