# Electrical power and resistance from one voltage reading V and one current reading I taken
# through a shunt with calibration factor k (two outputs from the same draws). The voltage is a
# reading with Gaussian repeatability plus the rectangular resolution of the display (a sum of
# terms); the current reading and the shunt factor drift with the same temperature (correlated).
# Units: V, A, W, ohm.
name: power and resistance from V and I
model:
  P: V * I * k
  R: V / (I * k)
inputs:
  V: [{dist: normal, mean: 10.0, sd: 0.02}, {dist: uniform, low: -0.005, high: 0.005}]
  I: {dist: normal, mean: 2.0, sd: 0.01}
  k: {dist: normal, mean: 1.0, sd: 0.002}
correlation:
  - [I, k, 0.5]
coverage: 0.95
lambda: {P: 19.8}
