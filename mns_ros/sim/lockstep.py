"""Lockstep between the simulator and its controller (pure Python, used by ``arm_sim``).

Free-running, the simulator steps on its clock and applies whatever targets have arrived:
on a loaded machine the motor's answer to state s_k can come after s_(k+1), and the arm
is driven by stale targets - a grasp that differs from the offline one, or fails. In
lockstep an actor whose controller commands it (a command stamped with a state's time) is
*engaged*: the simulator does not step until the answer to its latest state has come.
A controller that lags behind is waited for until it has caught up. It lets go by ending
its job (a RESULT or ABANDONED event) or by falling silent (the caller gives up after a
timeout); commands stamped up to the state it let go at are then late ones and engage
nothing.
"""

from __future__ import annotations

__all__ = ["Lockstep"]


class Lockstep:
    def __init__(self) -> None:
        self.engaged: set[str] = set()
        self.answered: dict[str, int] = {}  # actor -> stamp (ns) of its latest command
        self.released: dict[str, int] = {}  # actor -> the state (ns) it was let go at

    def command(self, actor: str, t: int) -> None:
        """A command for ``actor`` stamped ``t`` (the state it answers) came."""
        self.answered[actor] = max(t, self.answered.get(actor, t))
        if t > self.released.get(actor, -1):
            self.engaged.add(actor)

    def waiting_for(self, state_t: int) -> list[str]:
        """The engaged actors that have not answered the state stamped ``state_t``."""
        return sorted(a for a in self.engaged if self.answered.get(a, -1) < state_t)

    def ready(self, state_t: int) -> bool:
        return not self.waiting_for(state_t)

    def release(self, actor: str, state_t: int) -> None:
        """``actor``'s controller is done at the state stamped ``state_t``."""
        self.engaged.discard(actor)
        self.released[actor] = state_t

    def give_up(self, state_t: int) -> list[str]:
        """Release the actors still owing an answer to ``state_t``; returns them."""
        late = self.waiting_for(state_t)
        for a in late:
            self.release(a, state_t)
        return late

    def reset(self) -> None:
        """The simulator's clock went back to zero: every stamp before is void."""
        self.engaged.clear()
        self.answered.clear()
        self.released.clear()
