# error: damping-one.yaml:5: contacts.soil_soil.normal_damping_ratio = 1.0: must be in [0, 1) (dimensionless)
contacts:
  soil_soil:
    effective_modulus_pa: 5.0e7
    normal_damping_ratio: 1.0
