"""The one error tree of the project: every error we raise on purpose is a MecoError."""


class MecoError(Exception):
    """Root of all errors raised by the twin and the engine."""


class UnknownName(MecoError, KeyError):
    """A name (family, robot, object, agent) that does not exist; the message lists the valid ones."""

    def __init__(self, kind: str, name: str, valid: list[str] | tuple[str, ...]) -> None:
        super().__init__(f"unknown {kind} {name!r}; valid: {', '.join(sorted(valid))}")
        self.kind, self.name, self.valid = kind, name, tuple(valid)

    def __str__(self) -> str:
        return self.args[0]
