"""A two-node Ray cluster on this machine for tests and benchmarks: a head and a second node
in two network namespaces made here (Ray keeps no second node on loopback; see PLATFORM.md),
1 CPU each, every process stopped by its namespace's PIDs and the namespaces removed at the end.
Needs root and iproute2. The addresses exist only inside the namespaces."""

from __future__ import annotations

import contextlib
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator
from pathlib import Path

#: The namespaces' own addresses (they exist only inside them) and the head's port there.
HEAD, NODE, PORT = "10.213.0.1", "10.213.0.2", 6379
REPO = Path(__file__).resolve().parents[2]
RAY = str(Path(sys.executable).with_name("ray"))


def missing() -> str:
    """Why no cluster can be made here ("" when one can)."""
    return "not root" if os.geteuid() != 0 else "no ip command" if not shutil.which("ip") else ""


def _ip(*args: str) -> None:
    subprocess.run(["ip", *args], check=True, capture_output=True)


def _environment() -> dict[str, str]:
    """This process's environment for the cluster: Ray's token auth off as on the nodes, no
    loopback-only mode (it refuses a second node), the checkout importable."""
    env = {k: v for k, v in os.environ.items() if k != "RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER"}
    env.update(RAY_AUTH_MODE="disabled", RAY_USAGE_STATS_ENABLED="0", PYTHONPATH=str(REPO))
    return env


def _namespace_pids(name: str) -> list[str]:
    return subprocess.run(["ip", "netns", "pids", name], capture_output=True, text=True).stdout.split()


def _stop(namespaces: list[str]) -> None:
    """Every process in ``namespaces`` (all started here), then the namespaces."""
    for sig in (signal.SIGTERM, signal.SIGKILL):
        pids = [int(pid) for name in namespaces for pid in _namespace_pids(name)]
        for pid in pids:
            with contextlib.suppress(ProcessLookupError):
                os.kill(pid, sig)
        deadline = time.monotonic() + 10
        while pids and time.monotonic() < deadline and any(Path(f"/proc/{pid}").exists() for pid in pids):
            time.sleep(0.2)
    for name in namespaces:
        subprocess.run(["ip", "netns", "del", name], capture_output=True)


@contextlib.contextmanager
def two_nodes() -> Iterator[tuple[str, dict[str, str]]]:
    """A Ray head in namespace A and a node in B, 1 CPU each; yields (A's name, the environment
    a driver run there with ``in_namespace`` needs)."""
    tag = str(os.getpid())[-6:]
    a, b = f"oksm-a-{tag}", f"oksm-b-{tag}"
    folders = [tempfile.mkdtemp(prefix="ray-"), tempfile.mkdtemp(prefix="ray-")]  # short: socket paths
    env = _environment()
    try:
        _ip("netns", "add", a)
        _ip("netns", "add", b)
        _ip("link", "add", f"va{tag}", "type", "veth", "peer", "name", f"vb{tag}")
        for name, link, address in ((a, f"va{tag}", HEAD), (b, f"vb{tag}", NODE)):
            _ip("link", "set", link, "netns", name)
            _ip("-n", name, "addr", "add", f"{address}/24", "dev", link)
            _ip("-n", name, "link", "set", link, "up")
            _ip("-n", name, "link", "set", "lo", "up")
        common = ["--num-cpus", "1", "--disable-usage-stats"]
        head = ["--head", "--node-ip-address", HEAD, "--port", str(PORT), "--include-dashboard", "false"]
        second = ["--address", f"{HEAD}:{PORT}", "--node-ip-address", NODE]
        for name, args, folder in ((a, head, folders[0]), (b, second, folders[1])):
            subprocess.run(
                ["ip", "netns", "exec", name, RAY, "start", *args, *common, "--temp-dir", folder],
                check=True,
                capture_output=True,
                env=env,
                timeout=120,
            )
        yield a, env
    finally:
        _stop([a, b])
        for folder in folders:
            shutil.rmtree(folder, ignore_errors=True)


def in_namespace(
    namespace: str, command: list[str], env: dict[str, str], timeout: float
) -> subprocess.CompletedProcess[str]:
    """``command`` run inside ``namespace`` from the checkout, its output captured."""
    return subprocess.run(
        ["ip", "netns", "exec", namespace, *command],
        capture_output=True,
        text=True,
        env=env,
        cwd=REPO,
        timeout=timeout,
    )
