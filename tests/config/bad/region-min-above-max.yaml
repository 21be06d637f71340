# error: region-min-above-max.yaml:4: pack.region.z_min_m = 0.5: must be < pack.region.z_max_m = 0.4 (m)
pack:
  region:
    z_min_m: 0.5
    z_max_m: 0.4
