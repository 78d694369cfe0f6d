# The patagium's materials: CalculiX's neo-Hookean law (*HYPERELASTIC, NEO HOOKE) for each of the model's
# element sets, SKIN, LIG_ELASTIC (the propatagial ligament's pars elastica) and LIG_COLLAGEN (its collagen
# ends). Read by fem::read_patagium_materials (src/fem/patagium_materials.h); docs/patagium.md tells more.
#
# Units: mm, N, MPa (N/mm^2), the units of every FEM model of ivorybill.
#
# Each material is given by its shear modulus mu_mpa and its bulk modulus k_mpa, the two constants the law
# itself takes (C10 = mu / 2, D1 = 2 / K), so that the model holds exactly the numbers written here. Young's
# modulus and Poisson's ratio would be converted on the way, and near incompressibility Poisson's ratio hides
# the bulk modulus in its third decimal: 0.49 is K = 49.7 mu, 0.495 is K = 99.7 mu.
#
# No modulus has been published for the propatagium: every value here is an estimate ([E]).
units: mm, N, MPa
SKIN:
  mu_mpa: 0.2
  k_mpa: 10.0  # 50 mu: nearly incompressible, an initial Poisson's ratio of 0.49
  source: >-
    [E] stand-in: bat wing skin, whose toe region is "hundreds of kilopascals" (Skulborstad, Swartz &
    Goulbourne 2015, Bioinspir. Biomim. 10:036004); mu 0.2 MPa is an estimate, not a measurement of a bird's
    patagium. K = 50 mu.
LIG_ELASTIC:
  mu_mpa: 0.333333333333333  # E / 3 for E = 1 MPa, nearly incompressible
  k_mpa: 16.6666666666667    # 50 mu
  source: >-
    [E] the pars elastica of the propatagial ligament (Brown, Baumel & Klemm 1995, J. Morphol.,
    doi 10.1002/jmor.1052250108, describe it; no modulus of it is published): E ~ 1 MPa, an estimate for elastin-rich tissue. K = 50 mu.
LIG_COLLAGEN:
  mu_mpa: 100.0
  k_mpa: 5000.0  # 50 mu
  source: >-
    [E] the ligament's collagen ends: held to 500 x the skin's shear modulus so that the tangent stays well
    conditioned; collagen itself is near 1 GPa. K = 50 mu.
