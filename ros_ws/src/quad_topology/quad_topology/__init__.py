"""Chapter 4 virtual leader node, topology manager node and digraph checks."""
