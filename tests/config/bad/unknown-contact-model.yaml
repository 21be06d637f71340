# error: unknown-contact-model.yaml:3: contacts.model: unknown variant `hertz_mindlin`, expected `rolling_resistance_linear`
contacts:
  model: hertz_mindlin
