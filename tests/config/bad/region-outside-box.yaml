# error: region-outside-box.yaml:4: pack.region.x_max_m = 0.5: must lie inside the box, in (-0.3, 0.3] (m, from box.x_m)
pack:
  region:
    x_max_m: 0.5
