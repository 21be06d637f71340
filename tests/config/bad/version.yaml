# error: version.yaml:2: version = 2: must be 1
version: 2
