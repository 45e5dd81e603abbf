# A host plan for two real machines (README, "Several machines"): the ground station runs
# the clock, the virtual leader, the topology manager, the recorder and agents 1-2; the second
# machine runs agents 3-5. Start the same flight on both:
#   ground:   ./scripts/fly.sh --plan <this file> --host ground --domain-id 42
#   vehicles: ./scripts/fly.sh --plan <this file> --host vehicles --domain-id 42
discovery: multicast          # or: server (then set discovery_server.address below)
discovery_server:
  host: ground                # starts fast-discovery-server
  address: 192.168.1.10       # the ground station's address as the vehicles reach it
  port: 11811
start_timeout_s: 120          # the ground waits this long for every node of the plan
hosts:
  ground: [clock, leader, topology, recorder, agent 1..2]
  vehicles: [agent 3..5]
