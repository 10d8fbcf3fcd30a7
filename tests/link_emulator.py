"""A point-to-point network link between two network namespaces with delay, jitter and loss,
emulated in user space: for kernels without ``sch_netem`` (``tc qdisc ... netem`` answers
"Specified qdisc kind is unknown"), where ``tc netem`` cannot impair a veth pair.

Each namespace gets a TUN device with a point-to-point address; a thread reads every IP packet
the kernel of one namespace sends into its TUN device and writes it into the other's after
``delay`` +- ``jitter`` (uniform; packets may overtake each other, as with netem's jitter), or
drops it with probability ``loss``. ``ip link set <tun> down`` in either namespace cuts the
link as it would cut a cable. Linux only, root; nothing leaves the two namespaces.
"""
from __future__ import annotations

import ctypes
import fcntl
import heapq
import os
import random
import select
import struct
import subprocess
import threading
import time

CLONE_NEWNET = 0x40000000
TUNSETIFF = 0x400454CA
IFF_TUN = 0x0001
IFF_NO_PI = 0x1000


def netem_available() -> bool:
    """Whether this kernel has the netem queueing discipline (tried on a namespace's lo)."""
    probe = f'hynetem{os.getpid()}'
    if subprocess.run(['ip', 'netns', 'add', probe], capture_output=True).returncode != 0:
        return False
    try:
        r = subprocess.run(['ip', 'netns', 'exec', probe, 'tc', 'qdisc', 'add', 'dev', 'lo',
                            'root', 'netem', 'delay', '1ms'], capture_output=True)
        return r.returncode == 0
    finally:
        subprocess.run(['ip', 'netns', 'del', probe], capture_output=True)


def _open_tun_in(netns: str, name: str) -> int:
    """A TUN device ``name`` created inside network namespace ``netns``; returns its fd (the
    fd stays bound to the device when this thread returns to its own namespace)."""
    libc = ctypes.CDLL(None, use_errno=True)
    own = os.open('/proc/thread-self/ns/net', os.O_RDONLY)
    target = os.open(f'/run/netns/{netns}', os.O_RDONLY)
    try:
        if libc.setns(target, CLONE_NEWNET) != 0:
            raise OSError(ctypes.get_errno(), f'setns into {netns}')
        try:
            fd = os.open('/dev/net/tun', os.O_RDWR)
            fcntl.ioctl(fd, TUNSETIFF, struct.pack('16sH', name.encode(), IFF_TUN | IFF_NO_PI))
        finally:
            if libc.setns(own, CLONE_NEWNET) != 0:
                raise OSError(ctypes.get_errno(), 'setns back')
    finally:
        os.close(own)
        os.close(target)
    os.set_blocking(fd, False)
    return fd


class EmulatedLink:
    """The link: ``start()`` makes both TUN devices, addresses them and forwards;
    ``impair()`` changes delay/jitter/loss while it runs; ``stop()`` ends forwarding."""

    def __init__(self, ns_a: str, ns_b: str, dev_a: str, dev_b: str, addr_a: str,
                 addr_b: str, seed: int = 1) -> None:
        self.ns = (ns_a, ns_b)
        self.dev = (dev_a, dev_b)
        self.addr = (addr_a, addr_b)
        self.delay = self.jitter = self.loss = 0.0
        self.rng = random.Random(seed)
        self.forwarded = self.dropped = 0
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self.fds: tuple[int, int] = (-1, -1)

    def start(self) -> None:
        """Open the devices in a thread of their own (setns changes only the calling thread), then
        forward in another."""
        result: dict = {}

        def opener() -> None:
            try:
                result['fds'] = (_open_tun_in(self.ns[0], self.dev[0]),
                                 _open_tun_in(self.ns[1], self.dev[1]))
            except OSError as exc:
                result['error'] = exc
        t = threading.Thread(target=opener)
        t.start()
        t.join()
        if 'error' in result:
            raise result['error']
        self.fds = result['fds']
        for i in (0, 1):
            ns, dev, mine, peer = self.ns[i], self.dev[i], self.addr[i], self.addr[1 - i]
            subprocess.run(['ip', '-n', ns, 'addr', 'add', mine, 'peer', peer, 'dev', dev],
                           check=True, capture_output=True)
            subprocess.run(['ip', '-n', ns, 'link', 'set', dev, 'up'], check=True,
                           capture_output=True)
        self._thread = threading.Thread(target=self._forward, name='link-emulator', daemon=True)
        self._thread.start()

    def impair(self, delay_s: float = 0.0, jitter_s: float = 0.0, loss: float = 0.0) -> None:
        self.delay, self.jitter, self.loss = delay_s, jitter_s, loss

    def _forward(self) -> None:
        queue: list[tuple[float, int, int, bytes]] = []   # (due, order, to fd index, packet)
        order = 0
        while not self._stop.is_set():
            timeout = 0.05
            if queue:
                timeout = max(0.0, min(timeout, queue[0][0] - time.monotonic()))
            try:
                ready, _, _ = select.select(list(self.fds), [], [], timeout)
            except (OSError, ValueError):
                return
            now = time.monotonic()
            for fd in ready:
                to = 1 if fd == self.fds[0] else 0
                while True:
                    try:
                        pkt = os.read(fd, 65536)
                    except (BlockingIOError, OSError):
                        break
                    if self.loss and self.rng.random() < self.loss:
                        self.dropped += 1
                        continue
                    due = now + max(0.0, self.delay + self.rng.uniform(-self.jitter,
                                                                       self.jitter))
                    heapq.heappush(queue, (due, order, to, pkt))
                    order += 1
            now = time.monotonic()
            while queue and queue[0][0] <= now:
                _, _, to, pkt = heapq.heappop(queue)
                try:
                    os.write(self.fds[to], pkt)
                    self.forwarded += 1
                except OSError:     # the device is down: the packet is lost, as on a cable
                    self.dropped += 1

    def stop(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=2.0)
        for fd in self.fds:
            if fd >= 0:
                os.close(fd)
        self.fds = (-1, -1)
