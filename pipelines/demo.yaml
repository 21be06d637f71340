# The small default pipeline of `scripts/demo`: the whole job on a small scene.
# pack 900 monosize grains of 4 mm radius in a narrow box (0.15 x 0.05 x 0.2 m),
# settle them in water, sparge 1 mm bubbles from the nozzle for 0.08 s, analyze.
#
# Run:   scripts/demo                      (release build, output in out/demo)
#   or:  sparge-pipe run --config pipelines/demo.yaml
#        sparge-pipe run --config pipelines/demo.yaml --set sparge.max_time_s=0.2
#
# Sized for a couple of minutes on 2 cores: the grains start low (a short fall),
# the time step uses safety 0.2 (restitution within about 2.6 %, BENCHMARKS.md),
# the water surface sits 3 cm above the bed so bubbles vent soon. Everything not
# written here takes the MODEL.md defaults (src/config/schema.rs; `sparge-pipe
# inspect` on an output file shows the fully resolved configuration).
version: 1
seed: 42

box:
  x_m: 0.15
  y_m: 0.05
  z_m: 0.2

water:
  surface_z_m: 0.08

soil:
  density_kg_m3: 1650
  size:
    kind: monosize
    radius_m: 0.004

pack:
  amount:
    count: 900
  region:
    z_max_m: 0.13

numerics:
  time_step:
    mode: auto
    safety: 0.2

settle:
  ratio_limit: 1.0e-5
  max_time_s: 3.0
  # Settle with low friction first (denser, as a sand poured in water), then with
  # the contact table's mu = 0.4, mu_r = 0.3; without this the bed settles near 0.49.
  preparation:
    friction: 0.1
    rolling_friction: 0.0

sparge:
  max_time_s: 0.08
  checkpoint_interval_s: 0.02

output:
  dir: out/demo
  stages: [pack, settle, sparge, analyze]
