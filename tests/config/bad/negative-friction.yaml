# error: negative-friction.yaml:5: contacts.bubble_bubble.friction = -0.1: must be >= 0 (dimensionless)
contacts:
  bubble_bubble:
    effective_modulus_pa: 1.0e5
    friction: -0.1
