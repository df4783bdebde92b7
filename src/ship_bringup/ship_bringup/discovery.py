"""How far a run's nodes look for each other: `--discovery localhost|subnet|peers:HOST[,HOST...]`.

Mapped onto ROS 2 Jazzy's own variables (the "Improved Dynamic Discovery" design), which
rmw_fastrtps reads when each participant is created:

- localhost: ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST, no ROS_STATIC_PEERS: this machine only
  (the default, and what the tests and CI use).
- subnet: ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET: every participant on the domain that the
  SPDP multicast (239.255.0.1) reaches, in both directions.
- peers:HOST,...: ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST and ROS_STATIC_PEERS=HOST;...: no
  multicast at all, participants on this machine and on the hosts named (by unicast to
  their discovery ports); one side naming the other is enough (the design's table of
  LOCALHOST with static peers against LOCALHOST).

Without --discovery nothing changes: the shell's ROS_AUTOMATIC_DISCOVERY_RANGE, else LOCALHOST
(processes.ros_environment).
"""

from __future__ import annotations

import contextlib
import ipaddress
import os
import re
from collections.abc import Iterator
from dataclasses import dataclass

RANGE_ENV = "ROS_AUTOMATIC_DISCOVERY_RANGE"
PEERS_ENV = "ROS_STATIC_PEERS"
CHOICES = "localhost, subnet or peers:HOST[,HOST...]"
# A host name (RFC 1123 labels) or an IPv4/IPv6 address: what rmw_fastrtps resolves as a peer.
_LABEL = r"[A-Za-z0-9]([A-Za-z0-9-]{0,61}[A-Za-z0-9])?"
_HOST_NAME = re.compile(rf"(?=.{{1,253}}$){_LABEL}(\.{_LABEL})*")


class DiscoveryError(ValueError):
    """A --discovery value that is none of the choices; its text names --discovery."""


@dataclass(frozen=True)
class Discovery:
    """One discovery setting: the range and the static peers it puts in the environment."""

    kind: str  # "localhost", "subnet" or "peers"
    peers: tuple[str, ...] = ()

    @property
    def range(self) -> str:
        return "SUBNET" if self.kind == "subnet" else "LOCALHOST"

    def environment(self) -> dict[str, str | None]:
        """The variables it sets (None: removed, so a shell's ROS_STATIC_PEERS does not widen it)."""
        return {RANGE_ENV: self.range, PEERS_ENV: ";".join(self.peers) if self.peers else None}

    @property
    def option(self) -> str:
        """As given on the command line: `localhost`, `subnet`, `peers:10.0.0.2,10.0.0.3`."""
        return f"peers:{','.join(self.peers)}" if self.kind == "peers" else self.kind

    def describe(self) -> str:
        """For messages: the option and what it sets."""
        text = f"--discovery {self.option}: {RANGE_ENV}={self.range}"
        if self.peers:
            text += f", {PEERS_ENV}={';'.join(self.peers)} (no multicast)"
        return text


LOCALHOST = Discovery("localhost")


def parse_discovery(text: str) -> Discovery:
    """'localhost', 'subnet' or 'peers:HOST[,HOST...]' (case-insensitive kind); DiscoveryError otherwise."""
    value = text.strip()
    kind, sep, rest = value.partition(":")
    kind = kind.lower()
    if not sep and kind in ("localhost", "subnet"):
        return Discovery(kind)
    if kind != "peers":
        raise DiscoveryError(f"--discovery {text}: expected {CHOICES}")
    hosts = tuple(h.strip() for h in rest.split(","))
    if not rest.strip() or any(not h for h in hosts):
        raise DiscoveryError(f"--discovery {text}: peers: needs hosts, comma-separated ({CHOICES})")
    for host in hosts:
        if not _is_host(host):
            raise DiscoveryError(f"--discovery {text}: '{host}' is no host name or IP address")
    return Discovery("peers", hosts)


def _is_host(host: str) -> bool:
    with contextlib.suppress(ValueError):
        ipaddress.ip_address(host)
        return True
    if re.fullmatch(r"[0-9.]+", host):  # all digits and dots but no address: 10.0.0.300
        return False
    return _HOST_NAME.fullmatch(host) is not None


def current() -> str:
    """The discovery the environment gives a node now, for messages: `ROS_AUTOMATIC_DISCOVERY_RANGE=...`."""
    text = f"{RANGE_ENV}={os.environ.get(RANGE_ENV, 'LOCALHOST')}"
    if os.environ.get(PEERS_ENV):
        text += f", {PEERS_ENV}={os.environ[PEERS_ENV]}"
    return text


@contextlib.contextmanager
def applied(discovery: Discovery | None) -> Iterator[None]:
    """Set (and afterwards restore) the discovery variables in this process's environment.

    Process-wide on purpose: every participant of a run reads them as it is created (the
    node processes through processes.ros_environment, the fork server, the runner's own
    /clock listener).  None changes nothing.
    """
    if discovery is None:
        yield
        return
    with environment(discovery.environment()):
        yield


@contextlib.contextmanager
def discovery_off() -> Iterator[None]:
    """No discovery at all (ROS_AUTOMATIC_DISCOVERY_RANGE=OFF): for the nodes a scenario check
    builds in-process, so that on a network they never appear in a run on the same domain."""
    with environment({RANGE_ENV: "OFF", PEERS_ENV: None}):
        yield


@contextlib.contextmanager
def environment(values: dict[str, str | None]) -> Iterator[None]:
    previous = {name: os.environ.get(name) for name in values}
    try:
        for name, value in values.items():
            if value is None:
                os.environ.pop(name, None)
            else:
                os.environ[name] = value
        yield
    finally:
        for name, value in previous.items():
            if value is None:
                os.environ.pop(name, None)
            else:
                os.environ[name] = value
