# The small default pipeline of `scripts/demo`: pack then settle 2,500 monosize
# soil grains of 5 mm radius in a narrowed box (0.2 x 0.12 x 0.8 m), in water.
#
# Run:   scripts/demo                      (release build, output in out/demo)
#   or:  sparge-pipe run --config pipelines/demo.yaml
#        sparge-pipe run --config pipelines/demo.yaml --set pack.amount.count=1000
#
# Sized to settle in about a minute on 2 cores: the grains start in the lower half
# of the box (a short fall), the time step uses safety 0.2 (restitution within
# about 2 %, see numerics below) and settling stops at 2 s of simulated time at the
# latest. The bed is then about 9 cm deep. Everything not written here takes the
# MODEL.md defaults (see src/config/schema.rs; `sparge-pipe inspect` on an output
# file shows the fully resolved configuration).
version: 1
seed: 42

box:
  x_m: 0.2
  y_m: 0.12
  z_m: 0.8

soil:
  density_kg_m3: 1650
  size:
    kind: monosize
    radius_m: 0.005

pack:
  amount:
    count: 2500
  # Centres drawn so that each grain lies inside this region; x and y default to
  # the box. About 14 % of the region is solid: RSA places them quickly.
  region:
    z_min_m: 0.0
    z_max_m: 0.2

numerics:
  time_step:
    mode: auto
    safety: 0.2

settle:
  ratio_limit: 1.0e-5
  max_time_s: 2.0
  # Settle with low friction first (denser, as a sand poured in water), then with
  # the contact table's μ = 0.4, μ_r = 0.3; without this the bed settles near 0.49.
  preparation:
    friction: 0.1
    rolling_friction: 0.0

output:
  dir: out/demo
  stages: [pack, settle]
