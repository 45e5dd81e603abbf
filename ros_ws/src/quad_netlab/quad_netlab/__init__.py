"""The network lab: several hosts on one machine (namespaces, veth, link delay and loss)."""
