"""Validation of JSON file contents with pydantic, and one way to name what is wrong."""

from __future__ import annotations

from pydantic import BaseModel, ValidationError

__all__ = ["validate", "error_location"]


def error_location(err: dict) -> str:
    """``openings[0].id``-style location of a pydantic error."""
    loc = ""
    for x in err["loc"]:
        loc += f"[{x}]" if isinstance(x, int) else (f".{x}" if loc else str(x))
    return loc or "(file)"


def validate(model: type[BaseModel], data, error: type[Exception], what: str, explain=None):
    """``model.model_validate(data)``, or ``error("<what>: <field>: <message>")`` for the first problem.

    ``explain(err, loc) -> str | None`` may give a clearer message for a known error.
    """
    try:
        return model.model_validate(data)
    except ValidationError as exc:
        err = exc.errors()[0]
        loc = error_location(err)
        msg = (explain(err, loc) if explain else None) or err["msg"].removeprefix("Value error, ")
        raise error(f"{what}: {loc}: {msg}") from None
