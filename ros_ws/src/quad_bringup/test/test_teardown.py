"""
A teardown that hangs inside Fast DDS costs a flight tool nothing of its output.

``exit_later`` ends the process with a chosen status even while the main thread is blocked in
a C call that holds the GIL (as rclpy's ``Publisher.destroy`` did); an entry point under
``closes_contexts_last`` closes its harnesses' contexts only after it has its exit status,
and a harness of the same process (or a fork) closes the earlier ones first.
"""

import subprocess
import sys
import time

import pytest

from quad_bringup import domains

#: a process that blocks for 30 s in a C call holding the GIL (ctypes.PyDLL keeps it)
BLOCKED = """
import ctypes, sys
from quad_bringup.domains import exit_later
exit_later(%r, %d)
print('armed', flush=True)
ctypes.PyDLL(None).sleep(30)
print('not reached', flush=True)
"""


@pytest.mark.parametrize('status', [0, 7])
def test_exit_later_ends_a_process_blocked_with_the_gil_with_its_status(status):
    t0 = time.monotonic()
    r = subprocess.run([sys.executable, '-c', BLOCKED % (0.5, status)], capture_output=True,
                       text=True, timeout=25)
    assert r.returncode == status, r.stderr
    assert r.stdout.split() == ['armed']
    assert time.monotonic() - t0 < 25


def test_a_cancelled_exit_timer_does_nothing():
    code = ('import time\nfrom quad_bringup.domains import exit_later\n'
            't = exit_later(0.3, 9)\nt.cancel()\nt.cancel()\ntime.sleep(0.8)\nprint("alive")')
    r = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                       timeout=25)
    assert (r.returncode, r.stdout.split()) == (0, ['alive']), r.stderr


def _fake_close(calls):
    def close(executor, node, context, deadline_s=domains.TEARDOWN_HANG_S, hang_status=1):
        calls.append((context, deadline_s, hang_status))
    return close


def test_an_entry_point_closes_its_contexts_after_its_status(monkeypatch):
    calls = []
    monkeypatch.setattr(domains, 'close_context', _fake_close(calls))

    @domains.closes_contexts_last
    def main(argv=None):
        domains.close_soon(None, None, 'first')
        domains.close_soon(None, None, 'second')
        assert calls == []              # nothing closed while the entry point works
        return 3

    assert main() == 3
    assert calls == [('first', domains.ENTRY_POINT_TEARDOWN_S, 3),
                     ('second', domains.ENTRY_POINT_TEARDOWN_S, 3)]
    domains.close_soon(None, None, 'outside')           # no entry point: at once
    assert calls[-1] == ('outside', domains.TEARDOWN_HANG_S, 1)


def test_an_entry_point_that_raises_still_closes_with_status_1(monkeypatch):
    calls = []
    monkeypatch.setattr(domains, 'close_context', _fake_close(calls))

    @domains.closes_contexts_last
    def main(argv=None):
        domains.close_soon(None, None, 'c')
        raise RuntimeError('boom')

    with pytest.raises(RuntimeError):
        main()
    assert calls == [('c', domains.ENTRY_POINT_TEARDOWN_S, 1)]


def test_the_next_context_closes_the_pending_ones_first(monkeypatch):
    calls = []
    monkeypatch.setattr(domains, 'close_context', _fake_close(calls))

    @domains.closes_contexts_last
    def main(argv=None):
        domains.close_soon(None, None, 'probe')
        domains.close_pending()         # what domain_context and a fork do first
        assert calls == [('probe', domains.TEARDOWN_HANG_S, 1)]
        return 0

    assert main() == 0
    assert len(calls) == 1
