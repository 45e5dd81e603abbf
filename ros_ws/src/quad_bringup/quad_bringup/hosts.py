"""
Host plans: which machine runs which node process of a graph (pure: no rclpy).

A plan is a YAML file::

    discovery: multicast          # or: server (Fast DDS Discovery Server)
    discovery_server:             # with discovery: server
      host: ground                # the host that starts fast-discovery-server
      address: 10.77.0.1          # its address, as the other hosts reach it
      port: 11811
    start_timeout_s: 60           # longest wait for every node of the plan to appear
    hosts:
      ground: [clock, leader, topology, recorder]
      a: [agent 1, agent 2]
      b: [agent 3..5]

An entry is a process name of the graph (``clock``, ``sim3``, ``agent2`` in the per-agent
layout), or ``agent N`` / ``agent N..M``: every process of those agents (per node: simulator,
controller and estimator; per agent: the one process). Every process is placed exactly once;
the clock and the recorder share a host (the report is made there, from the bag).
"""

import re

import yaml

from quad_core.config import ConfigError

from .procs import UDP_LOCALHOST_LOCATORS, UDP_LOCALHOST_TRANSPORTS

DISCOVERY_MODES = ('multicast', 'server', 'localhost')
#: the built-in plan of ``scripts/run_ground.sh`` and ``scripts/run_agent.sh N``: one
#: terminal per agent and one for the rest, on this machine
TERMINALS = 'terminals'

#: the three-host plan of the network lab (:mod:`quad_netlab.multihost`): the ground station
#: runs the clock, the leader, the topology manager and the recorder; host a agents 1-2, host
#: b agents 3-5
THREE_HOSTS = {'ground': ['clock', 'leader', 'topology', 'recorder'], 'a': ['agent 1..2'],
               'b': ['agent 3..5']}
#: with a host plan estimators subscribe to the next graph's in-neighbours this long before
#: the switch (sim s): with a discovery server a subscription made at the switch was matched
#: only after the 2 s lock-step wait (endpoint discovery goes through the server)
PLAN_SUBSCRIBE_AHEAD_S = 0.9

#: with a host plan a new subscription's announcement can take seconds to reach the sender:
#: through a discovery server, or when the network lost it (repaired at a later discovery
#: heartbeat; seen with 1 % loss on a link): how long a sender holds a sample for a new
#: receiver's subscription (``receiver_wait_s`` of the estimators and the leader; 1 s
#: otherwise). Through a discovery server with the machine's cores busy the writer paired
#: with an estimator's new subscription 2.0 s after it was made, and once the subscription
#: was still not listed with its node 4.2 s after (3 s then let the sample go out without
#: it). Not much longer: every agent waits meanwhile (10 s
#: made a host that rejoined after a partition stall the others)
PLAN_RECEIVER_WAIT_S = 5.0
#: with a host plan, every lock-step wait of the graph (``lockstep_wait_s`` of the simulators,
#: the estimators and the clock; 2 s otherwise): longer than the senders' hold above, or a
#: simulator steps on without the command of a switching instant while its estimator's
#: neighbour is still held for a new subscription, and the graph no longer equals the
#: offline run (seen: late commands at the switch where the hold took 3.1 s)
PLAN_LOCKSTEP_WAIT_S = 6.0
#: Fast DDS Discovery Server's default port
DISCOVERY_SERVER_PORT = 11811
#: the GUID prefix of ``fast-discovery-server -i 0`` (printed by it at start)
SERVER_PREFIX = '44.53.00.5f.45.50.52.4f.53.49.4d.41'
SUPER_CLIENT_XML = """\
          <discoveryProtocol>SUPER_CLIENT</discoveryProtocol>
          <discoveryServersList>
            <RemoteServer prefix="%(prefix)s">
              <metatrafficUnicastLocatorList>
                <locator><udpv4><address>%(address)s</address><port>%(port)d</port></udpv4>
                </locator>
              </metatrafficUnicastLocatorList>
            </RemoteServer>
          </discoveryServersList>
"""
#: the participants of a plan: a host that stops answering (dead, or cut off) leaves the
#: others' graph after LEASE_S (Fast DDS's default lease is 20 s), and comes back once it
#: announces itself again
LEASE_S = 1.5
PARTICIPANT_XML = """\
  <participant profile_name="quad_plan_participant" is_default_profile="true">
    <rtps>
%(transports)s\
      <builtin>
        <discovery_config>
%(discovery)s\
          <leaseDuration><sec>1</sec><nanosec>500000000</nanosec></leaseDuration>
          <leaseAnnouncement><sec>0</sec><nanosec>300000000</nanosec></leaseAnnouncement>
        </discovery_config>
%(locators)s\
      </builtin>
    </rtps>
  </participant>
"""
_AGENTS = re.compile(r'^agent\s+(\d+)(?:\s*\.\.\s*(\d+))?$')


