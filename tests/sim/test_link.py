"""The byte link: baud limit, latency, order, losses, determinism."""
import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from mitotiani_sim.link import Link, LinkConfig

NO_LATENCY = dict(latency_min_s=0.0, latency_max_s=0.0)


@settings(max_examples=40, deadline=None)
@given(n=st.integers(1, 500), t=st.floats(0, 0.2), baud=st.sampled_from([9600, 38400, 115200]))
def test_bytes_arrive_at_the_baud_rate(n, t, baud):
    ch = Link(LinkConfig(baud=baud, **NO_LATENCY)).to_robot
    ch.send(bytes(n), 0.0)
    got = len(ch.receive(t))
    # byte k (1-based) has left the UART after k * 10 bits
    assert got == min(n, int(np.floor(t * baud / 10 + 1e-9)))


def test_latency_is_within_its_bounds_and_writes_queue_behind_each_other():
    cfg = LinkConfig(baud=38400, latency_min_s=0.025, latency_max_s=0.040)
    ch = Link(cfg, seed=3).to_host
    bt = cfg.byte_time_s
    firsts = []
    for k in range(200):
        ch.send(b"x", k * 0.1)
        firsts.append(ch.next_arrival() - k * 0.1 - bt)
        assert ch.receive(k * 0.1 + bt + 0.041) == b"x"
    assert 0.025 <= min(firsts) and max(firsts) <= 0.040
    assert max(firsts) - min(firsts) > 0.01            # it does jitter
    # A long write delays the next one by its serialisation time.
    ch.send(bytes(100), 100.0)
    assert ch.backlog_s(100.0) == pytest.approx(100 * bt)


writes = st.lists(st.tuples(st.floats(0, 0.05), st.binary(min_size=1, max_size=40)), min_size=1, max_size=30)


@settings(max_examples=40, deadline=None)
@given(writes=writes, reads=st.lists(st.floats(0, 2.0), max_size=20), seed=st.integers(0, 2**32 - 1))
def test_lossless_link_delivers_every_byte_once_in_order(writes, reads, seed):
    ch = Link(LinkConfig(), seed=seed).to_robot
    t, sent = 0.0, b""
    for gap, data in writes:
        t += gap
        ch.send(data, t)
        sent += data
    got = b"".join(ch.receive(r) for r in sorted(reads)) + ch.receive(t + 10.0)
    assert got == sent


def test_outage_loses_exactly_the_bytes_sent_while_down():
    cfg = LinkConfig(outages=((1.0, 2.0),), **NO_LATENCY)
    ch = Link(cfg).to_robot
    for k in range(30):                    # one byte every 0.1 s
        ch.send(bytes([k]), k * 0.1)
    got = ch.receive(10.0)
    lost = {k for k in range(30) if 1.0 <= k * 0.1 + cfg.byte_time_s < 2.0}
    assert list(got) == [k for k in range(30) if k not in lost]
    assert ch.stats.lost_in_outage == len(lost) == 10


def test_drops_and_corruption_are_counted_and_repeatable():
    cfg = LinkConfig(drop_prob=0.1, corrupt_prob=0.05)
    data = bytes(range(256)) * 40

    def run(seed):
        ch = Link(cfg, seed=seed).to_host
        for k in range(0, len(data), 64):
            ch.send(data[k:k + 64], k * 1e-3)
        return ch.receive(1e3), ch.stats

    got, stats = run(7)
    again, _ = run(7)
    other, _ = run(8)
    assert got == again and got != other
    assert stats.sent == len(data) and stats.delivered == len(got)
    assert len(got) == len(data) - stats.dropped
    assert 0.08 < stats.dropped / len(data) < 0.12
    assert 0.03 < stats.corrupted / len(got) < 0.07


def test_corruption_flips_single_bits():
    ch = Link(LinkConfig(corrupt_prob=0.5, **NO_LATENCY), seed=1).to_robot
    sent = bytes(1000)
    ch.send(sent, 0.0)
    got = np.frombuffer(ch.receive(1.0), dtype=np.uint8)
    flipped = got[got != 0]
    assert len(flipped) == ch.stats.corrupted > 0
    assert all(bin(int(b)).count("1") == 1 for b in flipped)


