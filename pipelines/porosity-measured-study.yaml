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
# development machine yet; whether 0.38 is reachable in this box (walls
# loosen the bed) is to be measured (the range was measured on a 400-grain sample).
base: porosity-sample.yaml
output_dir: out/porosity-measured-study

set:
  output.stages: [pack, settle, sparge, analyze]

axes:
  - zip:
      - {key: settle.target_porosity.porosity, name: phi, values: [0.38, 0.41, 0.44, 0.47]}
      - {key: pack.amount.count, name: "", values: [6394, 6085, 5775, 5466]}
