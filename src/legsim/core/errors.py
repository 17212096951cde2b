"""Error types that the CLI turns into one clear line and exit code 2."""


class LegsimInputError(ValueError):
    """Bad user input (config, scenario, CLI argument): the message is one line naming what was
    wrong and what is allowed."""


class SimulationDiverged(RuntimeError):
    """The simulation produced NaN/inf or MuJoCo reported an instability.

    Attributes:
        time_s: simulation time at which the divergence was detected [s].
        quantity: name of the quantity that went bad.
    """

    def __init__(self, time_s: float, quantity: str, hint: str):
        self.time_s = time_s
        self.quantity = quantity
        super().__init__(f"simulation diverged at t = {time_s:.4f} s: {quantity}; {hint}")


MAX_ERROR_LINE = 400  # [characters] an error line longer than this is cut


def error_line(err: BaseException) -> str:
    """``<Type>: <message>`` on one line (whitespace runs become one space), cut to MAX_ERROR_LINE."""
    line = " ".join(f"{type(err).__name__}: {err}".split())
    return line if len(line) <= MAX_ERROR_LINE else line[: MAX_ERROR_LINE - 1] + "…"
