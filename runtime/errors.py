"""Diagram errors that name the file, the line and the key, collected before raising."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Where:
    """A place in a diagram file: ``file:line`` and the dotted key path."""

    file: str
    line: int | None
    key: str

    def __str__(self) -> str:
        line = f":{self.line}" if self.line else ""
        return f"{self.file}{line}: {self.key}" if self.key else f"{self.file}{line}"


class DiagramError(Exception):
    """One or more problems with a diagram; ``str()`` is one line per problem."""

    def __init__(self, problems: list[tuple[Where, str]]):
        self.problems = problems
        super().__init__("\n".join(f"{w}: {msg}" for w, msg in problems))


class ErrorCollector:
    """Accumulates problems so that a check reports all of them at once."""

    def __init__(self) -> None:
        self.problems: list[tuple[Where, str]] = []
        self._seen: set[tuple[Where, str]] = set()

    def add(self, where: Where, message: str) -> None:
        """Record a problem once (a subsystem used N times reports its own lines once)."""
        # One line per problem: newlines inside a message would break the CLI's contract.
        problem = (where, " ".join(str(message).split()))
        if problem not in self._seen:
            self._seen.add(problem)
            self.problems.append(problem)

    def raise_if_any(self) -> None:
        if self.problems:
            raise DiagramError(self.problems)