@pytest.mark.parametrize("kwargs, word", [
    (dict(baud=0), "baud"), (dict(drop_prob=1.5), "drop_prob"),
    (dict(latency_min_s=0.05, latency_max_s=0.01), "latency"),
    (dict(outages=((2.0, 1.0),)), "outage")])
def test_bad_link_configs_are_refused_by_name(kwargs, word):
    with pytest.raises(ValueError, match=word):
        LinkConfig(**kwargs)


@settings(max_examples=10, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), writes=st.integers(1, 700))
def test_lossless_latencies_are_the_generators_draws_in_order(seed, writes):
    """Latencies drawn in blocks are still one uniform draw per write, in order: a seed's
    run is the same as with one draw per write (and across block refills)."""
    cfg = LinkConfig(latency_min_s=0.025, latency_max_s=0.040)
    link = Link(cfg, seed=seed)
    ch = link.to_host
    ref = np.random.default_rng(np.random.SeedSequence(seed).spawn(2)[1])
    bt = cfg.byte_time_s
    for k in range(writes):
        ch.send(b"x", k * 0.1)                      # 0.1 s apart: no write waits for another
        expected = ref.uniform(cfg.latency_min_s, cfg.latency_max_s)
        assert ch.next_arrival() == k * 0.1 + bt + expected
        assert ch.receive(k * 0.1 + 0.05) == b"x"


@settings(max_examples=5, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(1, 4))
def test_adding_a_robot_keeps_every_other_robots_link_draws(seed, n):
    """Each robot's link draws from its own generator (the world's seed, spawned per
    robot): a world with one more robot gives the others the same latencies."""
    from mitotiani_sim.world import World

    def arrivals(count):
        poses = np.c_[np.arange(count), np.zeros((count, 2))]
        with World(poses, seed=seed) as world:
            out = []
            for lk in world.links[:n]:
                for ch in (lk.to_robot, lk.to_host):
                    for k in range(20):
                        ch.send(b"x", k * 0.1)
                        out.append(ch.next_arrival())
                        ch.receive(k * 0.1 + 0.05)
            return out
    assert arrivals(n) == arrivals(n + 1)


def _entries(ch):
    return [(b, bt, f, None if i is None else i.tolist(), d) for b, bt, f, i, d in ch._queue]


@settings(max_examples=150, deadline=None)
@given(events=st.lists(st.tuples(st.booleans(), st.floats(0, 0.03), st.binary(min_size=0, max_size=60)),
                       min_size=1, max_size=60),
       lossy=st.sampled_from([{}, {"drop_prob": 0.2}, {"outages": ((0.05, 0.1),)}, {"corrupt_prob": 0.1}]),
       baud=st.sampled_from([9600, 38400, 115200]), seed=st.integers(0, 2**32 - 1))
def test_receive_shortcuts_give_the_general_loops_bytes(events, lossy, baud, seed):
    """receive()'s inlined usual case and _receive_queued (the loop that handles every
    case) deliver the same bytes at the same times and leave the same state, whatever the
    writes' sizes and times, the reads' times and the losses."""
    cfg = LinkConfig(baud=baud, **lossy)
    fast, loop = Link(cfg, seed=seed).to_robot, Link(cfg, seed=seed).to_robot
    t = 0.0
    for write, gap, data in events:
        t += gap
        if write:
            fast.send(data, t)
            loop.send(data, t)
        elif loop.next_arrival_s <= t:      # as the world and the ports call it
            assert fast.receive(t) == loop._receive_queued(t)
        else:
            assert fast.receive(t) == b""
        assert fast.next_arrival_s == loop.next_arrival_s and fast.stats == loop.stats
        assert _entries(fast) == _entries(loop)
    assert fast.receive(t + 60.0) == loop._receive_queued(t + 60.0)
    assert fast.stats == loop.stats and fast.next_arrival_s == loop.next_arrival_s == float("inf")
