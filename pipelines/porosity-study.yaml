# The source's porosity study, "as published" (MODEL.md §4, §6): monosize 10 mm
# grains in the 0.6 x 0.12 x 0.8 m box, the grain count of each nominal porosity
# taken the PFC way, (1 - n) x region volume / grain volume, so the beds differ in
# height; each bed is settled, sparged with the current bubble parameters and
# analysed. The porosity reported (study collect) is the one measured in the
# settled bed, never the nominal one.
#
#   sparge-pipe study plan    pipelines/porosity-study.yaml
#   sparge-pipe study run     pipelines/porosity-study.yaml      # or --task N (0..3)
#   scripts/slurm/submit      pipelines/porosity-study.yaml --time=48:00:00
#   sparge-pipe study collect pipelines/porosity-study.yaml      # out/porosity-study/collect/
#
# One soil sample (pack and settle) of this size takes 2-17 minutes at 1 thread on
# a laptop-class core (4,616-6,074 grains settled to equilibrium in 3.4-4.1 s of
# simulated time); sparging to 100,000 vented takes hours per case (BENCHMARKS.md).
# The base, porosity-sample.yaml, is the 0.40 row as a pipeline file of its own.
#
# The "by measured porosity" reading (beds of one height whose measured porosity
# spans the reachable range) is pipelines/porosity-measured-study.yaml.
base: porosity-sample.yaml
output_dir: out/porosity-study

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
  - cases:
      - {name: phi0.30, set: {pack.amount.count: 6074}}
      - {name: phi0.35, set: {pack.amount.count: 5454}}
      - {name: phi0.40, set: {pack.amount.count: 5035}}
      - {name: phi0.45, set: {pack.amount.count: 4616}}
