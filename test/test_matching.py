"""Reading the graph's connectedness from /diagnostics counts (ros/matching.py): both
directions are needed, and a node started again is recognised by the other nodes'
cumulative counts while the old process's endpoints still count as matched."""

import pytest

from mns_ros.ros.matching import not_rejoined, unheard, unmatched

pytestmark = pytest.mark.unit


def diag(pid, **counts):
    """Diagnostics values: keyword ``publishers__stsp__code=1`` is 'publishers/stsp/code'."""
    return {"pid": str(pid), **{k.replace("__", "/"): str(v) for k, v in counts.items()}}


def graph(stsp_out=2, bal_in=1, bal_out=2, stsa_in=1, stsp_total=2, stsa_total=1, bal_pid=3):
    return {
        "stsp": diag(1, subscribers__stsp__code=stsp_out, subscribers_total__stsp__code=stsp_total),
        "bal_pf": diag(bal_pid, publishers__stsp__code=bal_in, subscribers__f5__mirror=bal_out),
        "stsa": diag(
            2,
            publishers__stsp__code=1,
            publishers__f5__mirror=stsa_in,
            publishers_total__f5__mirror=stsa_total,
        ),
    }


def test_a_connected_graph_has_nothing_unmatched():
    assert unmatched(graph(), ["stsp", "bal_pf", "stsa"], also_reading={"/f5/mirror"}) == []


def test_a_subscription_matched_only_on_the_subscribers_side_is_named():
    # bal_pf's subscription has matched STSp's publisher, but not the other way round
    missing = unmatched(graph(stsp_out=1), ["stsp", "bal_pf", "stsa"])
    assert missing == ["stsp: /stsp/code has 1 of 2 subscribers"]


def test_the_callers_own_subscriptions_count_and_a_silent_node_is_named():
    missing = unmatched(
        graph(bal_out=1), ["stsp", "bal_pf", "stsa", "f5"], also_reading={"/f5/mirror"}
    )
    assert missing == ["f5: no /diagnostics", "bal_pf: /f5/mirror has 1 of 2 subscribers"]
    # a topic the caller reads twice (its client and its recorder) needs two more
    missing = unmatched(
        graph(bal_out=2), ["stsp", "bal_pf", "stsa"], also_reading=["/f5/mirror"] * 2
    )
    assert missing == ["bal_pf: /f5/mirror has 2 of 3 subscribers"]


def test_an_input_with_no_publishing_node_needs_one_publisher_from_outside():
    d = {"f5": diag(1, publishers__joint_states=0)}
    assert unmatched(d, ["f5"]) == ["f5: /joint_states has 0 of 1 publishers"]
    d["f5"]["publishers/joint_states"] = "1"  # e.g. a bag player
    assert unmatched(d, ["f5"]) == []


def test_a_restarted_node_is_rejoined_only_when_its_neighbours_matched_the_new_process():
    before = graph()
    # new pid, its own counts as before, but STSp still counts only the old (dead) process
    after = graph(bal_pid=9)
    assert not_rejoined(before, after, "bal_pf") == [
        "stsp: /stsp/code has not matched the new bal_pf",
        "stsa: /f5/mirror has not matched the new bal_pf",
    ]
    # the current counts stay at 2 while the old endpoints linger; the totals show the new one
    after = graph(bal_pid=9, stsp_total=3, stsa_total=2)
    assert not_rejoined(before, after, "bal_pf") == []


def test_a_restarted_node_must_be_a_new_process_matched_as_the_old_one_was():
    before = graph()
    assert not_rejoined(before, graph(stsp_total=3, stsa_total=2), "bal_pf") == [
        "bal_pf: no /diagnostics from a new process"
    ]
    assert not_rejoined(
        before, graph(bal_pid=9, bal_out=1, stsp_total=3, stsa_total=2), "bal_pf"
    ) == ["bal_pf: /f5/mirror has 1 of 2 subscribers"]
    assert not_rejoined({}, before, "bal_pf") == ["bal_pf: not in the snapshot taken before"]


def test_our_publisher_is_heard_when_every_subscribing_node_has_matched_it_both_ways():
    d = graph()  # bal_pf and stsa read /stsp/code, STSp publishes it
    assert unheard(d, ["stsp", "bal_pf", "stsa"], {"/stsp/code": 2}) == [
        "bal_pf: /stsp/code has 1 of 2 publishers",
        "stsa: /stsp/code has 1 of 2 publishers",
    ]
    d["bal_pf"]["publishers/stsp/code"] = d["stsa"]["publishers/stsp/code"] = "2"
    assert unheard(d, ["stsp", "bal_pf", "stsa"], {"/stsp/code": 2}) == []
    # our own subscription to the topic is one more subscriber our publisher must reach
    assert unheard(
        d, ["stsp", "bal_pf", "stsa"], {"/stsp/code": 2}, local_readers=["/stsp/code"]
    ) == ["/stsp/code: our publisher has 2 of 3 subscribers"]
