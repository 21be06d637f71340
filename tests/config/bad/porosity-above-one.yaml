# error: porosity-above-one.yaml:4: pack.amount.porosity = 1.2: must be in (0, 1), exclusive
pack:
  amount:
    porosity: 1.2
