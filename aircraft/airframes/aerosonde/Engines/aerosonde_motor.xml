<?xml version="1.0"?>
<!--
  Electric motor of the flightworthy "aerosonde" model.

  Data: Beard & McLain, "Small Unmanned Aircraft: Theory and Practice", Princeton
  University Press, 2012 (ISBN 978-0-691-14921-9), propulsion model of the authors'
  second-edition supplement (McLain's propeller/motor addendum, Appendix E Table E.1 values
  as distributed in github.com/randybeard/mavsim_public,
  mavsim_python/parameters/aerosonde_parameters.py, commit 5a55fc6f):
    12-cell battery, V_max = 3.7 V x 12 = 44.4 V; K_V = 145 rpm/V (K_Q = K_V' = 0.0659 N m/A);
    R_motor = 0.042 ohm; no-load current i0 = 1.5 A; 20 in propeller.

  JSBSim's electric engine delivers throttle x rated power to the propeller at any rpm.
  The rated power below is the shaft power of the book's motor model at full voltage with
  the book's propeller at Va = 25 m/s (torque balance K_Q((V - K_V w)/R - i0) = Q_prop(w):
  6260 rpm, 1190 W; 1420 W at 20 m/s, 1580 W at 15 m/s), rounded to 1200 W.
  Computed for this project; written from the numbers above, not copied from any model.
-->
<electric_engine name="aerosonde_motor">
  <power unit="WATTS"> 1200.0 </power>
</electric_engine>
