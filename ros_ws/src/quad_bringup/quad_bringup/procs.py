"""
Starting and stopping node processes as ``ros2 run`` would (no launch on PyPI machines).

:func:`node_command` uses ``ros2 run <pkg> <exe>`` when the ``ros2`` command exists (a machine
with ROS installed), else the executable that colcon installed in ``<prefix>/lib/<pkg>/``, which
is exactly what ``ros2 run`` executes. Every process gets its own process group so that
:func:`stop_all` can end it and its children, politely first.
"""

import os
import shutil
import signal
import subprocess
import tempfile
import time

from ament_index_python.packages import get_package_prefix
from quad_core.config import ConfigError


def executable_path(package, executable):
    """
    Return the installed executable of a package.

    :param package: package name.
    :param executable: executable name.
    :returns: absolute path.
    """
    return os.path.join(get_package_prefix(package), 'lib', package, executable)


def node_command(package, executable, ros_args=(), use_ros2=None):
    """
    Return the argv that starts a node.

    :param package: package name.
    :param executable: executable name.
    :param ros_args: arguments after ``--ros-args``.
    :param use_ros2: force (True) or avoid (False) ``ros2 run``; None: use it when present.
    :returns: list of str.
    """
    if use_ros2 is None:
        use_ros2 = shutil.which('ros2') is not None and not os.environ.get('QUAD_NO_ROS2_CLI')
    head = (['ros2', 'run', package, executable] if use_ros2
            else [executable_path(package, executable)])
    return head + (['--ros-args'] + list(ros_args) if ros_args else [])


def ros_args(name=None, namespace=None, params_files=(), params=None, use_sim_time=True,
             log_level=None, remaps=None):
    """
    Build the ``--ros-args`` part of a node command.

    :param name: node name remap.
    :param namespace: namespace, e.g. ``/quad1``.
    :param params_files: YAML parameter files.
    :param params: dict of parameter overrides (values formatted as YAML).
    :param use_sim_time: set ``use_sim_time``.
    :param log_level: optional log level.
    :param remaps: dict of topic remappings ``{from: to}``.
    :returns: list of str.
    """
    out = []
    for k, v in (remaps or {}).items():
        out += ['-r', '%s:=%s' % (k, v)]
    if name:
        out += ['-r', '__node:=' + name]
    if namespace:
        out += ['-r', '__ns:=' + namespace]
    for f in params_files:
        out += ['--params-file', f]
    if use_sim_time:
        out += ['-p', 'use_sim_time:=true']
    for k, v in (params or {}).items():
        out += ['-p', '%s:=%s' % (k, format_param(v))]
    if log_level:
        out += ['--log-level', log_level]
    return out


def format_param(v):
    """
    Format a parameter value for ``-p name:=value``.

    :param v: bool, number, str or list.
    :returns: str.
    """
    if isinstance(v, bool):
        return 'true' if v else 'false'
    if isinstance(v, (list, tuple)):
        return '[' + ','.join(format_param(x) for x in v) + ']'
    if isinstance(v, float):
        return repr(v)
    if isinstance(v, str):
        return "'%s'" % v if v == '' else v
    return str(v)


#: the environment variable naming a process's Fast DDS profile file (Fast DDS 2.x)
PROFILES_ENV = 'FASTRTPS_DEFAULT_PROFILES_FILE'

#: every graph's data writers: a reliable writer repairs a sample a reader missed at its next
#: heartbeat, 3 s apart by default, far beyond ``lockstep_wait_s``; 50 ms here
WRITER_PROFILE = """  <data_writer profile_name="quad_writers" is_default_profile="true">
    <times>
      <heartbeatPeriod><sec>0</sec><nanosec>50000000</nanosec></heartbeatPeriod>
    </times>
  </data_writer>
"""

#: The one transport of every participant of this workspace's graphs on one host (the node
#: processes and the harness): UDP on 127.0.0.1, never shared memory. Fast DDS 2.14's
#: shared-memory transport is not safe against a killed process: a send takes the receiving
#: port's mutex (a boost interprocess mutex, not robust, with a 1 s timed lock), so a process
#: killed while it holds one (sending to another process, or waking on its own port) leaves
#: every later send to that port blocked, for 1 s a try or for good (seen: ``publish`` stuck
#: in ``SharedMemManager::Port::regenerate_port`` -> ``interprocess_mutex::lock``). Measured
#: by ``scripts/benchmark.sh --kill-stress`` (:mod:`quad_bench.kill_stress`, README: the
#: survivors' longest silence of a live peer 4.0 s with shared memory, 20 ms over UDP; in
#: another run two peers on shared memory hung for good). The
#: formation's lock-step speed is the same or better (5 agents one process per node,
#: alternating runs: 1.15, 1.15, 0.84 with shared memory; 1.32, 1.15, 0.91 without). Each
#: participant announces itself to the first 120 participant ports of 127.0.0.1 (rmw's
#: LOCALHOST set-up: 32), so a graph of up to about 115 processes discovers itself whole.
UDP_LOCALHOST_DESCRIPTORS = """  <transport_descriptors>
    <transport_descriptor>
      <transport_id>quad_udp_localhost</transport_id>
      <type>UDPv4</type>
      <maxInitialPeersRange>120</maxInitialPeersRange>
      <interfaceWhiteList><address>127.0.0.1</address></interfaceWhiteList>
    </transport_descriptor>
  </transport_descriptors>
"""
#: ... a participant's use of it (in ``<rtps>``) ...
UDP_LOCALHOST_TRANSPORTS = """      <useBuiltinTransports>false</useBuiltinTransports>
      <userTransports>
        <transport_id>quad_udp_localhost</transport_id>
      </userTransports>
"""
#: ... and its discovery on this host alone, unicast (in ``<builtin>``)
UDP_LOCALHOST_LOCATORS = """        <metatrafficUnicastLocatorList>
          <locator><udpv4><address>127.0.0.1</address></udpv4></locator>
        </metatrafficUnicastLocatorList>
        <initialPeersList>
          <locator><udpv4><address>127.0.0.1</address></udpv4></locator>
        </initialPeersList>
"""

