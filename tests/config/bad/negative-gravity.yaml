# error: negative-gravity.yaml:2: gravity_m_s2 = -9.81: must be >= 0 (m/s²)
gravity_m_s2: -9.81
