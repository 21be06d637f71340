# error: empty-dir.yaml:3: output.dir = "": must be a non-empty directory path
output:
  dir: ""
