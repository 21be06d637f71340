# error: yaml-syntax.yaml:3:
soil:
  size: [kind: monosize
