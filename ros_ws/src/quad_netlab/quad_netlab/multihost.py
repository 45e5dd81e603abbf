"""
The formation split over three hosts on one machine: network namespaces, veth, a bridge.

``scripts/multihost.sh [--discovery multicast|server] [--netem "delay 5ms loss 1%"]
[--partition-b AT_S:FOR_S] [formation_flight options]`` creates the namespaces ``<p>-ground``,
``<p>-a`` and ``<p>-b`` (``<p>`` unique per run), each with one interface ``eth0`` joined to a
bridge in a fourth namespace ``<p>-sw``, with addresses (10.77.0.1-3/24) that exist only
inside them; writes the host plan (:data:`quad_bringup.hosts.THREE_HOSTS`: ground runs the
clock, leader, topology manager and recorder, a agents 1-2, b agents 3-5); and runs
``formation_flight --plan ... --host NAME`` in each namespace with
``FASTDDS_BUILTIN_TRANSPORTS=UDPv4``, so that shared memory (which namespaces share) cannot
carry what the network does not. The ground host prints the usual summary with the host of
every node. Whatever happens (failure, Ctrl-C, SIGTERM),
the processes in the namespaces are killed and the namespaces and links removed, and the tool
checks that none is left.

Impairments of host b's link: ``--netem`` takes ``delay D[ms]`` and ``loss P%`` as
``tc netem`` does. Where the kernel has the netem queueing discipline it is used on b's
interface; where it has not (this project's CI machines: ``Specified qdisc kind is unknown``),
b's link is made of two TAP devices and :mod:`quad_netlab.linkem` forwards the frames between
them with that delay and loss. ``--partition-b AT:FOR`` cuts b's link off for FOR wall seconds,
AT wall seconds after the ground's clock started (the link goes down, then up).

Exit status: the ground host's (0, 1, 2, 3, 130 as ``formation_flight``), 3 when it passed but
another host reported faults, 4 when namespaces cannot be made here (not root, no ``ip``).
"""

import argparse
import os
import shlex
import shutil
import signal
import subprocess
import sys
import threading
import time

import yaml

from quad_bringup.hosts import THREE_HOSTS
from quad_bringup.procs import executable_path

SUBNET = '10.77.0.'
HOSTS = ('ground', 'a', 'b')
ADDRESS = {'ground': SUBNET + '1', 'a': SUBNET + '2', 'b': SUBNET + '3'}
#: the plan every multihost run uses (the ground host reports)
CANNOT_EXIT = 4


def sh(cmd, check=True):
    """
    Run an ``ip``/``tc`` command (a list), raising with its output on failure.

    :param cmd: argv.
    :param check: raise on a non-zero status.
    :returns: CompletedProcess.
    """
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=20)
    if check and r.returncode != 0:
        raise RuntimeError('%s: %s' % (' '.join(cmd), (r.stderr or r.stdout).strip()))
    return r


def parse_netem(text):
    """
    Return (delay s, loss fraction) of a ``tc netem``-style text.

    :param text: e.g. ``"delay 5ms loss 1%"``.
    :returns: (float, float).
    :raises ValueError: for anything else.
    """
    delay, loss = 0.0, 0.0
    words = text.split()
    i = 0
    while i < len(words):
        key = words[i]
        if i + 1 >= len(words):
            raise ValueError('netem %r: %s needs a value' % (text, key))
        val = words[i + 1]
        if key == 'delay':
            unit = 1e-3 if val.endswith('ms') else 1e-6 if val.endswith('us') else 1.0
            delay = float(val.rstrip('mus')) * unit
        elif key == 'loss':
            loss = float(val.rstrip('%')) / 100.0
        else:
            raise ValueError('netem %r: only delay and loss are known (got %r)' % (text, key))
        i += 2
    if delay < 0 or not 0 <= loss <= 1:
        raise ValueError('netem %r: delay >= 0 and 0 <= loss <= 100%% expected' % text)
    return delay, loss


def kernel_has_netem(ns):
    """Return whether ``tc qdisc ... netem`` works in namespace ``ns`` (tried on its lo)."""
    r = sh(['ip', 'netns', 'exec', ns, 'tc', 'qdisc', 'add', 'dev', 'lo', 'root', 'netem',
            'delay', '1ms'], check=False)
    if r.returncode == 0:
        sh(['ip', 'netns', 'exec', ns, 'tc', 'qdisc', 'del', 'dev', 'lo', 'root'], check=False)
    return r.returncode == 0


