# JCGM 101:2008 ยง9.2.2: additive model Y = X1 + X2 + X3 + X4 with independent Gaussian inputs,
# each N(0, 1). Published (Table 2): y = 0.00, u(y) = 2.00, 95 % interval [-3.92ฬ 3.92].
name: JCGM 101 ผ.2.2 additive model, Gaussian inputs
model: X1 + X2 + X3 + X4
inputs:
  X1: {dist: normal, mean: 0, sd: 1}
  X2: {dist: normal, mean: 0, sd: 1}
  X3: {dist: normal, mean: 0, sd: 1}
  X4: {dist: normal, mean: 0, sd: 1}
coverage: 0.95
