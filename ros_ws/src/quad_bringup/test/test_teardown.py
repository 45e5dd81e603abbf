"""
A teardown that hangs inside Fast DDS costs a flight tool nothing of its output.

``exit_later`` ends the process with a chosen status even while the main thread is blocked in
a C call that holds the GIL (as rclpy's ``Publisher.destroy`` did); an entry point under
``closes_contexts_last`` closes its harnesses' contexts only after it has its exit status,
and a harness of the same process (or a fork) closes the earlier ones first.
"""

import signal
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
    def close(executor, node, context, deadline_s=domains.TEARDOWN_HANG_S, hang_status=1,
              leave=(), leave_wait_s=domains.LEAVE_WAIT_S):
        calls.append((context, deadline_s, hang_status, leave, leave_wait_s))
        return []
    return close


def test_an_entry_point_closes_its_contexts_after_its_status(monkeypatch):
    calls = []
    monkeypatch.setattr(domains, 'close_context', _fake_close(calls))

    @domains.closes_contexts_last
    def main(argv=None):
        assert domains.close_soon(None, None, 'first', ['/a']) is None
        domains.close_soon(None, None, 'second')
        assert calls == []              # nothing closed while the entry point works
        return 3

    assert main() == 3
    # (at the end no wait for the graph to leave: a hang costs nothing of the output now)
    assert calls == [('first', domains.ENTRY_POINT_TEARDOWN_S, 3, ['/a'], 0.0),
                     ('second', domains.ENTRY_POINT_TEARDOWN_S, 3, (), 0.0)]
    assert domains.close_soon(None, None, 'outside', ['/a']) == []     # no entry point: at once
    assert calls[-1] == ('outside', domains.TEARDOWN_HANG_S, 1, ['/a'], domains.LEAVE_WAIT_S)


def test_an_entry_point_that_raises_still_closes_with_status_1(monkeypatch):
    calls = []
    monkeypatch.setattr(domains, 'close_context', _fake_close(calls))

    @domains.closes_contexts_last
    def main(argv=None):
        domains.close_soon(None, None, 'c')
        raise RuntimeError('boom')

    with pytest.raises(RuntimeError):
        main()
    assert calls == [('c', domains.ENTRY_POINT_TEARDOWN_S, 1, (), 0.0)]


def test_the_next_context_closes_the_pending_ones_first(monkeypatch):
    calls = []
    monkeypatch.setattr(domains, 'close_context', _fake_close(calls))

    @domains.closes_contexts_last
    def main(argv=None):
        domains.close_soon(None, None, 'probe', ['/a'])
        domains.close_pending()         # what domain_context and a fork do first
        assert calls == [('probe', domains.TEARDOWN_HANG_S, 1, ['/a'], domains.LEAVE_WAIT_S)]
        return 0

    assert main() == 0
    assert len(calls) == 1


#: a node that spins until SIGINT, in the domain its environment names, then leaves cleanly
LEAVER = """
import signal
import rclpy
from rclpy.signals import SignalHandlerOptions
stop = []
signal.signal(signal.SIGINT, lambda *a: stop.append(1))
rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
node = rclpy.create_node('leaver', namespace='/t')
while not stop:
    rclpy.spin_once(node, timeout_sec=0.05)
node.destroy_node()
rclpy.try_shutdown()
"""


@pytest.mark.integration
def test_the_teardown_waits_until_the_graphs_processes_have_left(domain_id, tmp_path):
    # (domains.LEAVE_WAIT_S says why: Fast DDS's teardown can deadlock while participants leave)
    import rclpy
    from quad_bringup.procs import isolated_env
    proc = subprocess.Popen([sys.executable, '-c', LEAVER],
                            env=isolated_env(domain_id, profile_dir=str(tmp_path)))
    context = domains.domain_context(domain_id)
    node = rclpy.create_node('harness_probe', context=context)
    try:
        end = time.monotonic() + 60.0
        while domains.wait_left(node, ['/t/leaver'], 0.0) == [] and time.monotonic() < end:
            time.sleep(0.05)
        assert proc.poll() is None
        assert domains.wait_left(node, ['/t/leaver', '/t/other'], 0.3) == ['/t/leaver']
        proc.send_signal(signal.SIGINT)
        assert proc.wait(timeout=20) == 0
        assert domains.wait_left(node, ['/t/leaver'], 15.0) == []       # left cleanly: at once
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        domains.close_context(None, node, context)


def test_a_graph_that_cannot_be_read_does_not_stop_the_teardown():
    class Node:
        destroyed = False

        def get_node_names_and_namespaces(self):
            raise RuntimeError('context is not valid')

        def destroy_node(self):
            self.destroyed = True

    node = Node()
    assert domains.close_context(None, node, None, leave=['/quad1/sim_node']) == []
    assert node.destroyed
