# error: zero-count.yaml:4: pack.amount.count = 0: must be > 0 (particles)
pack:
  amount:
    count: 0
