"""Which robot answers on which serial port: `mitotiani robots --scan`.

The ports come from pyserial's `list_ports` (device, description, hwid); each one gets the
links' own handshake (`RobotLink.connect`: hello, then identity) with a time limit, all
ports at once so that a slow radio connection does not hold up the others.
"""
from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass

from serial.tools import list_ports

from mitotiani.links.errors import HandshakeTimeout, LinkError
from mitotiani.links.robot_link import RobotLink
from mitotiani.links.settings import LinkSettings


@dataclass(frozen=True)
class PortAnswer:
    device: str
    description: str
    hwid: str
    robot_id: int | None = None
    firmware: str | None = None
    problem: str | None = None      # why no robot id: silence or the link's error

    @property
    def answer(self) -> str:
        if self.robot_id is not None:
            return f"robot id {self.robot_id} (firmware {self.firmware})"
        return self.problem or "no answer"


@dataclass(frozen=True)
class PortToScan:
    device: str
    description: str = "n/a"
    hwid: str = "n/a"


def serial_ports() -> list[PortToScan]:
    """The machine's serial ports as pyserial lists them, sorted by device."""
    return [PortToScan(p.device, p.description, p.hwid)
            for p in sorted(list_ports.comports(), key=lambda p: p.device)]


def identify(port: PortToScan, timeout_s: float, settings: LinkSettings) -> PortAnswer:
    link = RobotLink(port.device, settings=settings)
    try:
        ident = link.connect(timeout_s=timeout_s)
    except HandshakeTimeout:
        return PortAnswer(port.device, port.description, port.hwid,
                          problem=f"no answer to hello within {timeout_s:g} s")
    except LinkError as exc:     # cannot open, wrong firmware, refused: say which
        return PortAnswer(port.device, port.description, port.hwid, problem=str(exc))
    finally:
        link.close()
    return PortAnswer(port.device, port.description, port.hwid, int(ident.robot_id),
                      f"{ident.fw_major}.{ident.fw_minor}.{ident.fw_patch}")


def scan(ports: list[PortToScan], timeout_s: float, settings: LinkSettings) -> list[PortAnswer]:
    if not ports:
        return []
    with ThreadPoolExecutor(max_workers=min(16, len(ports))) as pool:
        return list(pool.map(lambda p: identify(p, timeout_s, settings), ports))


def format_scan(answers: list[PortAnswer]) -> str:
    if not answers:
        return "no serial ports found (pair and bind a robot: docs/links.md)"
    cols = ("device", "description", "hwid", "answer")   # the answer may be a long error
    rows = [{"device": a.device, "answer": a.answer, "description": a.description,
             "hwid": a.hwid} for a in answers]
    widths = {c: max([len(c)] + [len(r[c]) for r in rows]) for c in cols}
    lines = ["  ".join(c.ljust(widths[c]) for c in cols)]
    lines += ["  ".join(r[c].ljust(widths[c]) for c in cols) for r in rows]
    return "\n".join(line.rstrip() for line in lines)
