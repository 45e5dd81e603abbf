"""
Every topic name, the topology encoding and the leader-bound names, defined once (no ROS).

Topics of one agent are relative names resolved in its namespace ``/quad<i>``; the functions
here give the absolute names that observers, the recorder and the clock use.
"""

import json

#: the single simulated-time source
CLOCK = '/clock'
#: tf2_msgs/TFMessage, written into the bag by the recorder (``tf_from_odometry``)
TF = '/tf'
#: the virtual leader's state (trajectory_msgs/JointTrajectory)
LEADER_STATE = '/leader/state'
#: the leader's declared bounds (std_msgs/Float64MultiArray, labelled, latched)
LEADER_BOUNDS = '/leader/bounds'
#: the switching schedule (std_msgs/String, JSON of :func:`encode_schedule`, latched)
TOPOLOGY_GRAPHS = '/topology/graphs'
#: the active graph (std_msgs/String, JSON of :func:`encode_current`, latched)
TOPOLOGY_CURRENT = '/topology/current'
#: the recorder's lock-step acknowledgement (rosgraph_msgs/Clock)
RECORDER_ACK = '/recorder/ack'
#: the recorder's readiness (std_msgs/Empty, latched)
RECORDER_READY = '/recorder/ready'
#: the recorder republishes, once per ``snapshot_period_s`` of sim time, the message of each
#: snapshot topic stamped at that instant under this prefix (``/recorder/snapshot/quad1/odom``)
SNAPSHOT_PREFIX = '/recorder/snapshot'
#: the harness observer's readiness (std_msgs/Empty, latched): the clock waits for it
HARNESS_READY = '/harness/ready'
#: the harness observer's lock-step acknowledgement of the odometry it has taken
#: (rosgraph_msgs/Clock): the single-vehicle clock waits for it, so the observer, whose
#: samples make the Chapter 2 and 3 summaries, never falls so far behind that a writer's
#: history drops samples before it takes them
HARNESS_ACK = '/harness/ack'
#: latched rosgraph_msgs/Clock from the harness of the clock's host when a flight has ended,
#: with the flight's last time: the other hosts of a plan then stop their nodes
HARNESS_DONE = '/harness/done'
#: the supervisor's list of nodes that are gone (std_msgs/String, latched): full node names,
#: comma-separated (:mod:`quad_core.liveness`)
GRAPH_GONE = '/graph/gone'
#: visualization_msgs/MarkerArray of the formation (quad_topology markers_node)
MARKERS = '/formation/markers'
#: std_msgs/Float64MultiArray (labelled) of each agent's formation and estimate errors
FORMATION_ERRORS = '/formation/errors'

#: every node's health once per sim second (diagnostic_msgs/DiagnosticArray, :mod:`quad_core.
#: diagnostics`)
DIAGNOSTICS = '/diagnostics'

#: relative per-agent topics
ODOM = 'odom'
CMD_WRENCH = 'cmd_wrench'
ESTIMATE = 'estimate'
REFERENCE = 'reference'
ATTITUDE_ERROR = 'attitude_error'
ADAPTIVE_DIAGNOSTICS = 'adaptive_diagnostics'

#: the world frame (REP 103: ENU)
WORLD_FRAME = 'world'

#: the leader's declared bounds: (parameter name, default, description, the estimator gain
#: that must exceed it). Published on :data:`LEADER_BOUNDS` with these labels.
LEADER_BOUNDS_TABLE = (
    ('accel_bound_mps2', 4.0, "bound on |p0''| per component (m/s^2)", 'beta1'),
    ('jerk_bound_mps3', 8.0, "bound on |p0'''| per component (m/s^3)", 'beta_acc'),
    ('snap_bound_mps4', 16.0, 'bound on the snap per component (m/s^4)', 'beta_jerk'),
    ('snap_rate_bound_mps5', 32.0, "bound on the snap's rate per component (m/s^5)",
     'beta_snap'),
    ('yaw_accel_bound_radps2', 0.0632, "bound on |psi0''| (rad/s^2)", 'beta2'),
    ('yaw_jerk_bound_radps3', 0.0127, "bound on |psi0'''| (rad/s^3)", 'beta_yaw_acc'),
)
LEADER_BOUND_NAMES = tuple(b[0] for b in LEADER_BOUNDS_TABLE)
#: estimator gain -> the leader bound it must exceed
BOUND_FOR_GAIN = {b[3]: b[0] for b in LEADER_BOUNDS_TABLE}


