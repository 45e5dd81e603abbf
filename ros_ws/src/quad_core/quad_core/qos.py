"""
QoS profiles of every topic in the workspace, defined once.

* ``/clock``: reliable, keep last 100. The simulators and estimators step on the ticks and
  start at the first one they take, so no tick may be dropped, also when the clock runs up to
  ``lockstep_window_n`` (at most 50) ticks ahead and a reader's queue holds several: a reliable
  keep-last reader drops its oldest samples once its queue is full. A reliable publisher
  still serves rclpy's best-effort time-source subscription.
* State (Odometry) and commands (WrenchStamped): reliable, keep last 100 (1 s at 100 Hz),
  transient local. In lock-step every message carries one control period, so none may be lost:
  the deep history lets a slower observer (a monitor or recorder) keep up with a graph running
  faster than real time (a reliable keep-last writer drops what its history cannot hold), and
  transient local hands a subscription that matched late (slow discovery at start) the
  messages it missed. Receivers order by stamp and ignore what is older than what they hold.
  (Volatile was tried on 2026-12-14, so that ``ros2 topic echo`` gets no replay: a sample
  published before a reader had matched at start was then lost and stalled lock-step starts
  on a loaded machine; see README, "Topics and messages".)
* Diagnostics and status: reliable, keep last 10 (recorders and ``ros2 topic echo`` match it).
* Markers (``/formation/markers``) and the markers node's own subscriptions to odometry,
  estimates and leader state: volatile, reliable, keep last 10 (:data:`VIEW_QOS`): a viewer
  wants the newest scene, not a replay of the last second.
* Latched configuration (graph schedule, current graph, leader bounds): reliable, transient
  local, keep last 1.
* Leader state and estimates (JointTrajectory): reliable, transient local, keep last 100. An
  estimator subscribes to a new in-neighbour at the moment the graph switches; transient local
  hands it the samples that neighbour published just before the subscription matched, so the
  lock-step exchange loses nothing at a switch. (A sender can also hold a sample until its
  receivers subscribe, :mod:`quad_core.receivers`, off by default: ``receiver_wait_s`` 0.)
"""

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

CLOCK_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=100,
                       reliability=ReliabilityPolicy.RELIABLE,
                       durability=DurabilityPolicy.VOLATILE)
STATE_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=100,
                       reliability=ReliabilityPolicy.RELIABLE,
                       durability=DurabilityPolicy.TRANSIENT_LOCAL)
COMMAND_QOS = STATE_QOS
STATUS_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10,
                        reliability=ReliabilityPolicy.RELIABLE,
                        durability=DurabilityPolicy.VOLATILE)
LATCHED_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                         reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
ESTIMATE_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=100,
                          reliability=ReliabilityPolicy.RELIABLE,
                          durability=DurabilityPolicy.TRANSIENT_LOCAL)
VIEW_QOS = STATUS_QOS
