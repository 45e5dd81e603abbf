# The formation over impaired links (quad_topology/links.py): every directed edge delayed by
# 0-5 exchange periods and losing 0-50 % of its samples, three loss seeds per point, the
# default formation file otherwise. scripts/campaign.sh share/quad_campaign/campaigns/links.yaml
name: links
scenario: formation
duration_s: 20.0
seed: 1
repeat: 1
axes:
  - {name: delay_periods, key: links.delay_periods, values: [0, 1, 2, 3, 4, 5]}
  - {name: dropout, key: links.dropout, values: [0.0, 0.1, 0.2, 0.3, 0.4, 0.5]}
  - {name: loss_seed, key: links.seed, values: [1, 2, 3]}
metrics: [formation_rms_m, settle_s, estimate_error_m, bound_s]
success: {formation_rms_m: 0.02, settle_s: 3.0}
