# error: wrong-type-count.yaml:4: pack.amount.count: expected a whole number >= 0
pack:
  amount:
    count: -5
