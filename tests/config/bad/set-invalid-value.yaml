# set: pack.amount.count=0
# error: --set pack.amount.count=0: pack.amount.count = 0: must be > 0 (particles)
pack:
  amount:
    count: 2000
