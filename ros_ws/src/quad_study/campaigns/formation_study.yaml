# The formation study (scripts/study.sh, quad_study.formation_study): seeded random formations,
# each flown offline with every flight of FLIGHTS. The command sets the formations, the flights,
# the seed and the rate; this file is what it runs on Dask (a local cluster, one worker per core).
name: formation_study
scenario: formation
base: null
set: {study.count: 100, study.seed: 1, study.rate_hz: null}
duration_s: 20.0
runner: quad_study.formation_study:fly_run
axes:
  - {name: formation, key: study.formation, values: [0]}
  - {name: flight, key: study.flight, values: [thesis, thesis_fit, extended]}
metrics: [worst_rms_m, n]
