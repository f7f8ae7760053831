<?xml version="1.0"?>
<!--
  Fixed-pitch propeller of the flightworthy "aerosonde" model (APC 20x10E class, D = 20 in).

  Data: Beard & McLain, "Small Unmanned Aircraft: Theory and Practice", Princeton
  University Press, 2012 (ISBN 978-0-691-14921-9), second-edition supplement propeller fit
  (github.com/randybeard/mavsim_public, mavsim_python/parameters/aerosonde_parameters.py,
  commit 5a55fc6f):
    C_T(J) = C_T2 J^2 + C_T1 J + C_T0,  C_T2 = -0.1079,  C_T1 = -0.06044,  C_T0 = 0.09357
    C_Q(J) = C_Q2 J^2 + C_Q1 J + C_Q0,  C_Q2 = -0.01664, C_Q1 = 0.004970, C_Q0 = 0.005230
  with J = V / (n D), T = rho n^2 D^4 C_T, Q = rho n^2 D^5 C_Q (n in rev/s), which are JSBSim's
  definitions of C_THRUST and, with C_P = 2 pi C_Q, of C_POWER. The tables below are these
  polynomials evaluated at J = 0.0 ... 1.4 (beyond J ~ 0.7 the propeller windmills;
  JSBSim holds the end value past J = 1.4).

  Propeller inertia is not in the book (chosen here): a 0.1 kg blade pair as a slender rod of
  length D has I = m D^2 / 12 = 0.0022 kg m^2; we use 0.006 kg m^2 (prop plus motor bell, rounded
  up) because JSBSim's engine steady-state search during trim steps the rpm with explicit Euler at
  0.5 s, which diverges near cruise below I ~ 0.0023. It only sets the rpm spin-up time
  (~0.5 s at cruise).
-->
<propeller name="aerosonde_prop">
  <ixx unit="KG*M2"> 0.006 </ixx>
  <diameter unit="IN"> 20.0 </diameter>
  <numblades> 2 </numblades>
  <gearratio> 1.0 </gearratio>

  <table name="C_THRUST" type="internal">
    <tableData>
      0.00   0.09357
      0.10   0.08645
      0.20   0.07717
      0.30   0.06573
      0.40   0.05213
      0.50   0.03638
      0.60   0.01846
      0.70  -0.00161
      0.80  -0.02384
      0.90  -0.04823
      1.00  -0.07477
      1.10  -0.10347
      1.20  -0.13433
      1.30  -0.16735
      1.40  -0.20253
    </tableData>
  </table>

  <table name="C_POWER" type="internal">
    <tableData>
      0.00   0.03286
      0.10   0.03494
      0.20   0.03492
      0.30   0.03282
      0.40   0.02862
      0.50   0.02234
      0.60   0.01396
      0.70   0.00349
      0.80  -0.00907
      0.90  -0.02372
      1.00  -0.04046
      1.10  -0.05930
      1.20  -0.08022
      1.30  -0.10324
      1.40  -0.12834
    </tableData>
  </table>
</propeller>