#: the participant of a graph on this host
LOCALHOST_PARTICIPANT = """  <participant profile_name="quad_localhost" is_default_profile="true">
    <rtps>
""" + UDP_LOCALHOST_TRANSPORTS + """      <builtin>
""" + UDP_LOCALHOST_LOCATORS + """      </builtin>
    </rtps>
  </participant>
"""


def graph_profile(participant_xml=LOCALHOST_PARTICIPANT):
    """
    Return the Fast DDS profile of a graph's processes.

    :param participant_xml: the participant profile (default: discovery on this host, UDP on
        127.0.0.1; a host plan's: :meth:`quad_bringup.hosts.HostPlan.participant_xml`).
    :returns: str (XML).
    """
    return ('<?xml version="1.0" encoding="UTF-8" ?>\n<profiles xmlns="http://www.eprosima.com/'
            'XMLSchemas/fastRTPS_Profiles">\n' + WRITER_PROFILE + UDP_LOCALHOST_DESCRIPTORS
            + participant_xml + '</profiles>\n')


#: the profile of every graph on this host, and of the harness's own participant (rmw_fastrtps
#: takes it as it is with ``ROS_AUTOMATIC_DISCOVERY_RANGE=SYSTEM_DEFAULT``)
GRAPH_PROFILE = graph_profile()

#: the most processes of one graph on this host (120 participant ports, room for a ``ros2``
#: CLI tool, its daemon and a recorder of one's own)
GRAPH_PARTICIPANTS_MAX = 112


#: where :func:`harness_profile_path` writes :data:`GRAPH_PROFILE` for the harness's process
HARNESS_PROFILE_PATH = os.path.join(tempfile.gettempdir(), 'quad_harness_fastdds.xml')

#: the file names of the profiles :func:`isolated_env` writes for a graph's processes
GRAPH_PROFILE_NAME = 'fastdds_graph.xml'
#: ... and for a host plan's processes (its discovery and lease added)
PLAN_PROFILE_NAME = 'fastdds_graph_discovery_server.xml'

#: profiles of this workspace's own, with discovery on this host: a harness whose process
#: started with one of them (a flight tool started by a test or by another harness) takes
#: :data:`GRAPH_PROFILE` (:func:`quad_bringup.domains.domain_context`)
OWN_PROFILE_NAMES = (GRAPH_PROFILE_NAME, PLAN_PROFILE_NAME,
                     os.path.basename(HARNESS_PROFILE_PATH))


def harness_profile_path():
    """
    Return the path of :data:`GRAPH_PROFILE`, written (whole): :data:`HARNESS_PROFILE_PATH`.

    :returns: str.
    """
    return write_whole(HARNESS_PROFILE_PATH, GRAPH_PROFILE)


def write_whole(path, text):
    """
    Write ``text`` to ``path`` atomically: a process reading it meanwhile sees it whole.

    :param path: file path.
    :param text: str.
    :returns: ``path``.
    """
    tmp = '%s.%d' % (path, os.getpid())
    with open(tmp, 'w') as f:
        f.write(text)
    os.replace(tmp, path)
    return path