class Namespaces:
    """
    Three hosts and a switch in network namespaces; removed again by :meth:`remove`.

    :param prefix: unique prefix of the namespace and link names.
    """

    def __init__(self, prefix):
        self.prefix = prefix
        self.ns = {h: '%s-%s' % (prefix, h) for h in HOSTS}
        self.sw = '%s-sw' % prefix
        self.made = []
        self.linkem = None
        self.netem_on = None

    def exec_prefix(self, host):
        """Return the argv prefix that runs a command on ``host``."""
        return ['ip', 'netns', 'exec', self.ns[host]]

    def create(self, userspace_b=None):
        """
        Make the namespaces, the bridge, and one link per host.

        :param userspace_b: (delay s, loss) to give b a TAP link forwarded by
            :mod:`quad_netlab.linkem` instead of a veth, or None.
        """
        for ns in [self.sw] + list(self.ns.values()):
            sh(['ip', 'netns', 'add', ns])
            self.made.append(ns)
            sh(['ip', 'netns', 'exec', ns, 'ip', 'link', 'set', 'lo', 'up'])
        sw = ['ip', 'netns', 'exec', self.sw]
        sh(sw + ['ip', 'link', 'add', 'br0', 'type', 'bridge', 'mcast_snooping', '0'])
        sh(sw + ['ip', 'link', 'set', 'br0', 'up'])
        for k, h in enumerate(HOSTS):
            outer, inner = '%s%d' % (self.prefix, 2 * k), '%s%d' % (self.prefix, 2 * k + 1)
            if h == 'b' and userspace_b is not None:
                self._tap_link(h, outer, inner, userspace_b)
            else:
                sh(['ip', 'link', 'add', outer, 'type', 'veth', 'peer', 'name', inner])
                sh(['ip', 'link', 'set', outer, 'netns', self.ns[h]])
                sh(['ip', 'link', 'set', inner, 'netns', self.sw])
            hx = self.exec_prefix(h)
            sh(hx + ['ip', 'link', 'set', outer, 'name', 'eth0'])
            sh(hx + ['ip', 'addr', 'add', ADDRESS[h] + '/24', 'dev', 'eth0'])
            sh(hx + ['ip', 'link', 'set', 'eth0', 'up'])
            # DDS discovery sends to 239.255.0.1: multicast leaves through eth0
            sh(hx + ['ip', 'route', 'add', '224.0.0.0/4', 'dev', 'eth0'])
            sh(sw + ['ip', 'link', 'set', inner, 'master', 'br0'])
            sh(sw + ['ip', 'link', 'set', inner, 'up'])

    def _tap_link(self, host, outer, inner, impairment):
        delay, loss = impairment
        cmd = [sys.executable, '-m', 'quad_netlab.linkem', '--tap', outer, '--tap', inner,
               '--delay-s', repr(delay), '--loss', repr(loss)]
        self.linkem = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                       text=True, start_new_session=True)
        line = self.linkem.stdout.readline()           # 'ready' once both TAPs exist
        if not line.startswith('ready'):
            raise RuntimeError('linkem did not start: %s%s' % (line, self.linkem.stdout.read()))
        self._pump_thread = threading.Thread(target=self._pump, daemon=True)
        self._pump_thread.start()
        sh(['ip', 'link', 'set', outer, 'netns', self.ns[host]])
        sh(['ip', 'link', 'set', inner, 'netns', self.sw])

    def _pump(self):
        for line in self.linkem.stdout:
            print('[linkem] ' + line.rstrip(), flush=True)

    def netem(self, host, text):
        """Put ``tc netem`` on ``host``'s interface."""
        sh(self.exec_prefix(host) + ['tc', 'qdisc', 'add', 'dev', 'eth0', 'root', 'netem']
           + shlex.split(text))
        self.netem_on = host

    def link(self, host, up):
        """Bring ``host``'s interface up or down (a partition)."""
        sh(self.exec_prefix(host) + ['ip', 'link', 'set', 'eth0', 'up' if up else 'down'])

    def remove(self):
        """Kill every process left in the namespaces, then delete them (and their links)."""
        for ns in reversed(self.made):
            r = sh(['ip', 'netns', 'pids', ns], check=False)
            for pid in r.stdout.split():
                try:
                    os.kill(int(pid), signal.SIGKILL)
                except (ProcessLookupError, ValueError):
                    pass
        if self.linkem is not None and self.linkem.poll() is None:
            os.killpg(self.linkem.pid, signal.SIGTERM)
            try:
                self.linkem.wait(timeout=5)
            except subprocess.TimeoutExpired:
                os.killpg(self.linkem.pid, signal.SIGKILL)
            self._pump_thread.join(timeout=5)       # its counts are printed
        for ns in reversed(self.made):
            sh(['ip', 'netns', 'del', ns], check=False)
        self.made = []

    def leftovers(self):
        """Return the namespaces and links of this prefix that still exist."""
        out = [n.split()[0] for n in sh(['ip', 'netns', 'list'], check=False).stdout.splitlines()
               if n.startswith(self.prefix + '-')]
        out += [ln.split(':')[1].strip().split('@')[0]
                for ln in sh(['ip', '-o', 'link'], check=False).stdout.splitlines()
                if ln.split(':')[1].strip().startswith(self.prefix)]
        return out


