# JCGM 101:2008 §9.3: calibration of a weight W of nominal mass 100 g against a reference R,
# in air of density rho_a (rho_a0 = 1.2 kg/m^3 is the conventional value).
# Output: deviation of the conventional mass from nominal, in mg:
#   dm = (m_Rc + dm_Rc) * (1 + (rho_a - rho_a0) * (1/rho_W - 1/rho_R)) - m_nom
# Inputs as in JCGM 101 Table 5 (masses in mg, densities in kg/m^3).
name: JCGM 101 9.3 mass calibration
model:
  dm: (m_Rc + dm_Rc) * (1 + (rho_a - 1.2) * (1/rho_W - 1/rho_R)) - 100000
inputs:
  m_Rc:  {dist: normal, mean: 100000.000, sd: 0.050}
  dm_Rc: {dist: normal, mean: 1.234, sd: 0.020}
  rho_a: {dist: uniform, low: 1.10, high: 1.30}
  rho_W: {dist: uniform, low: 7000, high: 9000}
  rho_R: {dist: uniform, low: 7950, high: 8050}
coverage: 0.95
