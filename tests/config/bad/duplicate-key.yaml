# error: duplicate-key.yaml:3: key `seed` is given twice
seed: 1
seed: 2