def can_make_namespaces():
    """Return None when namespaces can be made here, else the reason."""
    if os.geteuid() != 0:
        return 'network namespaces need root'
    if shutil.which('ip') is None:
        return 'the ip command (iproute2) is missing'
    probe = 'qprobe%d' % os.getpid()
    r = sh(['ip', 'netns', 'add', probe], check=False)
    if r.returncode != 0:
        return 'ip netns add failed: %s' % r.stderr.strip()
    sh(['ip', 'netns', 'del', probe], check=False)
    return None


def write_plan(path, discovery):
    """Write the run's host plan; return its text."""
    plan = {'discovery': discovery, 'start_timeout_s': 90, 'hosts': THREE_HOSTS}
    if discovery == 'server':
        plan['discovery_server'] = {'host': 'ground', 'address': ADDRESS['ground'],
                                    'port': 11811}
    text = yaml.safe_dump(plan, sort_keys=False)
    with open(path, 'w') as f:
        f.write(text)
    return text


def _parse(argv):
    """
    Parse ``multihost``'s command line.

    :returns: (namespace, the options passed on to every host, the impairment or None, the
        partition [AT, FOR] or None).
    :raises ValueError: for a malformed ``--netem`` or ``--partition-b``.
    """
    ap = argparse.ArgumentParser(description='The formation over three network namespaces.')
    ap.add_argument('--discovery', choices=('multicast', 'server'), default='multicast')
    ap.add_argument('--netem', default=None, help='impairment of host b\'s link, e.g. '
                    '"delay 5ms loss 1%%"')
    ap.add_argument('--partition-b', default=None, metavar='AT:FOR',
                    help='cut host b off for FOR wall seconds, AT wall seconds after the '
                    'clock started')
    ap.add_argument('--run-dir', default=None)
    ap.add_argument('--domain-id', type=int, default=None)
    a, rest = ap.parse_known_args(argv)
    impairment = parse_netem(a.netem) if a.netem else None
    part = [float(x) for x in a.partition_b.split(':')] if a.partition_b else None
    if part is not None and (len(part) != 2 or part[0] < 0 or part[1] <= 0):
        raise ValueError('--partition-b AT:FOR with AT >= 0 and FOR > 0')
    return a, rest, impairment, part


def _impair(nets, netem, impairment):
    """
    Impair host b's link: ``tc netem``, or a userspace link where the kernel has no netem.

    :param nets: the created :class:`Namespaces`.
    :param netem: the ``--netem`` text.
    :param impairment: its parsed form.
    :returns: the namespaces (new ones when b got a userspace link).
    """
    use_tc = kernel_has_netem(nets.ns['b'])
    if not use_tc:
        # no netem qdisc in this kernel: b gets a userspace link (quad_netlab.linkem)
        nets.remove()
        nets = Namespaces(nets.prefix)
        try:
            nets.create(userspace_b=impairment)
        except BaseException:
            nets.remove()           # (the caller removes only the namespaces it holds)
            raise
    else:
        nets.netem('b', netem)
    print('impairment on host b: %s (%s)' % (netem, 'tc netem' if use_tc else
                                             'userspace link, no netem in this kernel'),
          flush=True)
    return nets


def _start_hosts(nets, plan_path, domain, run_dir, rest):
    """
    Start ``formation_flight`` for every host in its namespace.

    :returns: dict host -> Popen (stdout piped).
    """
    env = dict(os.environ, FASTDDS_BUILTIN_TRANSPORTS='UDPv4', PYTHONUNBUFFERED='1')
    exe = executable_path('quad_bringup', 'formation_flight')
    procs = {}
    for h in HOSTS:
        args = ['--plan', plan_path, '--host', h, '--domain-id', str(domain), '--run-dir',
                run_dir if h == 'ground' else os.path.join(run_dir, 'hosts', h)] + rest
        cmd = nets.exec_prefix(h) + [exe] + args
        print('host %s (%s): %s' % (h, ADDRESS[h], ' '.join(map(shlex.quote, cmd))),
              flush=True)
        procs[h] = subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE,
                                    stderr=subprocess.STDOUT, text=True,
                                    start_new_session=True)
    return procs


