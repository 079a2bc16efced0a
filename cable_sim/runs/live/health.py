"""What went wrong in a live simulation, counted by kind (the node's /diagnostics)."""

from dataclasses import dataclass, field

__all__ = ["REJECT_KINDS", "RESTART_KINDS", "Health"]

#: Why a sample is not used (counters of ``Health.rejected``).
REJECT_KINDS = ("nan", "unknown_joint", "missing_joint", "position_limit", "velocity_limit",
                "acceleration_limit", "time_backwards", "clock_jump", "gap")
#: Why the cable restarted from its installed state (counters of ``Health.restarts``).
RESTART_KINDS = ("clock_jump", "gap", "position_jump", "solver_failure", "model_guard")


@dataclass
class Health:
    """Counters since start: what was received, used, rejected, restarted, lost."""

    rejected: dict = field(default_factory=lambda: dict.fromkeys(REJECT_KINDS, 0))
    restarts: dict = field(default_factory=lambda: dict.fromkeys(RESTART_KINDS, 0))
    last_error: str = ""
    ignored_joints: set = field(default_factory=set)
    received: int = 0
    accepted: int = 0
    decimated: int = 0
    lost: int = 0          # transport losses seen as gaps in the stamps
    steps: int = 0
    wall_s: float = 0.0    # spent stepping and counting

    @property
    def restart_count(self):
        """All restarts."""
        return sum(self.restarts.values())
