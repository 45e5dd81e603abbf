"""
The live view: a Foxglove WebSocket client, no ROS in it, sees the flight while it flies.

The flight runs with ``view_port`` (the markers node and the live view node); a client with
the ``websockets`` package connects with the Foxglove WebSocket subprotocol, waits for the
advertised channels, subscribes to the markers and one odometry, and must receive their CDR
bytes with their ROS 2 schemas.

foxglove-sdk 0.30.3 (the newest) can answer a subscribe sent right after a channel's advertise
with the status ``Unknown channel ID: N`` when the machine is busy (its server has not yet
taken in the channel it has just advertised to that client; reproduced outside ROS with 30
channels and three busy processes: 1-2 of 30 subscriptions refused in 4 of 5 runs), and that
subscription is then dead; so the client here, like any robust client, subscribes again when
told so.
"""

import json
import socket
import struct
import threading
import time

import pytest
from websockets.exceptions import WebSocketException
from websockets.sync.client import connect

from quad_bringup.graph import formation_graph
from quad_bringup.harness import Harness
from quad_bringup.observers import FormationObserver

pytestmark = pytest.mark.integration
#: the Foxglove WebSocket subprotocol of foxglove-sdk 0.30 (it refuses foxglove.websocket.v1)
SUBPROTOCOL = 'foxglove.sdk.v1'


def _free_port():
    with socket.socket() as s:
        s.bind(('127.0.0.1', 0))
        return s.getsockname()[1]


#: topics the server must also advertise before the client leaves (the server opens a channel
#: once the topic is in its graph, at its next 0.5 s look)
ADVERTISED = ('/formation/errors', '/quad5/estimate')


def _client(port, want, out, deadline_s=90.0):
    end = time.monotonic() + deadline_s
    while time.monotonic() < end:
        try:
            with connect('ws://127.0.0.1:%d' % port, subprotocols=[SUBPROTOCOL],
                         open_timeout=2) as ws:
                out.pop('error', None)
                _session(ws, want, out, end)
            return
        except OSError as exc:          # not listening yet
            out['error'] = 'never connected: %s' % exc
            time.sleep(0.2)
        except WebSocketException as exc:   # the server went away before the client had all
            out['error'] = 'the session ended early: %r (got %s)' % (
                exc, {t: len(f) for t, f in out.get('got', {}).items()})
            return


def _subscribe(ws, channels, subscribed, topics):
    ws.send(json.dumps({'op': 'subscribe', 'subscriptions': [
        {'id': subscribed[t], 'channelId': channels[t]['id']} for t in topics]}))


def _session(ws, want, out, end):
    channels, subscribed = {}, {}
    out['channels'] = channels
    while time.monotonic() < end:
        try:
            frame = ws.recv(timeout=1.0)
        except TimeoutError:
            continue
        if isinstance(frame, str):
            msg = json.loads(frame)
            out.setdefault('ops', set()).add(msg.get('op'))
            if msg.get('op') == 'advertise':
                channels.update({c['topic']: c for c in msg['channels']})
                new = [t for t in want if t in channels and t not in subscribed]
                for t in new:
                    subscribed[t] = len(subscribed) + 1
                if new:
                    _subscribe(ws, channels, subscribed, new)
            elif msg.get('op') == 'status' and msg.get('message', '').startswith(
                    'Unknown channel ID'):    # the server's race (module docstring)
                out['resubscribed'] = out.get('resubscribed', 0) + 1
                cid = int(msg['message'].rsplit(':', 1)[1])
                _subscribe(ws, channels, subscribed,
                           [t for t in subscribed if channels[t]['id'] == cid])
        elif frame[0] == 1:             # message data: op, subscription id, log time
            sub, log_ns = struct.unpack_from('<IQ', frame, 1)
            topic = [t for t, i in subscribed.items() if i == sub][0]
            out.setdefault('got', {}).setdefault(topic, []).append((log_ns, frame[13:]))
            if all(len(out['got'].get(t, ())) >= 5 for t in want) and all(
                    t in channels for t in ADVERTISED):
                break


def test_a_websocket_client_sees_markers_and_odometry_live(domain_id, tmp_path):
    """
    A Foxglove WebSocket client sees the markers and the odometry while the formation flies.

    Slow: a formation flight with the markers node and the live view's server in it.
    """
    port = _free_port()
    graph = formation_graph(None, 8.0, 1.0, bag_dir=str(tmp_path / 'bag'), layout='per-agent',
                            view_port=port)
    cfg = graph.config['cfg']
    want = ['/formation/markers', '/quad1/odom']
    out = {}
    client = threading.Thread(target=_client, args=(port, want, out), daemon=True)
    with Harness(graph, str(tmp_path), domain_id,
                 FormationObserver(cfg.n, cfg.offsets), progress=False) as h:
        client.start()
        run = h.run(timeout_s=120.0)
        client.join(timeout=30.0)
        log = h.log_text('live_view')
    assert not client.is_alive(), ('the client never got all it wanted', {
        t: len(f) for t, f in out.get('got', {}).items()}, log[-2000:])
    assert run.clock_status == 0 and 'error' not in out, (out.get('error'), log[-2000:])
    ch = out['channels']
    assert {'serverInfo', 'advertise'} <= out['ops']
    assert ch['/formation/markers']['schemaName'] == 'visualization_msgs/msg/MarkerArray'
    assert ch['/quad1/odom']['schemaName'] == 'nav_msgs/msg/Odometry'
    assert ch['/quad1/odom']['encoding'] == 'cdr'
    assert ch['/quad1/odom']['schemaEncoding'] == 'ros2msg'
    assert 'geometry_msgs/PoseWithCovariance pose' in ch['/quad1/odom']['schema']
    assert all(t in ch for t in ADVERTISED)
    for t in want:
        frames = out['got'][t]
        assert len(frames) >= 5
        assert all(data[:2] == b'\x00\x01' for _, data in frames)   # CDR, little endian
        stamps = [ns for ns, _ in frames]
        assert stamps == sorted(stamps) and stamps[-1] <= 8_000_000_000   # sim time
