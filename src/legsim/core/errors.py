"""Error types that the CLI turns into one clear line and exit code 2, and the shortening of the
values those lines echo."""

import re

CLIP_CHARS = 80  # a value echoed in an error line keeps its first this many characters ...
CLIP_ABOVE = 300  # ... when it is longer than this (file paths stay whole)
MAX_LINE_CHARS = 1000  # an error line longer than this loses its middle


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


def clip(text: str, keep: int = CLIP_CHARS) -> str:
    """``text`` itself when at most CLIP_ABOVE long, else its first ``keep`` characters inside the quotes, brackets and closing
    punctuation it had, and how long it was: ``'1111…' (5000 characters):``."""
    lead, core, closing, separator = re.fullmatch(r"([\"'(\[{]*)(.*?)([\"')\]}]*)([:;,.]*)", text, re.S).groups()
    if len(core) <= max(keep + 20, CLIP_ABOVE):
        return text
    return f"{lead}{core[:keep]}…{closing} ({len(core)} characters){separator}"


def one_line(message: str) -> str:
    """An error message as one readable line: whitespace runs become one space, a long word
    (an echoed value) is clipped, and a line still longer than MAX_LINE_CHARS keeps its start
    (what was wrong) and its end (what is allowed)."""
    line = " ".join(clip(word) for word in message.split())
    if len(line) <= MAX_LINE_CHARS:
        return line
    half = MAX_LINE_CHARS // 2
    return f"{line[:half]} … ({len(line) - 2 * half} characters left out) … {line[-half:]}"


def error_line(err: BaseException) -> str:
    """``<Type>: <message>`` of an exception as one line (one_line)."""
    return one_line(f"{type(err).__name__}: {err}")
