# The digraph sweep (scripts/offline.sh --scenario formation --sweep-graphs 20 --seed 1) as a
# campaign: the default formation over 20 seeded random pairs of digraphs in which the leader
# reaches every agent. scripts/campaign.sh share/quad_campaign/campaigns/graph_pairs.yaml
name: graph_pairs
scenario: formation
duration_s: 20.0
seed: 1
repeat: 20
axes:
  - {name: max_depths, generator: digraph_pair}
metrics: [formation_rms_m, settle_s, estimate_error_m, max_depth, bound_s]
success: {formation_rms_m: 0.02, settle_s: 3.0}
