"""The one error type of the object model."""


class OKSMValidationError(ValueError):
    """An OKSM or joint breaks a rule; the message names the field (and the file, if any)."""

    def __init__(self, field: str, problem: str, source: str | None = None) -> None:
        self.field = field
        self.problem = problem
        self.source = source
        where = f"{source}: " if source else ""
        super().__init__(f"{where}{field + ': ' if field else ''}{problem}")

    def in_source(self, source: str) -> "OKSMValidationError":
        """The same error, located in a file or table."""
        return OKSMValidationError(self.field, self.problem, source)
