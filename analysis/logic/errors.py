"""The errors of CTL: parsing (with the column of the problem), names, checking."""

from __future__ import annotations

from cpn.errors import CPNError

__all__ = ["CTLError", "CTLSyntaxError", "CTLNameError"]


class CTLError(CPNError, ValueError):
    """Root of the errors of CTL parsing and checking."""


class CTLSyntaxError(CTLError):
    """A formula text that does not follow the grammar; carries the 1-based ``column``."""

    def __init__(self, message: str, text: str, column: int) -> None:
        self.message = message
        self.text = text
        self.column = column
        super().__init__(f"column {column}: {message}\n  {text}\n  {' ' * (column - 1)}^")


class CTLNameError(CTLError, KeyError):
    """A place, transition or predicate name that the net (or the environment) does not have."""

    def __str__(self) -> str:
        return str(self.args[0]) if self.args else ""
