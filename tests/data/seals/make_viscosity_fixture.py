"""Sea-water viscosity fixture for tests/seals.rs (issue 20).

Writes mitsw_viscosity.csv: the dynamic viscosity of sea water and of salt-free water at the
same temperature from CoolProp's incompressible fluid INCOMP::MITSW (the MIT sea-water
properties of Sharqawy, Lienhard and Zubair 2010, fitted by CoolProp), at 1 atm. The test
compares wavepump's salinity factor mu_sw / mu_w with the ratio of these two columns (the
fixture's own fresh-water values are a coarse fit, within 1 % of IAPWS 2008; the test checks
the fresh water against the IAPWS table instead).

Run:  pip install CoolProp==8.1.0 && python3 make_viscosity_fixture.py
"""
import CoolProp
import CoolProp.CoolProp as CP

rows = []
for t in (10.0, 15.0, 20.0, 25.0, 30.0, 40.0, 60.0, 80.0):
    fresh = CP.PropsSI("V", "T", 273.15 + t, "P", 101325.0, "INCOMP::MITSW[0]")
    for s in (20.0, 35.0, 70.0, 120.0):
        sea = CP.PropsSI("V", "T", 273.15 + t, "P", 101325.0, "INCOMP::MITSW[%g]" % (s / 1000.0))
        rows.append((t, s, sea, fresh))
with open("mitsw_viscosity.csv", "w") as f:
    f.write("# CoolProp %s INCOMP::MITSW at 101325 Pa; script: make_viscosity_fixture.py\n" % CoolProp.__version__)
    f.write("temperature_c,salinity_g_kg,viscosity_pa_s,fresh_viscosity_pa_s\n")
    for r in rows:
        f.write("%g,%g,%.10e,%.10e\n" % r)
