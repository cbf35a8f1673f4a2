"""The one error type of simulation: an object that cannot be built, loaded or rendered."""


class SimError(RuntimeError):
    """An object could not be simulated; the message names the object and the file at fault."""

    def __init__(self, object_id: str, problem: str, path: str | None = None) -> None:
        self.object_id = object_id
        self.problem = problem
        self.path = path
        where = f" ({path})" if path else ""
        super().__init__(f"object {object_id}{where}: {problem}")