def _pump_output(procs, part):
    """
    Echo every host's output (the ground's as it is, the others' prefixed) in threads.

    :returns: (threads, dict with ``started``: the wall time of the ground's first progress
        line, once a partition is asked for and it came).
    """
    seen = {}

    def pump(h):
        for line in procs[h].stdout:
            if h == 'ground':
                sys.stdout.write(line)
                sys.stdout.flush()
                if part is not None and 'sim t=' in line and 'started' not in seen:
                    seen['started'] = time.monotonic()
            else:
                sys.stdout.write('[%s] %s' % (h, line))
    threads = [threading.Thread(target=pump, args=(h,), daemon=True) for h in HOSTS]
    for t in threads:
        t.start()
    return threads, seen


def _watch(procs, nets, part, seen, timeout_s=900.0):
    """Wait for the ground's flight to end, cutting host b off as ``part`` asks."""
    deadline = time.monotonic() + timeout_s
    cut = None
    while procs['ground'].poll() is None and time.monotonic() < deadline:
        time.sleep(0.05)
        if part is not None and 'started' in seen:
            at = seen['started'] + part[0]
            if cut is None and time.monotonic() >= at:
                nets.link('b', False)
                cut = time.monotonic()
                print('[multihost] host b cut off for %.1f s' % part[1], flush=True)
            elif cut and cut > 0 and time.monotonic() >= cut + part[1]:
                nets.link('b', True)
                cut = -1
                print('[multihost] host b joined again', flush=True)
    if cut and cut > 0:
        nets.link('b', True)


def _collect(procs, threads):
    """
    Return the run's exit status: the ground's, or 3 when it passed and a vehicle's did not.

    :returns: int.
    """
    status = procs['ground'].wait(timeout=60)
    others = {}
    for h in HOSTS[1:]:
        try:
            others[h] = procs[h].wait(timeout=30)
        except subprocess.TimeoutExpired:
            procs[h].kill()
            others[h] = None
    for t in threads:
        t.join(timeout=5)
    print('[multihost] exit status: ground %d, %s' % (status, ', '.join(
        '%s %s' % kv for kv in others.items())), flush=True)
    return 3 if status == 0 and any(s != 0 for s in others.values()) else status


def _interrupt(procs):
    """Ctrl-C every host's flight and give each 5 s to end."""
    for p in procs.values():
        if p.poll() is None:
            os.killpg(p.pid, signal.SIGINT)
    for p in procs.values():
        try:
            p.wait(timeout=5)
        except subprocess.TimeoutExpired:
            pass


def main(argv=None):
    """Entry point of ``multihost`` (``scripts/multihost.sh``)."""
    reason = can_make_namespaces()
    if reason:
        print('multihost: cannot run here: %s' % reason, file=sys.stderr)
        return CANNOT_EXIT
    try:
        a, rest, impairment, part = _parse(argv)
    except ValueError as exc:
        print('error: %s' % exc, file=sys.stderr)
        return 2
    run_dir = os.path.abspath(a.run_dir or os.path.join(
        'runs', 'multihost-' + time.strftime('%Y%m%d-%H%M%S')))
    if os.path.exists(os.path.join(run_dir, 'bag')):
        print('error: run folder %s already holds a bag' % run_dir, file=sys.stderr)
        return 2
    os.makedirs(run_dir, exist_ok=True)
    plan_path = os.path.join(run_dir, 'hosts.yaml')
    write_plan(plan_path, a.discovery)
    nets = Namespaces('q%d' % (os.getpid() % 100000))
    procs = {}
    old = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}

    def _stop(signum, _frame):
        raise KeyboardInterrupt('signal %d' % signum)
    signal.signal(signal.SIGTERM, _stop)
    try:
        nets.create()
        if impairment is not None:
            nets = _impair(nets, a.netem, impairment)
        procs = _start_hosts(nets, plan_path, a.domain_id if a.domain_id is not None else 7,
                             run_dir, rest)
        threads, seen = _pump_output(procs, part)
        _watch(procs, nets, part, seen)
        status = _collect(procs, threads)
    except KeyboardInterrupt:
        _interrupt(procs)
        status = 130
    except RuntimeError as exc:
        print('multihost: %s' % exc, file=sys.stderr)
        status = CANNOT_EXIT
    finally:
        for p in procs.values():
            if p.poll() is None:
                os.killpg(p.pid, signal.SIGKILL)
        nets.remove()
        left = nets.leftovers()
        print('[multihost] namespaces and links removed%s'
              % ('' if not left else '; LEFT BEHIND: %s' % left), flush=True)
        for s, h in old.items():
            signal.signal(s, h)
    return status


if __name__ == '__main__':
    sys.exit(main())
