# error: bad-enum-tag.yaml:4: soil.size.kind: unknown variant `lognormal`, expected `monosize` or `uniform`
soil:
  size:
    kind: lognormal
    radius_m: 0.001
