# set: contacts.soil_soil.friction=0.2
# set: settle.preparation.friction=0.1
# Sections the file leaves to their defaults can be set key by key (regression:
# `--set contacts.soil_soil.friction=…` used to fail with a missing modulus).
seed: 1
