"""DDS on loopback only when discovery is asked to stay on this host.

With ``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`` rmw_fastrtps keeps discovery on the host
but adds a UDP transport of its own that binds to 0.0.0.0 and sends from the LAN address.
The Fast DDS profile the package ships (``config/dds/localhost_only.xml``: shared memory,
UDP on 127.0.0.1 only, unicast discovery to 127.0.0.1) does the same discovery with every
socket on loopback; the range is then SYSTEM_DEFAULT so that rmw leaves the profile's
transports alone. Processes set up this way and plain LOCALHOST ones find each other.
A user's own profile, static peers or another RMW are left as they are; a child asked for
another range or static peers (the environment of a parent set up so, changed) gets it."""

from __future__ import annotations

import os
from collections.abc import Mapping

from ..paths import share_path

__all__ = ["LOOPBACK_PROFILE", "apply_loopback", "loopback_env"]

LOOPBACK_PROFILE = share_path("config", "dds", "localhost_only.xml")
RANGE = "ROS_AUTOMATIC_DISCOVERY_RANGE"
PROFILE = "FASTDDS_DEFAULT_PROFILES_FILE"
MARK = "MNS_DDS_LOOPBACK"  # names the profile this module set (mns check shows it)


def loopback_env(env: Mapping[str, str]) -> dict[str, str]:
    """``env`` for a process whose DDS sockets must stay on loopback (see the module)."""
    out = dict(env)
    if out.get(MARK) and out.get(PROFILE) == LOOPBACK_PROFILE:  # set up so by a parent
        if out.get(RANGE) == "SYSTEM_DEFAULT" and not out.get("ROS_STATIC_PEERS"):
            return out
        # asked for something else since (another range, static peers): undo it
        out.pop(PROFILE)
        out.pop(MARK)
        if out.get(RANGE) == "SYSTEM_DEFAULT":
            out[RANGE] = "LOCALHOST"
    if out.get(RANGE) != "LOCALHOST":
        return out
    own = ("FASTDDS_DEFAULT_PROFILES_FILE", "FASTRTPS_DEFAULT_PROFILES_FILE", "ROS_STATIC_PEERS")
    if any(out.get(k) for k in own):
        return out
    if out.get("RMW_IMPLEMENTATION", "rmw_fastrtps_cpp") != "rmw_fastrtps_cpp":
        return out
    if not os.path.isfile(LOOPBACK_PROFILE):
        return out
    out.update({PROFILE: LOOPBACK_PROFILE, RANGE: "SYSTEM_DEFAULT", MARK: "1"})
    return out


def apply_loopback() -> None:
    """Set this process up so (before its first rclpy.init): Fast DDS reads the profile
    when it creates the first participant."""
    os.environ.update(loopback_env(os.environ))
