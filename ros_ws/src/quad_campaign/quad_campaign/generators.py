"""
Named generators of campaign axes: they draw a part of a formation file (no ROS).

Each takes the run's document (changed in place), the campaign's random generator and its
options, and returns the value the table keeps for the run.
"""

import numpy as np

from quad_topology.graphs import depth, random_reaching_graph


def digraph_pair(doc, rng, count=2):
    """
    Draw ``count`` digraphs in which the leader reaches every agent (the file's ``graphs``).

    The draws of the digraph sweep (``scripts/offline.sh --sweep-graphs``, this campaign).

    :param doc: formation document (its ``n`` read, its ``graphs`` set).
    :param rng: numpy Generator.
    :param count: digraphs in the switching schedule.
    :returns: the largest depth (hops from the leader) of each digraph, list of int.
    """
    graphs = [random_reaching_graph(int(doc['n']), rng) for _ in range(int(count))]
    doc['graphs'] = [g.tolist() for g in graphs]
    return [int(max(depth(g))) for g in graphs]


def initial_box(doc, rng, low=(-2.0, -2.0, -1.0), high=(2.0, 2.0, 1.0), yaw=0.0):
    """
    Draw every agent's initial position uniformly in a box, and its yaw in [-yaw, yaw].

    :param doc: formation document (``agents.initial_position_m`` and ``initial_yaw_rad`` set).
    :param rng: numpy Generator.
    :param low: the box's lower corner (m).
    :param high: its upper corner (m).
    :param yaw: largest initial yaw magnitude (rad).
    :returns: the positions, list of [x, y, z].
    """
    n = int(doc['n'])
    p = rng.uniform(np.asarray(low, float), np.asarray(high, float), size=(n, 3))
    doc.setdefault('agents', {})['initial_position_m'] = p.tolist()
    if yaw:
        doc['agents']['initial_yaw_rad'] = rng.uniform(-yaw, yaw, size=n).tolist()
    return p.round(6).tolist()


#: generator name -> function(doc, rng, **options) -> table value
GENERATORS = {'digraph_pair': digraph_pair, 'initial_box': initial_box}
