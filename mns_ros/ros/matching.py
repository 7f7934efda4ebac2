"""Is the graph connected? Read from the nodes' /diagnostics (pure Python, no ROS).

A reliable message reaches a subscriber only when both ends have matched: the
subscription the publisher (its ``publishers/<topic>`` count) and the publisher the
subscription (its ``subscribers/<topic>`` count). DDS matches the two directions
separately, each when that end's participant learns of the other, so one may lag the
other by a second or more on a loaded machine; a check of one side only lets a node's
first messages go unheard.

After a node is started again, the old process's endpoints stay matched in the other
nodes until their lease runs out (about 20 s with Fast DDS), so the other nodes' current
counts cannot show the new process. Their ``*_total/<topic>`` counts (every match since
the node started) can: each grows by one when the new process is matched.

``diagnostics`` everywhere here maps a node name to its latest /diagnostics values.
"""

from __future__ import annotations

INPUTS, OUTPUTS = "publishers", "subscribers"


def _topics(values: dict[str, str], side: str) -> dict[str, int]:
    """topic -> current matched count, for one side of one node's values."""
    prefix = side + "/"
    return {
        k[len(side) :]: int(v) for k, v in values.items() if k.startswith(prefix) and v.isdigit()
    }


def unmatched(diagnostics: dict[str, dict[str, str]], nodes, also_reading=()) -> list[str]:
    """What is not yet matched among ``nodes``, both ways: each node's subscription to as
    many publishers as there are publishing nodes (at least one), and each node's
    publisher to as many subscriptions as there are subscribing nodes, plus one per time
    its topic is listed in ``also_reading`` (the caller's subscriptions). Empty when every message
    published
    from now on reaches every one of them. Items read 'stsp: no /diagnostics',
    'bal_pf: /stsp/code has 0 of 1 publishers', 'stsp: /stsp/code has 1 of 3 subscribers'."""
    have = {n: diagnostics[n] for n in nodes if n in diagnostics}
    reads = {n: _topics(v, INPUTS) for n, v in have.items()}
    writes = {n: _topics(v, OUTPUTS) for n, v in have.items()}
    out = [f"{n}: no /diagnostics" for n in nodes if n not in have]
    for n in have:
        for topic, count in reads[n].items():
            want = max(1, sum(topic in w for m, w in writes.items() if m != n))
            if count < want:
                out.append(f"{n}: {topic} has {count} of {want} publishers")
        for topic, count in writes[n].items():
            want = sum(topic in r for m, r in reads.items() if m != n) + list(also_reading).count(
                topic
            )
            if count < want:
                out.append(f"{n}: {topic} has {count} of {want} subscribers")
    return out


def unheard(
    diagnostics: dict[str, dict[str, str]], nodes, offered: dict[str, int], local_readers=()
) -> list[str]:
    """What keeps the caller's publishers from reaching every node of ``nodes`` that
    subscribes to their topics. ``offered``: topic -> the caller's publisher's current
    matched count, which must reach the subscribing nodes plus ``local_readers`` (the
    caller's own subscriptions, one per listing); each subscribing node must count a
    publisher more than the nodes that publish the topic (the caller's)."""
    reads = {n: _topics(v, INPUTS) for n, v in diagnostics.items() if n in nodes}
    writes = {n: _topics(v, OUTPUTS) for n, v in diagnostics.items() if n in nodes}
    out = [f"{n}: no /diagnostics" for n in nodes if n not in diagnostics]
    for topic, count in offered.items():
        readers = [n for n, r in reads.items() if topic in r]
        want = len(readers) + list(local_readers).count(topic)
        if count < want:
            out.append(f"{topic}: our publisher has {count} of {want} subscribers")
        for n in readers:
            need = sum(topic in w for m, w in writes.items() if m != n) + 1
            if reads[n][topic] < need:
                out.append(f"{n}: {topic} has {reads[n][topic]} of {need} publishers")
    return out


def not_rejoined(
    before: dict[str, dict[str, str]], now: dict[str, dict[str, str]], node: str
) -> list[str]:
    """What is missing before ``node``, started again since the snapshot ``before``, is
    connected as its old process was: a new pid; each of its subscriptions and publishers
    matched as many times as the old one's were; and every other node that published to
    it or subscribed to it has matched one more endpoint since ``before`` (the new one)."""
    old, new = before.get(node), now.get(node)
    if old is None:
        return [f"{node}: not in the snapshot taken before"]
    if new is None or new.get("pid") == old.get("pid"):
        return [f"{node}: no /diagnostics from a new process"]
    out = []
    for side in (INPUTS, OUTPUTS):
        have = _topics(new, side)
        for topic, count in _topics(old, side).items():
            if have.get(topic, 0) < count:
                out.append(f"{node}: {topic} has {have.get(topic, 0)} of {count} {side}")
    for other, values in before.items():
        if other == node or other not in now:
            continue
        # the other end of each of the node's inputs is a publisher there, and vice versa
        for side, theirs in ((INPUTS, OUTPUTS), (OUTPUTS, INPUTS)):
            for topic in _topics(old, side):
                key = f"{theirs}_total{topic}"
                if key in values and int(now[other].get(key, "0")) < int(values[key]) + 1:
                    out.append(f"{other}: {topic} has not matched the new {node}")
    return out