def namespace(i):
    """
    Return the namespace of agent ``i`` (1-based).

    :param i: agent number.
    :returns: e.g. ``/quad1``.
    """
    return '/quad%d' % i


def agent_topic(i, name):
    """
    Return the absolute name of an agent's topic.

    :param i: agent number (1-based).
    :param name: relative topic, e.g. :data:`ODOM`.
    :returns: e.g. ``/quad1/odom``.
    """
    return '%s/%s' % (namespace(i), name)


def body_frame(i):
    """
    Return the body frame of agent ``i`` (REP 105: FLU).

    :param i: agent number.
    :returns: e.g. ``quad1/base_link``.
    """
    return 'quad%d/base_link' % i


def agent_of_topic(topic):
    """
    Return (agent number, relative name) of an absolute agent topic, or None.

    :param topic: e.g. ``/quad3/odom``.
    :returns: (int, str) or None.
    """
    parts = topic.strip('/').split('/')
    if len(parts) == 2 and parts[0].startswith('quad') and parts[0][4:].isdigit():
        return int(parts[0][4:]), parts[1]
    return None


def encode_schedule(n, period_s, graphs):
    """
    Return the JSON text of :data:`TOPOLOGY_GRAPHS`.

    :param n: number of agents.
    :param period_s: switching period (s).
    :param graphs: adjacency matrices (n x n+1, column 0 the leader).
    :returns: str.
    """
    return json.dumps({'n': int(n), 'period_s': float(period_s),
                       'graphs': [[[float(x) for x in row] for row in g] for g in graphs]})


def decode_schedule(text):
    """
    Return (n, period_s, graphs as nested lists) of a :data:`TOPOLOGY_GRAPHS` message.

    :param text: JSON text.
    :returns: tuple.
    :raises ValueError: when malformed.
    """
    doc = json.loads(text)
    try:
        return int(doc['n']), float(doc['period_s']), doc['graphs']
    except (KeyError, TypeError) as exc:
        raise ValueError('malformed schedule: %s' % exc)


def encode_current(index, since_s, adjacency):
    """
    Return the JSON text of :data:`TOPOLOGY_CURRENT`.

    :param index: active graph, 1-based.
    :param since_s: sim time the graph became active (s).
    :param adjacency: its adjacency matrix.
    :returns: str.
    """
    return json.dumps({'index': int(index), 'since_s': float(since_s),
                       'adjacency': [[float(x) for x in row] for row in adjacency]})


def decode_current(text):
    """
    Return (index 1-based, since_s) of a :data:`TOPOLOGY_CURRENT` message.

    :param text: JSON text.
    :returns: tuple.
    :raises ValueError: when malformed.
    """
    doc = json.loads(text)
    try:
        return int(doc['index']), float(doc['since_s'])
    except (KeyError, TypeError) as exc:
        raise ValueError('malformed current graph: %s' % exc)


def snapshot_topic(topic):
    """
    Return the recorder's low-rate mirror of an absolute topic.

    :param topic: e.g. ``/quad1/odom``.
    :returns: e.g. ``/recorder/snapshot/quad1/odom``.
    """
    return SNAPSHOT_PREFIX + topic


def formation_topics(n):
    """
    Return the topics the recorder keeps for ``n`` agents.

    :param n: number of agents.
    :returns: list of str.
    """
    out = [LEADER_STATE, LEADER_BOUNDS, TOPOLOGY_GRAPHS, TOPOLOGY_CURRENT, DIAGNOSTICS]
    for i in range(1, n + 1):
        out += [agent_topic(i, t) for t in (ODOM, CMD_WRENCH, ESTIMATE, ATTITUDE_ERROR)]
    return out
