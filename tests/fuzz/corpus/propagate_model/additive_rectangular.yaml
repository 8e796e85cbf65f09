# JCGM 101:2008 §9.2.3: additive model Y = X1 + X2 + X3 + X4 with independent rectangular inputs
# of expectation 0 and standard deviation 1, i.e. R(-sqrt(3), sqrt(3)).
# Published (Table 3): GUF [-3.92, 3.92]; MCM [-3.88, 3.88].
name: JCGM 101 9.2.3 additive model, rectangular inputs
model: X1 + X2 + X3 + X4
inputs:
  X1: {dist: uniform, low: -1.7320508075688772, high: 1.7320508075688772}
  X2: {dist: uniform, low: -1.7320508075688772, high: 1.7320508075688772}
  X3: {dist: uniform, low: -1.7320508075688772, high: 1.7320508075688772}
  X4: {dist: uniform, low: -1.7320508075688772, high: 1.7320508075688772}
coverage: 0.95