class HostPlan:
    """
    A validated host plan for one graph.

    :param hosts: dict host -> list of process names, in the plan's order.
    :param discovery: one of :data:`DISCOVERY_MODES`.
    :param server: (host, address, port) of the discovery server, or None.
    :param start_timeout_s: longest wait for every node to appear (wall s).
    :param path: where the plan came from (for messages).
    """

    def __init__(self, hosts, discovery='multicast', server=None, start_timeout_s=60.0,
                 path='<plan>'):
        self.hosts = hosts
        self.discovery = discovery
        self.server = server
        self.start_timeout_s = float(start_timeout_s)
        self.path = path
        self._host_of = {p: h for h, procs in hosts.items() for p in procs}

    def host_of(self, name):
        """
        Return the host of process ``name``.

        :param name: process name.
        :returns: str.
        """
        return self._host_of[name]

    @property
    def report_host(self):
        """Return the host that runs the clock (and the recorder): it makes the report."""
        return self._host_of['clock']

    def check_host(self, host):
        """
        Raise :class:`ConfigError` unless ``host`` is one of the plan's hosts.

        :param host: host name.
        """
        if host not in self.hosts:
            raise ConfigError('host plan %s: no host %r (hosts: %s)'
                              % (self.path, host, ', '.join(self.hosts)))

    def ros_env(self):
        """
        Return the discovery variables every process of the plan gets.

        Multicast: ``ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET`` (Jazzy's default). Server and
        localhost: the range ``SYSTEM_DEFAULT``, so that rmw_fastrtps leaves the Fast DDS
        profile's discovery and transport (:meth:`participant_xml`) alone. Never shared
        memory (``FASTDDS_BUILTIN_TRANSPORTS=UDPv4``; localhost: the profile's UDP on
        127.0.0.1): a killed process can leave a shared-memory port locked
        (:data:`quad_bringup.procs.UDP_LOCALHOST_DESCRIPTORS`).

        :returns: dict.
        """
        if self.discovery == 'localhost':
            return {'ROS_AUTOMATIC_DISCOVERY_RANGE': 'SYSTEM_DEFAULT'}
        udp = {'FASTDDS_BUILTIN_TRANSPORTS': 'UDPv4'}
        if self.discovery == 'server':
            return dict(udp, ROS_AUTOMATIC_DISCOVERY_RANGE='SYSTEM_DEFAULT')
        return dict(udp, ROS_AUTOMATIC_DISCOVERY_RANGE='SUBNET')

    def participant_xml(self):
        """
        Return the Fast DDS participant profile of the plan's processes.

        A lease of :data:`LEASE_S`. With a discovery server every participant is a
        ``SUPER_CLIENT`` of it: a plain client (what ``ROS_DISCOVERY_SERVER`` makes) learns
        only the endpoints of the topics it uses itself, and the lock-step start and the
        liveness checks read the graph (who publishes a topic, which nodes exist). The
        server's GUID prefix is the one ``fast-discovery-server -i 0`` takes. Localhost: UDP
        on 127.0.0.1 alone, as a graph on one host (:data:`quad_bringup.procs.GRAPH_PROFILE`).

        :returns: str (XML).
        """
        local = {'transports': '', 'locators': '', 'discovery': ''}
        if self.discovery == 'localhost':
            local.update(transports=UDP_LOCALHOST_TRANSPORTS, locators=UDP_LOCALHOST_LOCATORS)
        if self.discovery != 'server':
            return PARTICIPANT_XML % local
        _, address, port = self.server
        return PARTICIPANT_XML % dict(local, discovery=SUPER_CLIENT_XML % {
            'prefix': SERVER_PREFIX, 'address': address, 'port': port})


def _expand(entry, graph, where):
    if not isinstance(entry, str):
        raise ConfigError('%s: entries are node names or "agent N[..M]" (got %r)'
                          % (where, entry))
    text = entry.strip()
    m = _AGENTS.match(text)
    if m:
        lo = int(m.group(1))
        hi = int(m.group(2) or lo)
        out = []
        for k in range(lo, hi + 1):
            procs = [s.name for s in graph.nodes if s.agent == k]
            if not procs:
                raise ConfigError('%s: the graph has no agent %d (entry %r)' % (where, k, entry))
            out += procs
        return out
    if text not in graph.names:
        raise ConfigError('%s: the graph has no node %r (its nodes: %s)'
                          % (where, entry, ', '.join(graph.names)))
    return [text]


def _discovery_server(raw, path, hosts, placed):
    """
    Return a plan's discovery server, (host, address, port), from ``discovery_server``.

    :raises ConfigError: naming the key at fault.
    """
    ds = raw.get('discovery_server')
    if not isinstance(ds, dict) or 'address' not in ds:
        raise ConfigError('host plan %s: discovery: server needs discovery_server.address '
                          '(the server host\'s address as the others reach it)' % path)
    s_host = ds.get('host', placed['clock'])
    if s_host not in hosts:
        raise ConfigError('host plan %s: discovery_server.host %r is not a host of the plan'
                          % (path, s_host))
    try:
        port = int(ds.get('port', DISCOVERY_SERVER_PORT))
    except (TypeError, ValueError):
        port = -1
    if not 0 < port < 65536:
        raise ConfigError('host plan %s: discovery_server.port must be a UDP port (got %r)'
                          % (path, ds.get('port')))
    return (s_host, str(ds['address']), port)


