"""Loopback only when asked (issue 14, item 12): with ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
every DDS socket of the graph's nodes, of `mns` and of the tests' own participant is bound
to 127.0.0.1 - none to 0.0.0.0 or a LAN address (rmw_fastrtps alone binds both)."""

from __future__ import annotations

import os
import socket
import struct
from pathlib import Path

import pytest
from helpers import fast_params, graph_up, wait_for

from mns_ros.graph import GRAPH
from mns_ros.ros.dds import LOOPBACK_PROFILE, loopback_env


def sockets(pid: int) -> list[str]:
    """'proto address:port' of every UDP and TCP socket the process holds (its fds' inodes
    looked up in /proc/PID/net)."""
    inodes = set()
    for fd in Path(f"/proc/{pid}/fd").iterdir():
        try:
            target = os.readlink(fd)
        except OSError:
            continue
        if target.startswith("socket:["):
            inodes.add(target[8:-1])
    found = []
    for proto in ("udp", "udp6", "tcp", "tcp6"):
        try:
            lines = Path(f"/proc/{pid}/net/{proto}").read_text().splitlines()[1:]
        except OSError:
            continue
        for line in lines:
            cols = line.split()
            if cols[9] not in inodes:
                continue
            addr, port = cols[1].split(":")
            raw = bytes.fromhex(addr)
            if len(raw) == 4:
                ip = socket.inet_ntop(socket.AF_INET, raw[::-1])
            else:  # four little-endian 32-bit words
                ip = socket.inet_ntop(
                    socket.AF_INET6, struct.pack("<4I", *struct.unpack(">4I", raw))
                )
            found.append(f"{proto} {ip}:{int(port, 16)}")
    return found


def not_loopback(found: list[str]) -> list[str]:
    return [s for s in found if s.split()[1].rsplit(":", 1)[0] not in ("127.0.0.1", "::1")]


@pytest.mark.unit
def test_the_profile_applies_only_when_localhost_is_asked_and_no_profile_is_given():
    env = loopback_env({"ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"})
    assert env["FASTDDS_DEFAULT_PROFILES_FILE"] == LOOPBACK_PROFILE
    assert os.path.isfile(LOOPBACK_PROFILE)
    assert env["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "SYSTEM_DEFAULT"  # rmw keeps its hands off
    assert loopback_env(env) == env  # once is enough
    for other in (
        {"ROS_AUTOMATIC_DISCOVERY_RANGE": "SUBNET"},
        {},
        {"ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST", "FASTDDS_DEFAULT_PROFILES_FILE": "/my.xml"},
        {"ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST", "ROS_STATIC_PEERS": "10.0.0.2"},
        {"ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST", "RMW_IMPLEMENTATION": "rmw_cyclonedds_cpp"},
    ):
        assert loopback_env(other) == other
    # a child of a process set up so, asked for another range or static peers, gets it
    subnet = loopback_env(dict(env, ROS_AUTOMATIC_DISCOVERY_RANGE="SUBNET"))
    assert subnet == {"ROS_AUTOMATIC_DISCOVERY_RANGE": "SUBNET"}
    peers = loopback_env(dict(env, ROS_STATIC_PEERS="10.0.0.2"))
    assert peers == {"ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST", "ROS_STATIC_PEERS": "10.0.0.2"}


@pytest.mark.graph
def test_every_dds_socket_of_the_graph_and_the_tests_is_on_loopback(graph_run, tmp_path, ros_node):
    with graph_up(tmp_path, graph_run.path, params=fast_params(tmp_path)) as up:
        pids = up.pids()
        assert sorted(pids) == sorted(s.name for s in GRAPH)
        # every node is in the graph as this test's participant sees it: discovery works
        names = {s.name for s in GRAPH}
        assert wait_for(lambda: names <= set(ros_node.get_node_names()), 60, node=ros_node)
        found = {name: sockets(pid) for name, pid in pids.items()}
        found["mns up"] = sockets(up.proc.pid)
        found["this test"] = sockets(os.getpid())
    assert all(found[n] for n in pids), found  # each node has its sockets
    wrong = {n: not_loopback(s) for n, s in found.items() if not_loopback(s)}
    assert not wrong, wrong
