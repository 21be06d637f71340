# error: unknown-drag-model.yaml:3: water.drag: unknown variant `schiller_naumann`, expected `stokes`
water:
  drag: schiller_naumann
