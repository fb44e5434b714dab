# The planner's trust weight w_T (eq. 25, planner.selection.trust_weight; shipped value 8):
# how much the predicted trust of a candidate counts against its distance to the pilot's own
# primitive. 0 leaves the trust-aware planner with the trust-dependent optimiser weights only
# (eqs. 37-38). Schema: docs/cluster.md, "Sweeps".
#   orchestration/trustfly sweep orchestration/sweeps/trust_weight.yaml --jobs 2
name: trust_weight
description: Method effect against the planner's trust weight w_T (eq. 25)
parameters:
  planner.selection.trust_weight: [0, 1, 2, 5, 10]
forests: [sparse, medium, dense]
pilots: 5                     # synthetic pilots 1..5
seeds: 1                      # forests per pilot and density (seed = pilot)
pilot_styles: [gap]
methods: [trust-aware, trust-unaware]
