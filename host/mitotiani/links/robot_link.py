"""One robot link over a pyserial URL: handshake, config, setpoint stream, telemetry, RTT,
loss counters and reconnection.

The link is a state machine advanced by ``poll()`` with the time given by an injected
clock. Two ways to drive it:

- lockstep (simulation, no wall time): the caller calls ``poll()`` whenever it wants the
  link to read what has arrived; reads never block and nothing sleeps. Blocking helpers
  (``connect``, ``configure``) take a ``step`` callable that advances the simulated world.
- threaded (real robots): ``open(threaded=True)`` starts a reader thread that polls with
  short blocking reads; the control loop only calls ``send_setpoint`` and reads state.
"""
from __future__ import annotations

import dataclasses
import queue
import threading
import time
from collections.abc import Callable

import serial

from mitotiani import protocol
from mitotiani.links.config_message import config_field_name
from mitotiani.links.errors import (ConfigRejected, ConfigTimeout, FingerprintMismatch,
                                    HandshakeRefused, HandshakeTimeout, LinkError,
                                    LinkNotReady, PortOpenError, RobotIdMismatch, WrongKey)
from mitotiani.links.frame_auth import TEST_KEY, FrameSigner
from mitotiani.links.ports import close_port, open_port, read_available
from mitotiani.links.settings import LinkSettings
from mitotiani.links.state import LinkState, StateChange
from mitotiani.links.stats import SEQ_MOD, LinkCounters, RttStats, SeqClock

Clock = Callable[[], float]
# Messages only the host sends: seeing one from the robot means an echo or crossed wires.
_HOST_TO_ROBOT = (protocol.Hello, protocol.Setpoint, protocol.Stop, protocol.Config, protocol.Ping)

_HANDSHAKE_DONE = int(protocol.Status.HANDSHAKE_DONE)
_REASON_KEYS = {reason: reason.name.lower() for reason in protocol.Reject}
_Setpoint = protocol.Setpoint
_Telemetry = protocol.Telemetry
_encode, _encode_signed = protocol.encode, protocol.encode_signed
# Looking up an Enum member on its class costs ~0.3 µs on Python 3.11; the per-frame paths
# (poll, send, telemetry) compare against these instead.
_READY, _HANDSHAKING = LinkState.READY, LinkState.HANDSHAKING
_OPENING = (LinkState.CONNECTING, LinkState.LOST, LinkState.RECONNECTING)
# Refusals the robot counts (telemetry rx_bad_mac) with none of our setpoints echoed since,
# before the link takes its replay counter as lost and says hello again: the robot's own
# kFailuresBeforeBackoff (frame_auth.h), after which it checks only between pauses.
REHELLO_BAD_MACS = 4


def _hex(fp: int) -> str:
    return f"0x{fp:08X}"


@dataclasses.dataclass(frozen=True)
class ConfigOutcome:
    accepted: bool
    result: str
    field: str | None


