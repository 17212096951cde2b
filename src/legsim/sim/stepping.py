"""The outer stepping loop both simulation loops share (sim/loop.py, sim/biped_loop.py)."""

from legsim.core.errors import SimulationDiverged

PROGRESS_EVERY_S = 0.1  # [s] of simulated time between progress callbacks


def step_to_end(loop, progress) -> tuple[str, str | None]:
    """Step ``loop`` (``_step(k)`` -> fell, ``n_steps``, ``dt`` [s], ``fell_at_s``, and
    ``stop_requested``, which outside code may set) to its end, a fall, a stop request or a
    divergence, calling progress(t [s]) every PROGRESS_EVERY_S when given. Returns (status,
    message): ("ok", None) at the end, ("ok", "stopped at …"), ("fell", …) or ("diverged", …)."""
    progress_every = max(1, round(PROGRESS_EVERY_S / loop.dt))
    try:
        for k in range(loop.n_steps):
            if loop._step(k):
                return "fell", f"fell at t = {loop.fell_at_s:.3f} s"
            if progress is not None and (k + 1) % progress_every == 0:
                progress((k + 1) * loop.dt)
            if loop.stop_requested:
                return "ok", f"stopped at t = {(k + 1) * loop.dt:.3f} s"
    except SimulationDiverged as err:
        return "diverged", str(err)
    return "ok", None
