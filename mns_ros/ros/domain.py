"""A ROS_DOMAIN_ID of a run's own: domains 1-101 are tried in turn and the first whose
lock file can be taken is held until the process ends, so concurrent test runs (and CI)
on one machine never hear each other."""

from __future__ import annotations

import fcntl
import os
import tempfile

_held: list = []  # open lock files; closing one releases its domain


def claim_domain_id(first: int = 1, last: int = 101, start: int | None = None) -> int:
    """Claim a free domain id for the life of this process and return it."""
    span = last - first + 1
    start = (os.getpid() % span) if start is None else start
    lock_dir = os.path.join(tempfile.gettempdir(), "mns_ros-domains")
    os.makedirs(lock_dir, exist_ok=True)
    for i in range(span):
        domain = first + (start + i) % span
        f = open(os.path.join(lock_dir, f"{domain}.lock"), "w")
        try:
            fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            f.close()
            continue
        _held.append(f)
        return domain
    raise RuntimeError(f"every ROS domain id {first}-{last} is held by another run on this machine")
