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
  # The calibrated bubbles (docs/STUDY.md, issue 11, frozen in session 7): frictionless
  # 2.5 mm bubbles injected at the source's full rate with overlaps up to 0.9 R (the
  # step, safety 0.283 of the base, is inside the 0.4 these need). Everything else is
  # MODEL.md's; the program's own defaults stay MODEL.md's (docs/MODEL-NOTES.md).
  bubble.size.radius_m: 0.0025
  contacts.bubble_bubble.friction: 0
  contacts.bubble_bubble.rolling_friction: 0
  contacts.soil_bubble.friction: 0
  contacts.soil_bubble.rolling_friction: 0
  contacts.bubble_wall.friction: 0
  contacts.bubble_wall.rolling_friction: 0
  sparge.max_injection_overlap_fraction: 0.9
  # the source's 100,000 vented per case: about 1.5 s of sparging for the 0.45 row as
  # published, several seconds for denser beds, whose nozzles admit fewer bubbles
  # (docs/STUDY.md "The count vented"; the 0.41 bed vented 15,463 by 1.2 s)
  sparge.max_vented: 100000
  sparge.max_time_s: 10.0

axes:
  - key: nozzle.size_m
    name: nozzle
    values:
      - [0.01, 0.01, 0.01]
      - [0.02, 0.02, 0.01]
      - [0.04, 0.04, 0.01]

seeds: [42, 43]
