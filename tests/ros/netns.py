"""Several "hosts" on one machine: Linux network namespaces joined by veth pairs to a bridge.

Host 0 holds the bridge (10.77.0.1/24); host i > 0 gets 10.77.0.(i+1)/24 on its own veth.
Multicast is routed on each host's interface, so DDS's default discovery works; nothing can
reach the machine's own interfaces, so traffic goes only between the namespaces' addresses.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import subprocess
from collections.abc import Iterator
from dataclasses import dataclass

__all__ = ["Hosts", "can_make_namespaces", "hosts"]


def _ip(*args: str) -> None:
    subprocess.run(["ip", *args], check=True, capture_output=True, text=True, timeout=20)


def can_make_namespaces() -> str | None:
    """None if namespaces can be made here, else the reason they cannot."""
    if shutil.which("ip") is None:
        return "the 'ip' tool (iproute2) is not installed"
    if os.geteuid() != 0:
        return "creating network namespaces needs root"
    name = f"auvprobe{os.getpid()}"
    try:
        _ip("netns", "add", name)
    except subprocess.CalledProcessError as exc:
        return f"'ip netns add' failed: {exc.stderr.strip()}"
    _ip("netns", "del", name)
    return None


@dataclass
class Hosts:
    names: list[str]
    addresses: list[str]
    interfaces: list[str]

    def run(self, i: int, cmd: list[str], env: dict[str, str], **kw: object
            ) -> subprocess.Popen[bytes]:
        """Start ``cmd`` on host ``i`` with exactly ``env``."""
        wrapped = ["ip", "netns", "exec", self.names[i], "env", "-i",
                   *(f"{k}={v}" for k, v in env.items()), *cmd]
        return subprocess.Popen(wrapped, **kw)  # type: ignore[call-overload]


@contextlib.contextmanager
def hosts(n: int) -> Iterator[Hosts]:
    """``n`` namespaces on one L2 segment; removed again on exit, whatever happens."""
    tag = f"{os.getpid() % 100000}"
    names = [f"auvh{tag}x{i}" for i in range(n)]
    addrs = [f"10.77.0.{i + 1}" for i in range(n)]
    ifaces = ["br0"] + [f"v{tag}h{i}" for i in range(1, n)]
    created: list[str] = []
    try:
        for ns in names:
            _ip("netns", "add", ns)
            created.append(ns)
            _ip("-n", ns, "link", "set", "lo", "up")
        hub = names[0]
        _ip("-n", hub, "link", "add", "br0", "type", "bridge")
        _ip("-n", hub, "addr", "add", f"{addrs[0]}/24", "dev", "br0")
        _ip("-n", hub, "link", "set", "br0", "up")
        _ip("-n", hub, "route", "add", "224.0.0.0/4", "dev", "br0")
        for i in range(1, n):
            a, b = f"v{tag}a{i}", ifaces[i]
            _ip("link", "add", a, "type", "veth", "peer", "name", b)
            _ip("link", "set", a, "netns", hub)
            _ip("link", "set", b, "netns", names[i])
            _ip("-n", hub, "link", "set", a, "master", "br0", "up")
            _ip("-n", names[i], "addr", "add", f"{addrs[i]}/24", "dev", b)
            _ip("-n", names[i], "link", "set", b, "up")
            _ip("-n", names[i], "route", "add", "224.0.0.0/4", "dev", b)
        yield Hosts(names, addrs, ifaces)
    finally:
        for ns in created:
            subprocess.run(["ip", "netns", "pids", ns], capture_output=True)
            pids = subprocess.run(["ip", "netns", "pids", ns], capture_output=True,
                                  text=True).stdout.split()
            for pid in pids:
                with contextlib.suppress(ProcessLookupError, ValueError):
                    os.kill(int(pid), 9)
            subprocess.run(["ip", "netns", "del", ns], capture_output=True)
