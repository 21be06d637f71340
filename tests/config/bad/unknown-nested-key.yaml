# error: unknown-nested-key.yaml:3: soil.densty_kg_m3: unknown field `densty_kg_m3`, expected `density_kg_m3` or `size`
soil:
  densty_kg_m3: 1600
