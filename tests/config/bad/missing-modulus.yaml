# error: missing-modulus.yaml:3: contacts.soil_wall: missing field `effective_modulus_pa`
contacts:
  soil_wall:
    friction: 0.2
