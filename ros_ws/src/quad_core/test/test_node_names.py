"""The full node names a node sees in its domain (quad_core.liveness)."""

from quad_core.liveness import full_name, node_names_in_domain


def test_full_names_of_the_nodes_in_the_domain():
    class Node:
        def get_node_names_and_namespaces(self):
            return [('sim_node', '/quad1'), ('harness', '/'), ('leader_node', '/leader/')]

    assert full_name('/', 'harness') == '/harness'
    assert node_names_in_domain(Node()) == {'/quad1/sim_node', '/harness', '/leader/leader_node'}
