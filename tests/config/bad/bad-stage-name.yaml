# error: bad-stage-name.yaml:3: output.stages[1]: unknown variant `bake`, expected
output:
  stages: [pack, bake]