def isolated_env(domain_id, base=None, participants=0, profile_dir=None,
                 participant_xml=None):
    """
    Return an environment for a graph in its own ROS domain, discovery kept to this host.

    :data:`GRAPH_PROFILE` (UDP on 127.0.0.1 alone, no shared memory; the writers' heartbeat),
    with ``ROS_AUTOMATIC_DISCOVERY_RANGE=SYSTEM_DEFAULT`` so that rmw_fastrtps leaves it as
    it is (its LOCALHOST set-up would add shared memory). The profile is written to
    ``profile_dir`` (default: the temporary folder) and named by
    ``FASTRTPS_DEFAULT_PROFILES_FILE``.

    :param domain_id: ROS_DOMAIN_ID.
    :param base: environment to start from (default: this process's).
    :param participants: DDS participants the graph will have (one per process; up to
        :data:`GRAPH_PARTICIPANTS_MAX`).
    :param profile_dir: folder for the Fast DDS profile.
    :param participant_xml: a participant profile for the graph's profile (a host plan's
        discovery, :meth:`quad_bringup.hosts.HostPlan.participant_xml`), or None.
    :returns: dict.
    :raises quad_core.config.ConfigError: for more participants than discover each other.
    """
    if participants > GRAPH_PARTICIPANTS_MAX:
        raise ConfigError('a graph of %d processes on one host: at most %d discover each other '
                          '(quad_bringup.procs.UDP_LOCALHOST_DESCRIPTORS: 120 participant '
                          'ports, room for ros2 tools)' % (participants, GRAPH_PARTICIPANTS_MAX))
    env = dict(os.environ if base is None else base)
    env['ROS_DOMAIN_ID'] = str(domain_id)
    env['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'SYSTEM_DEFAULT'
    profile_dir = profile_dir or tempfile.gettempdir()
    os.makedirs(profile_dir, exist_ok=True)
    name, text = GRAPH_PROFILE_NAME, GRAPH_PROFILE
    if participant_xml:
        name, text = PLAN_PROFILE_NAME, graph_profile(participant_xml)
    path = write_whole(os.path.join(profile_dir, name), text)   # another run may read it
    env[PROFILES_ENV] = os.path.abspath(path)
    env['PYTHONUNBUFFERED'] = '1'

    env.setdefault('RCUTILS_COLORIZED_OUTPUT', '0')
    return env


def cpu_seconds_by_group(stopped=None):
    """
    Return CPU seconds (user + system) per process group, over all live processes.

    One pass over ``/proc``, so a node started through ``ros2 run`` (its own group, with the
    ``ros2`` wrapper) counts as one.

    :param stopped: optional set, filled with the groups that have a stopped process (state
        ``T``: SIGSTOP).
    :returns: dict pgid -> seconds.
    """
    tick = os.sysconf('SC_CLK_TCK')
    out = {}
    for pid in os.listdir('/proc'):
        if not pid.isdigit():
            continue
        try:
            with open('/proc/%s/stat' % pid) as f:
                fields = f.read().rsplit(')', 1)[1].split()
        except OSError:
            continue
        g = int(fields[2])
        out[g] = out.get(g, 0.0) + (int(fields[11]) + int(fields[12])) / tick
        if stopped is not None and fields[0] == 'T':
            stopped.add(g)
    return out


class Process:
    """
    A started node process with its log file.

    :param argv: command.
    :param env: environment.
    :param log_path: file receiving stdout and stderr.
    :param append: append to the log (a respawned process) instead of starting it anew.
    """

    def __init__(self, argv, env, log_path, append=False):
        self.argv = argv
        self.log_path = log_path
        self._log = open(log_path, 'ab' if append else 'wb')
        self.popen = subprocess.Popen(argv, env=env, stdout=self._log,
                                      stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                                      start_new_session=True)

    @property
    def pid(self):
        """Process id."""
        return self.popen.pid

    def poll(self):
        """Return the exit status or None while running."""
        return self.popen.poll()

    def signal(self, sig):
        """Send a signal to the process group."""
        try:
            os.killpg(self.popen.pid, sig)
        except ProcessLookupError:
            pass

    def log_text(self):
        """Return what the process printed so far."""
        if not self._log.closed:
            self._log.flush()
        with open(self.log_path, 'rb') as f:
            return f.read().decode('utf-8', 'replace')

    def close(self):
        """Close the log file."""
        self._log.close()


def stop_all(procs, timeout_s=5.0):
    """
    Stop processes: SIGINT, then SIGTERM, then SIGKILL, each with a timeout.

    :param procs: iterable of :class:`Process`.
    :param timeout_s: wait per stage, or a tuple of three waits (after SIGINT, SIGTERM,
        SIGKILL).
    :returns: dict pid -> exit status.
    """
    procs = list(procs)
    waits = tuple(timeout_s) if isinstance(timeout_s, (tuple, list)) else (timeout_s,) * 3
    for sig, wait_s in zip((signal.SIGINT, signal.SIGTERM, signal.SIGKILL), waits):
        alive = [p for p in procs if p.poll() is None]
        if not alive:
            break
        for p in alive:
            p.signal(sig)
            p.signal(signal.SIGCONT)    # a stopped (SIGSTOP) process takes its signal now
        deadline = time.monotonic() + wait_s
        while time.monotonic() < deadline and any(p.poll() is None for p in alive):
            time.sleep(0.05)
    out = {}
    for p in procs:
        try:
            out[p.pid] = p.popen.wait(timeout=waits[-1])
        except subprocess.TimeoutExpired:
            out[p.pid] = None
        p.close()
    return out


def stop_by_group(procs, groups, timeout_s=5.0):
    """
    Stop processes group by group (:func:`stop_all` on each group in turn).

    :param procs: dict name -> :class:`Process` (a name not in it is skipped).
    :param groups: list of lists of names.
    :param timeout_s: as for :func:`stop_all`.
    :returns: dict name -> exit status.
    """
    status = {}
    for group in groups:
        some = {n: procs[n] for n in group if n in procs}
        by_pid = stop_all(some.values(), timeout_s)
        status.update({n: by_pid[p.pid] for n, p in some.items()})
    return status