class RobotLink:
    def __init__(self, url: str, name: str | None = None, *, clock: Clock = time.monotonic,
                 settings: LinkSettings | None = None,
                 events: queue.SimpleQueue[StateChange] | None = None,
                 on_state: Callable[[StateChange], None] | None = None,
                 fingerprint: int = protocol.FINGERPRINT, robot_id: int | None = None,
                 opener: Callable[[str, int, float | None], serial.SerialBase] = open_port,
                 key: bytes = TEST_KEY, key_source: str = "the built-in test key"):
        self.url = url
        self.name = name or url
        self.clock = clock
        self.settings = settings or LinkSettings()
        self.events = events if events is not None else queue.SimpleQueue()
        self.on_state = on_state
        self.fingerprint = fingerprint
        self.robot_id = robot_id  # the id the config binds to this name; None: not checked
        self.opener = opener  # (url, baud, read timeout) -> open port; raises PortOpenError
        self._key = bytes(key)  # the robot's MAC key; never logged
        self.key_source = key_source  # where it came from, for error messages
        self._signer: FrameSigner | None = None  # per session, from identity.session
        self._bad_macs = -1                   # telemetry rx_bad_mac last seen (-1: none this session)
        self._bad_macs_base = 0               # ... when our MACs last got through
        self._echoed_base = 0                 # counters.setpoints_echoed then

        self.state = LinkState.CLOSED
        self.last_error: Exception | None = None
        self.identity: protocol.Identity | None = None
        self.robot_fingerprint: int | None = None
        self.telemetry: protocol.Telemetry | None = None
        self.telemetry_time_s: float | None = None
        self.counters = LinkCounters()
        self.rtt = RttStats(self.settings.rtt_window)

        self._port: serial.SerialBase | None = None
        self._decoder = protocol.StreamDecoder()
        self._rejected_before: dict[str, int] = {}
        self._rejected_total = -1             # decoder rejects already in counters.rejected
        self._seq = 0
        self._setpoint_sent = SeqClock(self.settings.rtt_max_age_s)
        self._pings: dict[int, float] = {}
        self._ping_token = 0
        self._next_ping_s = 0.0
        self._last_echo: int | None = None
        self._last_rx_seq: int | None = None
        self._last_rx_s = 0.0
        self._last_byte_s = 0.0
        self._streaming = False               # telemetry seen since ready: the quiet check is armed
        self._hello_deadline_s = 0.0
        self._hello_tries = 0
        self._ever_ready = False
        self._dropped = False                 # went ready -> lost and not back yet
        self._backoff_s = self.settings.backoff_initial_s
        self._next_attempt_s = 0.0
        self._write_error: Exception | None = None
        self._config: protocol.Config | None = None
        self._config_reply: protocol.ConfigReply | None = None
        self._config_tries = 0
        self._config_deadline_s = 0.0
        self._config_given_up = False

        self._lock = threading.RLock()        # state, port swap and writes
        self._changed = threading.Condition(self._lock)
        self._thread: threading.Thread | None = None
        self._stop_thread = threading.Event()

    # ------------------------------------------------------------------ driving
    @property
    def port(self) -> serial.SerialBase | None:
        """The open byte stream (None while disconnected); for diagnostics and tests."""
        return self._port

    @property
    def has_connected(self) -> bool:
        """Ready at least once since open(): later drops are the reconnection's business."""
        return self._ever_ready

    @property
    def threaded(self) -> bool:
        return self._thread is not None

    def open(self, threaded: bool = False) -> None:
        """Start connecting; the next poll (or the reader thread) opens the port."""
        with self._lock:
            if self.state not in (LinkState.CLOSED, LinkState.FAILED):
                return
            self._ever_ready = False
            self._dropped = False
            self.last_error = None
            self._next_attempt_s = self.clock()
            self._set_state(LinkState.CONNECTING, "opening")
        if threaded and self._thread is None:
            self._stop_thread.clear()
            self._thread = threading.Thread(target=self._run, name=f"link-{self.name}", daemon=True)
            self._thread.start()

    def poll(self) -> int:
        """Lockstep mode: read what has arrived, advance timers; never blocks. Frames decoded."""
        if self._thread is not None:
            raise RuntimeError(f"link {self.name}: poll() is for lockstep mode; this link has a reader thread")
        if self.state is _READY and self._write_error is None:   # streaming: the usual poll
            return self._poll_ready()
        return self._step(blocking=False)

    def refuse(self, error: LinkError) -> None:
        """Fail the link before (or instead of) connecting, e.g. a port another robot has."""
        with self._lock:
            self._fail(str(error), error, retry=False)

    def close(self) -> None:
        """Stop the robot if we can, stop the reader thread, close the port."""
        if self.state == LinkState.READY:
            self.stop()
        if self._thread is not None:
            self._stop_thread.set()
            self._thread.join()
            self._thread = None
        with self._lock:
            self._close_port()
            self._set_state(LinkState.CLOSED, "closed by the host")

    def wait_for(self, predicate: Callable[[], bool], timeout_s: float,
                 step: Callable[[], object] | None = None) -> bool:
        """Wait until ``predicate()`` holds or ``timeout_s`` passes on the link's clock.

        Threaded: waits on the reader thread. Lockstep: polls, then calls ``step`` (which
        advances simulated time) between polls. Without either, polls every millisecond.
        """
        deadline = self.clock() + timeout_s
        while True:
            if self._thread is None:
                self.poll()
            with self._changed:
                if predicate():
                    return True
                if self.clock() >= deadline:
                    return False
                if self._thread is not None:
                    self._changed.wait(timeout=self.settings.read_block_s)
                    continue
            if step is not None:
                step()
            else:
                time.sleep(0.001)  # real-time, no thread: nothing else moves the clock

    def connect(self, step: Callable[[], object] | None = None, threaded: bool = False,
                timeout_s: float | None = None) -> protocol.Identity:
        """Open and handshake; raises the reason when the link does not become ready."""
        self.open(threaded=threaded)
        timeout_s = timeout_s if timeout_s is not None else self.settings.connect_budget_s
        self.wait_for(lambda: self.state in (LinkState.READY, LinkState.FAILED), timeout_s, step)
        if self.state == LinkState.READY:
            return self.identity
        if self.last_error is not None:
            raise self.last_error
        raise HandshakeTimeout(f"robot {self.name} at {self.url}: not ready after {timeout_s:.1f} s "
                               f"(state {self.state})")

    # ------------------------------------------------------------------ sending
    def send_setpoint(self, left_rad_s: float, right_rad_s: float) -> int | None:
        """Stream one wheel-speed setpoint; never waits. Returns its seq, or None when not ready."""
        msg = _Setpoint(float(left_rad_s), float(right_rad_s))
        with self._lock:
            if self.state is not _READY:
                self.counters.setpoints_not_ready += 1
                return None
            seq, frame = self._frame(msg)  # EncodeError (a ValueError) names the field
            self._setpoint_sent.sent(seq, self.clock())
            if self._write(frame):
                self.counters.setpoints_sent += 1
                return seq
            return None

    def stop(self) -> bool:
        """Motors off now (best effort: the robot's watchdog stops it anyway)."""
        with self._lock:
            if self._port is None:
                return False
            return self._write(self._frame(protocol.Stop())[1])

    def ping(self) -> int | None:
        with self._lock:
            if self.state != LinkState.READY:
                return None
            self._ping_token = (self._ping_token + 1) & 0xFFFFFFFF
            token = self._ping_token
            self._pings[token] = self.clock()
            if len(self._pings) > 64:  # unanswered pings: keep the newest only
                for old in sorted(self._pings)[:-64]:
                    del self._pings[old]
            if self._write(self._frame(protocol.Ping(token=token))[1]):
                self.counters.pings_sent += 1
            return token

    def request_config(self, config: protocol.Config) -> None:
        """Send a config (also re-sent after every reconnect); the reply arrives via poll."""
        with self._lock:
            if self.state != LinkState.READY:
                raise LinkNotReady(f"robot {self.name} at {self.url}: cannot send config while {self.state}")
            protocol.encode(config, seq=0)  # validates before we keep it
            self._config = config
            self._start_config(self.clock())

    @property
    def config_given_up(self) -> bool:
        """Every config try went unanswered (last_error says so); a reconnect tries again."""
        return self._config_given_up

    @property
    def config_outcome(self) -> ConfigOutcome | None:
        reply = self._config_reply
        if reply is None:
            return None
        try:
            name = protocol.ConfigResult(int(reply.result)).name.lower()
        except ValueError:  # a newer firmware's verdict: refused, whatever it means
            name = f"unknown verdict {int(reply.result)}"
        accepted = name == "accepted"
        return ConfigOutcome(accepted, name, None if accepted else config_field_name(int(reply.field_index)))

    def configure(self, config: protocol.Config, step: Callable[[], object] | None = None,
                  timeout_s: float | None = None) -> None:
        """Send a config and wait for config_reply; raise ConfigRejected naming the field."""
        self.request_config(config)
        timeout_s = timeout_s if timeout_s is not None else self.settings.config_budget_s
        if not self.wait_for(lambda: self._config_reply is not None or self._config_given_up,
                             timeout_s, step):
            raise ConfigTimeout(f"robot {self.name} at {self.url}: no config_reply within {timeout_s:.1f} s")
        if self._config_reply is None:
            raise self.last_error
        outcome = self.config_outcome
        if outcome.result == "bad_mac":
            raise self._wrong_key()
        if not outcome.accepted:
            value = getattr(config, outcome.field, "?")
            raise ConfigRejected(
                f"robot {self.name} rejected config field '{outcome.field}' = {value!r} "
                f"({outcome.result}); its previous configuration is kept", outcome.field, outcome.result)

    # ------------------------------------------------------------------ internals
    def _frame(self, msg) -> tuple[int, bytes]:
        """The one place outgoing frames are built: seq, then the MAC of an authenticated
        message under this session's key (links/frame_auth.py), then the wire bytes."""
        seq = self._next_seq()
        if msg.AUTHENTICATED and self._signer is not None:
            return seq, _encode_signed(msg, seq, self._signer.mac)   # FrameSigner.encode's
        return seq, _encode(msg, seq)

    def _next_seq(self) -> int:
        seq = self._seq
        self._seq = (seq + 1) % SEQ_MOD
        return seq

    def _write(self, frame: bytes) -> bool:
        port = self._port
        if port is None:
            return False
        try:
            written = port.write(frame)
        except (serial.SerialException, OSError) as exc:
            self.counters.tx_errors += 1
            self._write_error = exc    # the state machine turns this into a drop
            return False
        if written is not None and written != len(frame):
            self.counters.tx_errors += 1
            return False
        return True

    def _set_state(self, new: LinkState, reason: str, error: Exception | None = None) -> None:
        old = self.state
        if new == old:
            return
        self.state = new
        change = StateChange(self.name, old, new, self.clock(), reason, error)
        self.events.put(change)
        if self.on_state is not None:
            self.on_state(change)
        self._changed.notify_all()

    def _close_port(self) -> None:
        port, self._port = self._port, None
        if port is not None:
            close_port(port)

    def _fail(self, reason: str, error: Exception, retry: bool) -> None:
        """A connection attempt or a ready link failed; retry with backoff or give up."""
        self.last_error = error
        self._close_port()
        now = self.clock()
        if not retry:
            self._set_state(LinkState.FAILED, reason, error)
            return
        if self.state == LinkState.READY:
            self.counters.drops += 1
            self._dropped = True
        self._next_attempt_s = now + self._backoff_s
        self._backoff_s = min(self._backoff_s * 2.0, self.settings.backoff_max_s)
        if self.state in (LinkState.READY, LinkState.HANDSHAKING):
            self._set_state(LinkState.LOST, reason, error)
        self._changed.notify_all()

    def _went_silent(self, now: float, err: LinkError) -> None:
        """A ready robot went quiet: lost for the run loop at once. The port may be fine (a
        radio fade, not a vanished device), so it is kept: stop the robot, and at the next
        poll say hello again on it; only when the hellos go unanswered is the port closed
        and reopened with backoff."""
        self.last_error = err
        self.counters.drops += 1
        self._dropped = True
        self._next_attempt_s = now
        self._set_state(LinkState.LOST, str(err), err)
        self.stop()

    def _hello_on_open_port(self) -> None:
        """Under the lock, reconnecting with the port kept through a silence."""
        self._hello_tries = 0
        self._set_state(LinkState.HANDSHAKING, "hello sent on the open port")
        self._send_hello(self.clock())

    def _open_due(self, now: float) -> bool:
        """Under the lock: is a connection attempt due? Marks a lost link as reconnecting."""
        if self.state not in _OPENING:
            return False
        if now < self._next_attempt_s:
            return False
        if self.state == LinkState.LOST:
            self._set_state(LinkState.RECONNECTING, f"retrying to open {self.url}" if self._port is None
                            else "handshaking again on the open port")
        return True

    def _try_open(self) -> None:
        # Not under the lock: opening an rfcomm port waits for the radio connection
        # (seconds), and the control loop must still be able to call send_setpoint.
        timeout = self.settings.read_block_s if self._thread is not None else 0
        try:
            port = self.opener(self.url, self.settings.baud, timeout)
        except PortOpenError as exc:
            with self._lock:
                if self.state in (LinkState.CONNECTING, LinkState.RECONNECTING):
                    self._fail(str(exc), exc, retry=self._ever_ready)
            return
        with self._lock:
            if self.state not in (LinkState.CONNECTING, LinkState.RECONNECTING):
                close_port(port)  # closed by the host meanwhile
                return
            self._port = port
            self._decoder_reset()
            self._write_error = None
            self._last_rx_seq = None
            self._last_echo = None
            self._hello_tries = 0
            self._set_state(LinkState.HANDSHAKING, "port open, hello sent")
            self._send_hello(self.clock())

    def _decoder_reset(self) -> None:
        for reason, n in self._decoder.rejected.items():
            key = _REASON_KEYS[reason]
            self._rejected_before[key] = self._rejected_before.get(key, 0) + n
        self._decoder = protocol.StreamDecoder()
        self._rejected_total = -1

    def _send_hello(self, now: float) -> None:
        self._hello_tries += 1
        self._hello_deadline_s = now + self.settings.retry_wait_s(self.settings.handshake_timeout_s,
                                                                  self._hello_tries)
        self._signer = None  # the identity reply starts a new session
        self._write(self._frame(protocol.Hello(fingerprint=self.fingerprint))[1])

    def _start_config(self, now: float) -> None:
        self._config_reply = None
        self._config_tries = 0
        self._config_given_up = False
        self._send_config(now)

    def _send_config(self, now: float) -> None:
        self._config_tries += 1
        self._config_deadline_s = now + self.settings.retry_wait_s(self.settings.config_timeout_s,
                                                                   self._config_tries)
        self._write(self._frame(self._config)[1])

    def _config_unanswered(self, now: float) -> None:
        """The config or its reply was lost: send it again, or give up naming the robot."""
        s = self.settings
        if self._config_tries < s.config_tries:
            self._send_config(now)
            return
        self._config_given_up = True
        self.last_error = ConfigTimeout(
            f"robot {self.name} at {self.url} did not answer config: {s.config_tries} tries over "
            f"{s.retry_budget_s(s.config_timeout_s, s.config_tries):.1f} s; the link answers "
            f"hello, so check its radio for loss (mitotiani robots --port {self.url})")

    def _run(self) -> None:
        while not self._stop_thread.is_set():
            with self._lock:
                idle = self._port is None
            if idle:
                self._step(blocking=False)
                self._stop_thread.wait(self.settings.read_block_s)
            else:
                self._step(blocking=True)

    def _step(self, blocking: bool) -> int:
        with self._lock:
            open_now = self.state in _OPENING and self._open_due(self.clock())
            if open_now and self._port is not None:   # kept through a silence
                self._hello_on_open_port()
                open_now = False
            if not open_now:          # the usual step: one hold of the lock up to the read
                port = self._port_after_write_error()
        if open_now:
            self._try_open()
            with self._lock:
                port = self._port_after_write_error()
        if port is None:
            return 0
        try:
            data = read_available(port, blocking)
        except (serial.SerialException, OSError, AttributeError, TypeError) as exc:
            # AttributeError/TypeError: pyserial's socket handler after the peer vanished
            with self._lock:
                if self._port is port:
                    self._fail(f"read failed on {self.url}: {exc}", exc, retry=self._ever_ready)
            return 0
        now = self.clock()
        with self._lock:
            if self._port is not port:
                return 0
            frames = self._take(data, now)
            if frames and self._thread is not None:  # only threaded waiters sleep on it
                self._changed.notify_all()
        return len(frames)

    def _poll_ready(self) -> int:
        """_step(blocking=False) of a ready link with no failed write, in one hold of the lock:
        nothing to open, and no reader thread to wake (lockstep has none)."""
        with self._lock:
            port = self._port
            if port is None or self.state is not _READY:
                return self._step(blocking=False)
            try:
                data = read_available(port, False)
            except (serial.SerialException, OSError, AttributeError, TypeError) as exc:
                self._fail(f"read failed on {self.url}: {exc}", exc, retry=self._ever_ready)
                return 0
            return len(self._take(data, now=self.clock()))

    def _take(self, data: bytes, now: float) -> list:
        """Under the lock: the bytes read at `now` decoded and handled, then the timers."""
        frames = []
        if data:
            self._last_byte_s = now
            frames = self._decoder.feed(data)
        for frame in frames:
            self._handle(frame.seq, frame.msg, now)
        if data or self._rejected_total < 0:   # no bytes, no new rejects
            self._update_rejected()
        self._check_timers(now)
        return frames

    def _port_after_write_error(self) -> serial.SerialBase | None:
        """Under the lock: a failed write is a drop (the port is closed); the port after it."""
        if self._write_error is not None and self._port is not None:
            err, self._write_error = self._write_error, None
            self._fail(f"write failed on {self.url}: {err}", err, retry=self._ever_ready)
        return self._port

    def _update_rejected(self) -> None:
        rejected = self._decoder.rejected
        total = sum(rejected.values())
        if total == self._rejected_total:   # counts only grow: nothing new
            return
        self._rejected_total = total
        merged = dict(self._rejected_before)
        for reason, n in rejected.items():
            key = _REASON_KEYS[reason]
            merged[key] = merged.get(key, 0) + n
        self.counters.rejected = merged

    def _check_timers(self, now: float) -> None:
        s = self.settings
        if self.state == _HANDSHAKING and now >= self._hello_deadline_s:
            if self._hello_tries < s.handshake_tries:
                self._send_hello(now)
            else:
                err = HandshakeTimeout(
                    f"robot {self.name} at {self.url} did not answer hello: {s.handshake_tries} "
                    f"tries over {s.retry_budget_s(s.handshake_timeout_s, s.handshake_tries):.1f} s: "
                    f"is it powered, "
                    f"is the baud rate {s.baud}, is the Mitotiani firmware flashed (mitotiani flash)?")
                self._fail(str(err), err, retry=self._ever_ready)
        elif self.state == _READY:
            quiet = s.quiet_timeout_s
            if self._streaming and quiet is not None and now - self._last_byte_s > quiet:
                self._went_silent(now, LinkError(
                    f"robot {self.name} at {self.url}: no byte for {now - self._last_byte_s:.2f} s "
                    f"while telemetry was flowing: radio link down; the robot's watchdog stops it"))
            elif now - self._last_rx_s > s.silence_timeout_s:
                self._went_silent(now, LinkError(
                    f"robot {self.name} at {self.url}: no frame for {now - self._last_rx_s:.2f} s "
                    f"(bytes that fail their check do not count)"))
            elif now >= self._next_ping_s:
                self._next_ping_s = now + s.ping_interval_s
                self.ping()
            if self._config_reply is None and self._config is not None and not self._config_given_up \
                    and now >= self._config_deadline_s and self.state == LinkState.READY:
                self._config_unanswered(now)

    def _handle(self, seq: int, msg: object, now: float) -> None:
        # most frames: one identity test, not the isinstance chain
        telemetry = msg.__class__ is _Telemetry or isinstance(msg, _Telemetry)
        if not telemetry and isinstance(msg, _HOST_TO_ROBOT):
            self.counters.unexpected_messages += 1
            return
        last = self._last_rx_seq
        if last is not None:
            gap = (seq - last - 1) % SEQ_MOD
            if gap < SEQ_MOD // 2:  # a larger jump is a reorder or a reset, not a loss
                self.counters.rx_frames_missing += gap
        self._last_rx_seq = seq
        self._last_rx_s = now
        if telemetry:
            self._on_telemetry(msg, now)
        elif isinstance(msg, protocol.Identity):
            self._on_identity(msg, now)
        elif isinstance(msg, protocol.Pong):
            t0 = self._pings.pop(int(msg.token), None)
            if t0 is not None:
                self.counters.pongs_received += 1
                self.rtt.ping.append(now - t0)
        elif isinstance(msg, protocol.ConfigReply):
            self._config_reply = msg
            outcome = self.config_outcome
            if outcome.result == "bad_mac":
                self.last_error = self._wrong_key()
            elif not outcome.accepted:
                self.last_error = ConfigRejected(
                    f"robot {self.name} rejected config field '{outcome.field}' ({outcome.result})",
                    outcome.field, outcome.result)

    def _on_identity(self, ident: protocol.Identity, now: float) -> None:
        if self.state != LinkState.HANDSHAKING:
            # The answer to a retried hello: the robot started a new session for it, and the
            # last identity names the session it checks MACs in now. Sign for that one and
            # give it the config again (the one sent meanwhile failed its MAC).
            if (self.state == _READY and ident.accepted and self._signer is not None
                    and int(ident.session) != self._signer.session):
                self._new_session(ident)
                if self._config is not None:
                    self._start_config(now)
            return
        self.robot_fingerprint = int(ident.fingerprint)
        if self.robot_fingerprint != self.fingerprint or ident.protocol_version != protocol.PROTOCOL_VERSION:
            err = FingerprintMismatch(
                f"robot {self.name} at {self.url} (robot id {ident.robot_id}, firmware "
                f"{ident.fw_major}.{ident.fw_minor}.{ident.fw_patch}) speaks protocol "
                f"v{ident.protocol_version} schema {_hex(self.robot_fingerprint)} but this host speaks "
                f"v{protocol.PROTOCOL_VERSION} schema {_hex(self.fingerprint)}: "
                f"reflash the robot with firmware built from this version (mitotiani flash)",
                self.fingerprint, self.robot_fingerprint)
            self._fail(str(err), err, retry=False)
            return
        if not ident.accepted:
            err = HandshakeRefused(f"robot {self.name} at {self.url} refused the session "
                                   f"(identity.accepted = 0) although the fingerprints match")
            self._fail(str(err), err, retry=False)
            return
        if self.robot_id is not None and int(ident.robot_id) != self.robot_id:
            # Another robot answers on this port (swapped ports, a rebound rfcomm): never drive it.
            err = RobotIdMismatch(
                f"robot {self.name} at {self.url} answered as robot id {ident.robot_id}, but the "
                f"config binds {self.name} to id {self.robot_id} (its marker_id): fix the port of "
                f"{self.name} in the config, or flash this robot with its id "
                f"(mitotiani flash --robot-id {self.robot_id})", self.robot_id, int(ident.robot_id))
            self._fail(str(err), err, retry=False)
            return
        self.identity = ident
        self._new_session(ident)
        self._streaming = False
        if self._dropped:
            self.counters.reconnects += 1
            self._dropped = False
        self._ever_ready = True
        self._backoff_s = self.settings.backoff_initial_s
        self._next_ping_s = now
        self.last_error = None
        self._set_state(LinkState.READY, f"robot id {ident.robot_id}, firmware "
                                         f"{ident.fw_major}.{ident.fw_minor}.{ident.fw_patch}")
        if self._config is not None:  # the robot may have reset: give it its config again
            self._start_config(now)

    def _new_session(self, ident: protocol.Identity) -> None:
        self._signer = FrameSigner(self._key, self.fingerprint, int(ident.robot_id), int(ident.session))
        self._bad_macs = -1

    def _bad_macs_changed(self, bad: int, now: float) -> None:
        """rx_bad_mac moved. Refusals while our setpoints still get through are someone
        else's; refusals with none echoed since mean the robot no longer takes our MACs:
        after more than 256 lost frames its replay counter is off by 256 (a new hello
        starts a new session), or, if it never took one, the key is not its key."""
        previous, self._bad_macs = self._bad_macs, bad
        echoed = self.counters.setpoints_echoed
        if previous < 0 or bad < previous or echoed != self._echoed_base:
            self._bad_macs_base = previous if 0 <= previous <= bad else bad
            self._echoed_base = echoed
            return
        if self.state != _READY or bad - self._bad_macs_base < REHELLO_BAD_MACS:
            return
        outcome = self.config_outcome
        if echoed == 0 and not (outcome is not None and outcome.accepted):
            err = self._wrong_key()
            self._fail(str(err), err, retry=False)
            return
        self._hello_tries = 0
        self._set_state(LinkState.HANDSHAKING, f"the robot refused {bad - self._bad_macs_base} MACs "
                        f"(rx_bad_mac {bad}) with no setpoint taken since: replay counter lost, "
                        f"new session")
        self._send_hello(now)

    def _wrong_key(self) -> WrongKey:
        robot = f"id {self.identity.robot_id}" if self.identity is not None else "id unknown"
        return WrongKey(f"robot {self.name} ({robot}) at {self.url} refuses our MAC: the key from "
                        f"{self.key_source} is not this robot's key (write it with mitotiani flash, "
                        f"or give the robot's own key)", self.name, self.key_source)

    def _on_telemetry(self, tm: protocol.Telemetry, now: float) -> None:
        prev = self.telemetry
        self.telemetry = tm
        self.telemetry_time_s = now
        self._streaming = True
        self.counters.telemetry_received += 1
        echo = int(tm.last_setpoint_seq)
        if echo != self._last_echo:
            self._last_echo = echo
            rtt = self._setpoint_sent.rtt(echo, now)
            if rtt is not None:
                self.counters.setpoints_echoed += 1
                self.rtt.echo.append(rtt)
        if tm.rx_bad_mac != self._bad_macs:
            self._bad_macs_changed(int(tm.rx_bad_mac), now)
        reset = prev is not None and int(tm.uptime_ms) < int(prev.uptime_ms)
        lost_handshake = not int(tm.status) & _HANDSHAKE_DONE
        if self.state == _READY and (reset or lost_handshake):
            # The robot rebooted behind a live radio link: it needs hello (and config) again.
            self.counters.robot_resets += 1
            self._setpoint_sent.clear()
            self._hello_tries = 0
            self._set_state(LinkState.HANDSHAKING, "robot reset (uptime went back or handshake flag cleared)")
            self._send_hello(now)
