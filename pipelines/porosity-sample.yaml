# The porosity study's soil sample (MODEL.md §4): 10 mm radius monosize grains in
# the full box (0.6 x 0.12 x 0.8 m), here the porosity-0.40 row of the study,
# 5,035 grains; the settled bed is then about 0.5 m deep under water. The whole
# study (four rows, sparged and analysed) is pipelines/porosity-study.yaml, whose
# base this file is.
#
# Run:   sparge-pipe run --config pipelines/porosity-sample.yaml
# Other rows of the study (0.30, 0.35, 0.45 use 6,074, 5,454, 4,616 grains):
#        sparge-pipe run --config pipelines/porosity-sample.yaml \
#          --set pack.amount.count=6074 --set output.dir=out/porosity-0.30
#
# The porosity is measured in the settled sample (sampling box away from walls and
# bed surface), never taken from the requested value. The pack region reaches above
# the box top (z_max_m 1.2) so that random sequential addition has room to place
# every grain (about 24 % of the region is solid); soil sees no top wall and falls
# into the box when gravity starts.
version: 1
seed: 42

box:
  x_m: 0.6
  y_m: 0.12
  z_m: 0.8

soil:
  density_kg_m3: 1650
  size:
    kind: monosize
    radius_m: 0.01

pack:
  amount:
    count: 5035
  region:
    z_min_m: 0.0
    z_max_m: 1.2

numerics:
  # dt = 0.2 sqrt(m / k_n) (the issue's benchmark setting) = 0.283 sqrt(m_c / k_n)
  # for two equal grains, about 1.9e-5 s here (restitution error a few %, see
  # BENCHMARKS.md); use the default 0.05 for a reference run.
  time_step:
    mode: auto
    safety: 0.283

settle:
  ratio_limit: 1.0e-5
  max_time_s: 10.0

output:
  dir: out/porosity-0.40
  stages: [pack, settle]
