# error: nozzle-outside-box.yaml:3: nozzle.center_xy_m = [0.3, 0.0]: the nozzle must lie inside the box
nozzle:
  center_xy_m: [0.3, 0.0]