def plan_from_dict(raw, graph, path='<plan>'):
    """
    Validate a host plan against a graph.

    :param raw: the parsed YAML (dict).
    :param graph: :class:`quad_bringup.graph.GraphSpec`.
    :param path: the plan's file name, for messages.
    :returns: HostPlan.
    :raises ConfigError: naming the key, entry or node at fault.
    """
    if not isinstance(raw, dict):
        raise ConfigError('host plan %s: a mapping with key hosts expected' % path)
    unknown = set(raw) - {'hosts', 'discovery', 'discovery_server', 'start_timeout_s'}
    if unknown:
        raise ConfigError('host plan %s: unknown key(s) %s' % (path, sorted(unknown)))
    hosts_raw = raw.get('hosts')
    if not isinstance(hosts_raw, dict) or not hosts_raw:
        raise ConfigError('host plan %s: key hosts must map host names to lists of nodes'
                          % path)
    hosts, placed = {}, {}
    for host, entries in hosts_raw.items():
        where = 'host plan %s, hosts.%s' % (path, host)
        if not isinstance(host, str) or not re.match(r'^[A-Za-z0-9_-]+$', host):
            raise ConfigError('host plan %s: host name %r must be letters, digits, _ or -'
                              % (path, host))
        if not isinstance(entries, list):
            raise ConfigError('%s: a list of nodes expected (got %r)' % (where, entries))
        hosts[host] = []
        for e in entries:
            for name in _expand(e, graph, where):
                if name in placed:
                    raise ConfigError('host plan %s: node %s is placed twice (hosts %s and %s)'
                                      % (path, name, placed[name], host))
                placed[name] = host
                hosts[host].append(name)
    missing = [n for n in graph.names if n not in placed]
    if missing:
        raise ConfigError('host plan %s: node(s) %s placed on no host'
                          % (path, ', '.join(missing)))
    if 'recorder' in placed and placed['recorder'] != placed['clock']:
        raise ConfigError('host plan %s: the recorder must run on the clock\'s host %s (the '
                          'report is made there from the bag), not on %s'
                          % (path, placed['clock'], placed['recorder']))
    discovery = raw.get('discovery', 'multicast')
    if discovery not in DISCOVERY_MODES:
        raise ConfigError('host plan %s: discovery must be one of %s (got %r)'
                          % (path, DISCOVERY_MODES, discovery))
    server = _discovery_server(raw, path, hosts, placed) if discovery == 'server' else None
    timeout = raw.get('start_timeout_s', 60.0)
    if isinstance(timeout, bool) or not isinstance(timeout, (int, float)) or not timeout > 0:
        raise ConfigError('host plan %s: start_timeout_s must be a positive number of seconds '
                          '(got %r)' % (path, timeout))
    return HostPlan(hosts, discovery, server, timeout, path)


def load_plan(path, graph):
    """
    Read and validate a host plan file.

    :param path: YAML file, or :data:`TERMINALS` for the built-in plan (:func:`terminals_plan`).
    :param graph: the graph it places.
    :returns: HostPlan.
    :raises ConfigError: for an unreadable or invalid plan.
    """
    if path == TERMINALS:
        return terminals_plan(graph)
    try:
        with open(path) as f:
            raw = yaml.safe_load(f)
    except (OSError, yaml.YAMLError) as exc:
        raise ConfigError('host plan %s: %s' % (path, exc))
    return plan_from_dict(raw, graph, path)


def terminals_plan(graph):
    """
    Return the plan of one terminal per agent (``agentN``) and one for the rest (``ground``).

    Discovery on this machine only (``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST``).

    :param graph: GraphSpec.
    :returns: HostPlan.
    """
    agents = sorted({s.agent for s in graph.nodes if s.agent})
    hosts = {'ground': [s.name for s in graph.nodes if not s.agent]}
    hosts.update({'agent%d' % k: ['agent %d' % k] for k in agents})
    return plan_from_dict({'hosts': hosts, 'discovery': 'localhost', 'start_timeout_s': 300},
                          graph, TERMINALS)


def missing_nodes(graph, plan, seen):
    """
    Return the graph's ROS nodes not seen yet, with their hosts.

    :param graph: GraphSpec.
    :param plan: HostPlan, or None (every node on this host: ``'local'``).
    :param seen: set of full ROS node names seen in the domain.
    :returns: list of (full name, host), in start order.
    """
    return [(r, plan.host_of(s.name) if plan else 'local') for s in graph.nodes
            for r in s.ros_names() if r not in seen]
