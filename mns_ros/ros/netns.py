"""Two "hosts" on one machine: two Linux network namespaces joined by a veth pair, each
with only its loopback and its end of the link, so DDS discovery and data between them
can only cross that link (for the two-host test and ``mns bench graph --split``).

Needs the right to make network namespaces (root or CAP_SYS_ADMIN and ``ip``); without
it :class:`TwoHosts` raises :class:`NetnsError` with one line saying why."""

from __future__ import annotations

import os
import shutil
import subprocess
from collections.abc import Sequence

from . import dds

__all__ = ["NetnsError", "TwoHosts"]


class NetnsError(RuntimeError):
    """The network namespaces could not be made here."""


def _ip(*args: str) -> None:
    out = subprocess.run(["ip", *args], capture_output=True, text=True, timeout=30)
    if out.returncode != 0:
        why = (out.stderr or out.stdout).strip().splitlines()
        raise NetnsError(f"`ip {' '.join(args)}` failed: {why[-1] if why else out.returncode}")


class TwoHosts:
    """``with TwoHosts() as hosts:`` two network namespaces, ``robot`` and ``compute``
    (``hosts.wrap(host, argv)`` runs a command in one, ``hosts.env()`` is what a ROS
    process there needs), removed again at the end. Names and the /24 subnet are made
    from ``tag`` (default: this process's id), so runs side by side do not collide."""

    HOSTS = ("robot", "compute")

    def __init__(self, tag: int | None = None) -> None:
        tag = os.getpid() if tag is None else tag
        self.names = {h: f"mns{tag % 100000}{h[0]}" for h in self.HOSTS}
        net = tag % 250
        self.addresses = {"robot": f"10.231.{net}.1", "compute": f"10.231.{net}.2"}
        self.made: list[str] = []

    def __enter__(self) -> TwoHosts:
        if shutil.which("ip") is None:
            raise NetnsError("no `ip` command (iproute2) to make network namespaces with")
        try:
            for name in self.names.values():
                _ip("netns", "add", name)
                self.made.append(name)
            r, c = self.names["robot"], self.names["compute"]
            _ip("link", "add", f"{r}0", "type", "veth", "peer", "name", f"{c}0")
            for host, name in self.names.items():
                dev = f"{name}0"
                _ip("link", "set", dev, "netns", name)
                _ip("-n", name, "addr", "add", f"{self.addresses[host]}/24", "dev", dev)
                _ip("-n", name, "link", "set", dev, "up")
                _ip("-n", name, "link", "set", "lo", "up")
                # DDS discovery multicasts: on the link, the only way out of the namespace
                _ip("-n", name, "route", "add", "224.0.0.0/4", "dev", dev)
        except NetnsError:
            self.remove()
            raise
        return self

    def __exit__(self, *exc) -> None:
        self.remove()

    def remove(self) -> None:
        """Delete the namespaces (and with them the veth pair)."""
        for name in self.made:
            subprocess.run(["ip", "netns", "del", name], capture_output=True, timeout=30)
        self.made = []

    def wrap(self, host: str, argv: Sequence[str]) -> list[str]:
        """``argv`` run inside ``host``'s namespace (the process keeps its pid: ip execs)."""
        if host not in self.names:
            raise ValueError(f"unknown host {host!r}; the hosts are {', '.join(self.HOSTS)}")
        return ["ip", "netns", "exec", self.names[host], *argv]

    @staticmethod
    def env(base: dict[str, str] | None = None) -> dict[str, str]:
        """The environment of a ROS process in either namespace: discovery on the subnet
        (the link; the namespace has no other), and DDS over UDP only - shared memory
        would let two processes on this one machine bypass the link."""
        env = dict(os.environ if base is None else base)
        env.update(ROS_AUTOMATIC_DISCOVERY_RANGE="SUBNET", FASTDDS_BUILTIN_TRANSPORTS="UDPv4")
        env.pop("ROS_STATIC_PEERS", None)
        if env.get(dds.MARK):  # the loopback-only profile (mns_ros.ros.dds) cannot cross a link
            env.pop(dds.PROFILE, None)
            env.pop(dds.MARK, None)
        return env
