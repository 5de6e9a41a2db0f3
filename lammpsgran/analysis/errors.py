"""The analyses' two errors: bad input (names the parameter, the value and what is allowed;
the command line exits 2 on it) and a result read before the analysis ran."""

from __future__ import annotations

from lammpsgran.errors import InputError


class NotComputedError(AttributeError):
    pass


class AnalysisInputError(InputError):
    """Bad input to an analysis: names the parameter, the value and what is allowed."""

    @property
    def name(self) -> str:
        return self.key
