# The small default pipeline of `scripts/demo`: the whole job on a small scene.
# pack 160 monosize grains of 10 mm radius (the study's grain) in a narrow box
# (0.24 x 0.08 x 0.3 m), settle them in water, sparge 1 mm bubbles from the
# nozzle for 0.08 s, analyze.
#
# Run:   scripts/demo                      (release build, output in out/demo)
#   or:  sparge-pipe run --config pipelines/demo.yaml
#        sparge-pipe run --config pipelines/demo.yaml --set sparge.max_time_s=0.2
#
# Sized for a couple of minutes on 2 cores: the grains start low (a short fall),
# their contacts are ten times softer than MODEL.md's (E* = 5 MPa: overlaps stay
# below 0.1 % of a radius, the time step is 3 times longer), the time step uses
# safety 0.2 (restitution within about 2.6 %, BENCHMARKS.md),
# the water surface sits just above the bed so bubbles vent soon. Everything not
# written here takes the MODEL.md defaults (src/config/schema.rs): `sparge-pipe
# config defaults --config pipelines/demo.yaml` prints the fully resolved
# configuration, each key with its unit and meaning; `sparge-pipe inspect --config
# out/demo/settle.h5` the one an output file was made with.
version: 1
seed: 42

box:
  x_m: 0.24
  y_m: 0.08
  z_m: 0.3

water:
  surface_z_m: 0.085

soil:
  density_kg_m3: 1650
  size:
    kind: monosize
    radius_m: 0.01

contacts:
  soil_soil:
    effective_modulus_pa: 5.0e6
  soil_wall:
    effective_modulus_pa: 5.0e6

pack:
  amount:
    count: 160
  region:
    z_max_m: 0.25

numerics:
  time_step:
    mode: auto
    safety: 0.2

settle:
  ratio_limit: 1.0e-5
  max_time_s: 3.0
  # The bed is only a few grains deep: sample porosity 1.5 radii from the walls.
  sampling_margin_radii: 1.5
  # Settle with low sliding friction first (denser, as a sand poured in water),
  # then with the contact table's mu = 0.4, mu_r = 0.3; without this the bed
  # settles near porosity 0.49. Rolling resistance is kept: it stops grains
  # rocking on the surface, which otherwise delays equilibrium by seconds.
  preparation:
    friction: 0.1
    rolling_friction: 0.3

sparge:
  max_time_s: 0.08
  checkpoint_interval_s: 0.02
  trajectory_every_steps: 50   # fine sampling for the demo's short run

output:
  dir: out/demo
  stages: [pack, settle, sparge, analyze]
