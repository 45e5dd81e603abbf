"""
QoS profiles of every topic in the workspace, defined once.

* ``/clock``: reliable, keep last 100. The simulators and estimators step on the ticks and
  start at the first one they take, so no tick may be dropped, also when the clock runs up to
  ``lockstep_window_n`` (at most 50) ticks ahead and a reader's queue holds several: a reliable
  keep-last reader drops its oldest samples once its queue is full. A reliable publisher
  still serves rclpy's best-effort time-source subscription.
* State (Odometry) and commands (WrenchStamped): reliable, keep last 100 (1 s at 100 Hz),
  volatile. In lock-step every message carries one control period, so none may be lost: the
  deep history lets a slower observer (a monitor or recorder) keep up with a graph running
  faster than real time (a reliable keep-last writer drops what its history cannot hold).
  Volatile: a late joiner (``ros2 topic echo``, ``ros2 topic hz``, a late ``ros2 bag
  record``) gets the newest samples only, no replay of the last second and no lost-sample
  warning. A volatile writer sends nothing to a reader it has not paired with, so the start
  protocol holds every node's first samples until the nodes that read them in lock-step are
  subscribed and paired (``first_sample_readers``, :class:`quad_core.node_utils.HeldPublisher`;
  the recorder's acknowledgements to the clock too). Receivers order by stamp and ignore what
  is older than what they hold.
* Diagnostics and status: reliable, keep last 10 (recorders and ``ros2 topic echo`` match it).
* Markers (``/formation/markers``) and the markers node's own subscriptions to odometry,
  estimates and leader state: volatile, reliable, keep last 10 (:data:`VIEW_QOS`): a viewer
  wants the newest scene, not a replay of the last second.
* Latched configuration (graph schedule, current graph, leader bounds): reliable, transient
  local, keep last 1.
* Leader state and estimates (JointTrajectory): reliable, volatile, keep last 100. An
  estimator subscribes to a new in-neighbour at the moment the graph switches; in lock-step the
  sender holds each sample until the estimators that take it subscribe
  (:class:`quad_core.receivers.ReceiverGate`), so the exchange loses nothing at a switch; the
  first samples wait as above, also for the estimators of the first digraph.
"""

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

CLOCK_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=100,
                       reliability=ReliabilityPolicy.RELIABLE,
                       durability=DurabilityPolicy.VOLATILE)
STATE_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=100,
                       reliability=ReliabilityPolicy.RELIABLE,
                       durability=DurabilityPolicy.VOLATILE)
COMMAND_QOS = STATE_QOS
STATUS_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10,
                        reliability=ReliabilityPolicy.RELIABLE,
                        durability=DurabilityPolicy.VOLATILE)
LATCHED_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                         reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
ESTIMATE_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=100,
                          reliability=ReliabilityPolicy.RELIABLE,
                          durability=DurabilityPolicy.VOLATILE)
VIEW_QOS = STATUS_QOS
