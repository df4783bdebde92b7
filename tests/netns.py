"""Linux network namespaces as hosts: three of them (A, B, C) on one bridge, for the tests across machines.

Each host is a network namespace with its own interfaces, addresses, routes and ports:
`lo` up, `eth0` (one end of a veth pair whose other end is a port of a bridge in a fourth,
switch namespace), an address 10.213.N.1/.2/.3/24 with N of this test run, and a route for
224.0.0.0/4 on eth0 (DDS's participant discovery is multicast, SPDP on 239.255.0.1).
Nothing is added to the machine's own network namespace.

Processes in the namespaces share the machine's filesystem, /tmp and /dev/shm, but Fast
DDS does not take them for one host: measured, a 20 kB message from A to B crossed B's eth0
with the default transports (shared memory included) as with UDPv4 alone; and a link taken
down stops a run (tests/test_machines.py), which data over shared memory would not.

Multicast off (Host.multicast_off): net.ipv4.igmp_max_memberships = 0 in the namespace, so
no socket in it can join a group and no SPDP multicast reaches it (measured: SUBNET
discovery between two such hosts finds nothing; static peers still do).  Removing the
224.0.0.0/4 route is not enough: Fast DDS sends on the interface itself.

Namespaces are named ship25-<pid>-<host>; a fixture always removes its own (every process
left in one is killed first), also on a failure or Ctrl-C, and at exit of the test process
if a finalizer did not run.  Namespaces of a test process that is gone (kill -9) are removed
by the next one.  Where namespaces cannot be made (not root, no `ip`, `ip netns add`
refused) the fixture skips, saying why.
"""

from __future__ import annotations

import atexit
import contextlib
import os
import re
import shutil
import signal
import subprocess
import time
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field

PREFIX = "ship25"
HOSTS = ("a", "b", "c")
SUBNET_BASE = "10.213"
_LIVE: set[str] = set()  # namespaces this process created and has not removed yet


class NetnsUnavailableError(RuntimeError):
    """Namespaces cannot be made here; the text says why (the fixture skips with it)."""


def ip(*args: str, check: bool = True, timeout: float = 10.0) -> subprocess.CompletedProcess:
    return subprocess.run(["ip", *args], capture_output=True, text=True, check=check, timeout=timeout)


@dataclass
class Host:
    """One namespace: its name, interface and address; run() and popen() start commands in it."""

    name: str
    netns: str
    address: str
    interface: str = "eth0"
    env: dict[str, str] = field(default_factory=dict)

    def command(self, argv: Sequence[str]) -> list[str]:
        return ["ip", "netns", "exec", self.netns, *argv]

    def _env(self, env: dict[str, str] | None) -> dict[str, str]:
        return {**os.environ, **self.env, **(env or {})}

    def popen(self, argv: Sequence[str], env: dict[str, str] | None = None, **kwargs) -> subprocess.Popen:
        """Start argv in this namespace (`ip netns exec` execs it: the Popen's pid is argv's own)."""
        kwargs.setdefault("stdin", subprocess.DEVNULL)
        return subprocess.Popen(self.command(argv), env=self._env(env), **kwargs)

    def run(
        self, argv: Sequence[str], timeout: float = 60.0, env: dict[str, str] | None = None, **kwargs
    ) -> subprocess.CompletedProcess:
        kwargs.setdefault("capture_output", True)
        kwargs.setdefault("text", True)
        return subprocess.run(self.command(argv), env=self._env(env), timeout=timeout, **kwargs)

    def pids(self) -> list[int]:
        """The processes running in this namespace now."""
        done = ip("netns", "pids", self.netns, check=False)
        return [int(p) for p in done.stdout.split()]

    def multicast_off(self) -> None:
        """No multicast group can be joined in this namespace: no SPDP multicast reaches it."""
        done = self.run(["sysctl", "-q", "-w", "net.ipv4.igmp_max_memberships=0"], timeout=10)
        if done.returncode != 0:
            raise RuntimeError(f"{self.netns}: sysctl igmp_max_memberships: {done.stderr.strip()}")

    def link(self, up: bool) -> None:
        """Take this host's network link down (or up again): its cable pulled."""
        ip("-n", self.netns, "link", "set", self.interface, "up" if up else "down")


@dataclass
class Network:
    hosts: dict[str, Host]
    switch: str
    subnet: str

    def __getitem__(self, name: str) -> Host:
        return self.hosts[name]

    @property
    def namespaces(self) -> list[str]:
        return [h.netns for h in self.hosts.values()] + [self.switch]


