# error: bad-pack-amount.yaml:4: pack.amount.volume_fraction: unknown variant `volume_fraction`, expected `count` or `porosity`
pack:
  amount:
    volume_fraction: 0.6
