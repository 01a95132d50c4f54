"""Shared field types of the case schema."""
from typing import Annotated

from pydantic import BaseModel, ConfigDict, Field

from ..errors import CaseError  # noqa: F401 - the schema's error, raised by every case module

#: json_schema_extra of a key that the compiled loops read as it is given: the field of the
#: same name in its section's record is made from this mark (case/records.py), so that such a
#: key is written once, here, plus where a loop reads it
LOOPS = {"loops": True}

Positive = Annotated[float, Field(gt=0, allow_inf_nan=False)]
NonNegative = Annotated[float, Field(ge=0, allow_inf_nan=False)]
Finite = Annotated[float, Field(allow_inf_nan=False)]


class Section(BaseModel):
    # strict: a boolean or a string is never taken for a number (TOML gives every value its type)
    model_config = ConfigDict(extra="forbid", validate_assignment=True, strict=True)

    @classmethod
    def loop_keys(cls) -> tuple:
        """The section's keys marked LOOPS, in the order of the schema."""
        return tuple(name for name, spec in cls.model_fields.items()
                     if (spec.json_schema_extra or {}).get("loops"))

    def loop_values(self, prefix: str = "") -> dict:
        """The keys marked LOOPS as the loops take them, named prefix + key (a bool as 0 / 1)."""
        values = {}
        for name in self.loop_keys():
            value = getattr(self, name)
            values[prefix + name] = int(value) if isinstance(value, bool) else value
        return values
