"""
A userspace network link with delay and loss, for kernels without ``tc netem``.

``python -m quad_netlab.linkem --tap X --tap Y --delay-s 0.005 --loss 0.01`` creates two TAP
devices X and Y (they may then be moved into other network namespaces: the file descriptors
stay with this process) and forwards every Ethernet frame from one to the other after
``delay_s``, dropping each with probability ``loss`` (seeded, so a run is repeatable). It
prints ``ready`` once both exist, and on SIGTERM or SIGINT the counts of frames forwarded and
dropped per direction. A frame written while the other side is down is counted as dropped.

The core (:class:`Link`) is pure and tested without devices.
"""

import argparse
import collections
import fcntl
import os
import random
import select
import signal
import struct
import sys
import time

TUNSETIFF = 0x400454ca
IFF_TAP = 0x0002
IFF_NO_PI = 0x1000


class Link:
    """
    One direction of an impaired link: frames in, the same frames out after a delay, some lost.

    :param delay_s: one-way delay (s).
    :param loss: probability that a frame is dropped.
    :param seed: random seed.
    """

    def __init__(self, delay_s=0.0, loss=0.0, seed=1):
        self.delay_s = float(delay_s)
        self.loss = float(loss)
        self.rng = random.Random(seed)
        self.queue = collections.deque()
        self.forwarded = 0
        self.dropped = 0

    def push(self, frame, now):
        """
        Take a frame that arrived at ``now``.

        :param frame: bytes.
        :param now: monotonic seconds.
        """
        if self.loss > 0.0 and self.rng.random() < self.loss:
            self.dropped += 1
            return
        self.queue.append((now + self.delay_s, frame))

    def due(self, now):
        """
        Return the frames whose delay has passed, in arrival order.

        :param now: monotonic seconds.
        :returns: list of bytes.
        """
        out = []
        q = self.queue
        while q and q[0][0] <= now:
            out.append(q.popleft()[1])
        return out

    def next_due(self):
        """Return when the next frame is due, or None."""
        return self.queue[0][0] if self.queue else None


def open_tap(name):
    """
    Create TAP device ``name`` and return its file descriptor (non-blocking).

    :param name: interface name (at most 15 characters).
    :returns: int.
    """
    fd = os.open('/dev/net/tun', os.O_RDWR | os.O_NONBLOCK)
    fcntl.ioctl(fd, TUNSETIFF, struct.pack('16sH', name.encode(), IFF_TAP | IFF_NO_PI))
    return fd


def forward(fds, links, stop):
    """
    Forward frames between two TAP file descriptors until ``stop()``.

    :param fds: (fd0, fd1).
    :param links: (Link 0 -> 1, Link 1 -> 0).
    :param stop: callable.
    """
    out_of = {fds[0]: (links[0], fds[1]), fds[1]: (links[1], fds[0])}
    while not stop():
        now = time.monotonic()
        dues = [t for t in (lk.next_due() for lk in links) if t is not None]
        timeout = max(0.0, min(dues) - now) if dues else 0.2
        try:
            ready, _, _ = select.select(list(fds), [], [], min(timeout, 0.2))
        except InterruptedError:
            continue
        now = time.monotonic()
        for fd in ready:
            link = out_of[fd][0]
            for _ in range(64):
                try:
                    link.push(os.read(fd, 65536), now)
                except BlockingIOError:
                    break
                except OSError:
                    break
        for link, dst in ((links[0], fds[1]), (links[1], fds[0])):
            for frame in link.due(now):
                try:
                    os.write(dst, frame)
                    link.forwarded += 1
                except OSError:         # the other side is down (a partition)
                    link.dropped += 1


def main(argv=None):
    """Entry point of ``linkem``."""
    ap = argparse.ArgumentParser(description='A userspace link with delay and loss.')
    ap.add_argument('--tap', action='append', required=True, help='TAP name (twice)')
    ap.add_argument('--delay-s', type=float, default=0.0)
    ap.add_argument('--loss', type=float, default=0.0)
    ap.add_argument('--seed', type=int, default=1)
    a = ap.parse_args(argv)
    if len(a.tap) != 2:
        ap.error('--tap twice')
    fds = [open_tap(n) for n in a.tap]
    links = (Link(a.delay_s, a.loss, a.seed), Link(a.delay_s, a.loss, a.seed + 1))
    stopped = []
    for s in (signal.SIGINT, signal.SIGTERM):
        signal.signal(s, lambda *_: stopped.append(1))
    print('ready: %s <-> %s, delay %.4f s, loss %.3f' % (a.tap[0], a.tap[1], a.delay_s, a.loss),
          flush=True)
    forward(fds, links, lambda: bool(stopped))
    for name, link in zip(('%s->%s' % tuple(a.tap), '%s->%s' % tuple(a.tap[::-1])), links):
        print('%s: %d frames forwarded, %d dropped' % (name, link.forwarded, link.dropped),
              flush=True)
    return 0


if __name__ == '__main__':
    sys.exit(main())
