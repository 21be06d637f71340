# error: settle-damping.yaml:3: settle.local_damping = 1.0: must be in [0, 1)
settle:
  local_damping: 1.0
