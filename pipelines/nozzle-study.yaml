# Nozzle sizes at one porosity: the porosity-0.40 sample of the porosity study
# (porosity-sample.yaml, 5,035 grains of 10 mm), sparged from nozzles of 1, 2 and
# 4 cm width (x and y; 1 cm high), with two replicate seeds. `seed` drives every
# random draw (packing and injection), so each seed packs and settles its own
# sample; the three nozzles of one seed share it (a nozzle that cuts the soil out,
# remove_soil, is a sparge key), so the study makes 2 samples for 6 cases.
#
#   sparge-pipe study plan pipelines/nozzle-study.yaml
#   sparge-pipe study run  pipelines/nozzle-study.yaml      # or --task N (0..5)
#   sparge-pipe study collect pipelines/nozzle-study.yaml
base: porosity-sample.yaml
output_dir: out/nozzle-study

set:
  output.stages: [pack, settle, sparge, analyze]

axes:
  - key: sparge.nozzle_size_m
    name: nozzle
    values:
      - [0.01, 0.01, 0.01]
      - [0.02, 0.02, 0.01]
      - [0.04, 0.04, 0.01]

seeds: [42, 43]
