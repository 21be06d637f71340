# The source's porosity study "by measured porosity": beds of one height (about
# 0.60 m, the height of the 5,035-grain bed at its measured porosity 0.48) whose
# measured porosity spans the reachable range (docs/STUDIES.md) in four steps, each
# reached by settle.target_porosity (bisection on the preparation friction, within
# ±0.005 in the sampling box). The count of each row keeps the height:
# N = (1 - n) x 0.60 m x 0.6 m x 0.12 m / (4/3 pi (0.01 m)^3).
#
#   sparge-pipe study run pipelines/porosity-measured-study.yaml    # or --task N (0..3)
#
# Each sample is several settle runs (trials), each a few minutes at 1 thread at
# this size (a 4,616-6,074-grain bed settles in 2-17 min): not run on the
# development machine yet as a study; each row's first sample was made with
# scripts/calibrate samples mNNN (docs/STUDY.md): 0.38 is reachable in this box.
base: porosity-sample.yaml
output_dir: out/porosity-measured-study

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
  - zip:
      - {key: settle.target_porosity.porosity, name: phi, values: [0.38, 0.41, 0.44, 0.47]}
      - {key: pack.amount.count, name: "", values: [6394, 6085, 5775, 5466]}
      # 6,394 grains fill 31 % of the usual pack region, past what random sequential
      # addition places in its tries: the 0.38 row packs in a taller one
      - {key: pack.region.z_max_m, name: "", values: [1.4, 1.2, 1.2, 1.2]}