def _ours(name: str) -> re.Match | None:
    return re.fullmatch(rf"{PREFIX}-(\d+)-(\w+)", name)


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def existing() -> list[str]:
    done = ip("netns", "list", check=False)
    return [line.split()[0] for line in done.stdout.splitlines() if line.strip()]


def remove(netns: str) -> None:
    """Kill every process in the namespace (SIGTERM, then SIGKILL after 3 s), then delete it."""

    def pids() -> list[int]:
        return [int(p) for p in ip("netns", "pids", netns, check=False).stdout.split()]

    for sig, wait in ((signal.SIGTERM, 3.0), (signal.SIGKILL, 3.0)):
        left = pids()
        if not left:
            break
        for pid in left:
            with contextlib.suppress(ProcessLookupError):
                os.kill(pid, sig)
        deadline = time.monotonic() + wait
        while pids() and time.monotonic() < deadline:
            time.sleep(0.05)
    ip("netns", "del", netns, check=False)
    _LIVE.discard(netns)


def remove_stale() -> None:
    """Namespaces of this fixture whose test process is gone (a kill -9 skipped its cleanup)."""
    for name in existing():
        match = _ours(name)
        if match and int(match.group(1)) != os.getpid() and not _alive(int(match.group(1))):
            remove(name)


def _cleanup_at_exit() -> None:
    for netns in list(_LIVE):
        remove(netns)


atexit.register(_cleanup_at_exit)
_COUNTER = [0]


def unavailable() -> str | None:
    """Why namespaces cannot be made here, or None."""
    if os.geteuid() != 0:
        return "network namespaces need root (ip netns add)"
    if shutil.which("ip") is None:
        return "no `ip` command (iproute2)"
    return None


def _subnet() -> str:
    """10.213.N: N from this process and its count of networks, so parallel test runs differ (their
    namespaces are apart anyway; it keeps their addresses apart in logs)."""
    _COUNTER[0] += 1
    return f"{SUBNET_BASE}.{(os.getpid() * 7 + _COUNTER[0]) % 250 + 1}"


def build(hosts: Sequence[str] = HOSTS) -> Network:
    """Make the namespaces, the bridge and the links; NetnsUnavailableError if the kernel refuses."""
    why = unavailable()
    if why:
        raise NetnsUnavailableError(why)
    remove_stale()
    tag = f"{PREFIX}-{os.getpid()}"
    subnet = _subnet()
    switch = f"{tag}-s{_COUNTER[0]}"
    made: list[str] = []
    try:
        for netns in [switch, *(f"{tag}-{h}{_COUNTER[0]}" for h in hosts)]:
            done = ip("netns", "add", netns, check=False)
            if done.returncode != 0:
                raise NetnsUnavailableError(f"ip netns add {netns}: {done.stderr.strip() or done.returncode}")
            made.append(netns)
            _LIVE.add(netns)
            ip("-n", netns, "link", "set", "lo", "up")
        ip("-n", switch, "link", "add", "br0", "type", "bridge")
        # no IGMP snooping: the bridge floods multicast to every port, as a plain switch does
        ip("-n", switch, "link", "set", "br0", "type", "bridge", "mcast_snooping", "0")
        ip("-n", switch, "link", "set", "br0", "up")
        network = Network({}, switch, subnet)
        for number, (h, netns) in enumerate(zip(hosts, made[1:], strict=True), start=1):
            port = f"p{h}"
            ip("-n", switch, "link", "add", port, "type", "veth", "peer", "name", "eth0", "netns", netns)
            ip("-n", switch, "link", "set", port, "master", "br0")
            ip("-n", switch, "link", "set", port, "up")
            address = f"{subnet}.{number}"
            ip("-n", netns, "addr", "add", f"{address}/24", "dev", "eth0")
            ip("-n", netns, "link", "set", "eth0", "up")
            ip("-n", netns, "route", "add", "224.0.0.0/4", "dev", "eth0")
            network.hosts[h.upper()] = Host(h.upper(), netns, address)
        return network
    except BaseException:
        for netns in made:
            remove(netns)
        raise


def destroy(network: Network) -> None:
    for netns in network.namespaces:
        remove(netns)


@contextlib.contextmanager
def hosts(names: Sequence[str] = HOSTS) -> Iterator[Network]:
    network = build(names)
    try:
        yield network
    finally:
        destroy(network)
