# A study small enough for CI (seconds per case): a 200-grain sample of 2.5 mm
# grains in a 6 x 4 x 10 cm box, sparged for 0.01 s, two nozzle widths times two
# replicate seeds. The two nozzle widths of one seed share their settled sample.
#
#   sparge-pipe study plan    pipelines/demo-study.yaml
#   sparge-pipe study run     pipelines/demo-study.yaml       # or --task N
#   sparge-pipe study status  pipelines/demo-study.yaml
#   sparge-pipe study collect pipelines/demo-study.yaml       # out/demo-study/collect/
#
# File format: docs/STUDIES.md.
base:
  seed: 7
  box: {x_m: 0.06, y_m: 0.04, z_m: 0.10}
  water: {surface_z_m: 0.03}
  soil:
    size: {kind: monosize, radius_m: 2.5e-3}
  pack:
    amount: {count: 200}
    region: {z_max_m: 0.02}
  numerics:
    time_step: {mode: auto, safety: 0.25}
  settle:
    max_time_s: 0.01
    min_time_s: 0.005
    checkpoint_interval_s: 1.0
    sampling_margin_radii: 1.0
  sparge:
    injection_interval_s: 2.0e-5
    max_time_s: 0.01
    checkpoint_interval_s: 0.005
    trajectory_every_steps: 50
  output:
    stages: [pack, settle, sparge, analyze]

output_dir: out/demo-study

axes:
  - key: nozzle.size_m
    name: nozzle
    values: [[0.01, 0.01, 0.01], [0.02, 0.01, 0.01]]

seeds: [1, 2]
