# error: empty-stages.yaml:3: output.stages = []: must list at least one stage
output:
  stages: []
