<?xml version="1.0"?>
<!--
  flightworthy "aerosonde": a small electric fixed-wing UAV (11 kg, cruise 25 m/s) written for
  this project from published data. Not copied from any other model file.

  DATA SOURCE (every number below unless marked "chosen here")
    R. W. Beard and T. W. McLain, "Small Unmanned Aircraft: Theory and Practice",
    Princeton University Press, 2012, ISBN 978-0-691-14921-9: the Aerosonde model of
    chapter 4 (force and moment equations 4.6-4.19) and Appendix E. We use the authors'
    SECOND-EDITION parameter set (updated Appendix E Tables E.1/E.2, mass 11.0 kg, with the
    propeller/motor addendum by McLain), as distributed by the authors in
    github.com/randybeard/mavsim_public, mavsim_python/parameters/aerosonde_parameters.py
    (commit 5a55fc6f3ed442bc10861be0001b753ebb4a78b8). The first-edition print lists
    m = 13.5 kg with a different linear aerodynamic set (CL_alpha = 3.45) and a k_motor thrust
    model that has no propeller map, so it was not used.

    mass and geometry: m = 11.0 kg; Jx = 0.8244, Jy = 1.135, Jz = 1.759, Jxz = 0.1204 kg m^2;
      S = 0.55 m^2, b = 2.8956 m, c = 0.18994 m, e = 0.9, AR = b^2/S = 15.245
    longitudinal (per rad): CL0 = 0.23, CL_alpha = 5.61, CL_q = 7.95, CL_de = 0.13;
      CD0 = 0.043, CD_de = 0.0135, CD_q = 0; Cm0 = 0.0135, Cm_alpha = -2.74, Cm_q = -38.21,
      Cm_de = -0.99; stall blend M = 50, alpha0 = 0.47 rad
    lateral (per rad): CY_beta = -0.98, CY_p = 0, CY_r = 0, CY_da = 0.075, CY_dr = 0.19;
      Cl_beta = -0.13, Cl_p = -0.51, Cl_r = 0.25, Cl_da = 0.17, Cl_dr = 0.0024;
      Cn_beta = 0.073, Cn_p = 0.069, Cn_r = -0.095, Cn_da = -0.011, Cn_dr = -0.069
    propulsion: Engines/aerosonde_motor.xml and Engines/aerosonde_prop.xml (data cited there).

  HOW THE BOOK'S MODEL MAPS ONTO JSBSIM
    * Lift (book eq. 4.9-4.10): CL(alpha) = (1 - sigma) (CL0 + CL_alpha alpha)
        + sigma 2 sign(alpha) sin^2(alpha) cos(alpha), sigma = (1 + e^{-M(a - a0)} + e^{M(a + a0)})
        / ((1 + e^{-M(a - a0)}) (1 + e^{M(a + a0)})); plus CL_q c/(2V) q + CL_de de.
    * Drag (book eq. 4.11, the quadratic polar): CD = CD_p + (CL0 + CL_alpha alpha)^2 / (pi e AR)
        + CD_de |de|. The supplement sets CD_p = 0, which leaves only induced drag (L/D ~ 80);
        we use its CD0 = 0.043 as the parasitic term CD_p (chosen here), giving L/D_max ~ 16.
    * Coefficients are about the centre of gravity, so the aerodynamic reference point is put at
      the CG; the thrust line runs through the CG along body x (pusher propeller aft).
    * Lift and drag act in JSBSim's wind axes, side force and moments in body axes; for the small
      sideslip of coordinated flight these equal the book's stability/body axes.
    * Sign conventions equal the book's and JSBSim's: +elevator (trailing edge down) pitches nose
      down, +aileron rolls right, +rudder yaws nose left.
    * Surface travel (chosen here, not in the book): elevator, aileron and rudder +-30 deg.
      The elevator limit, not the stall blend, sets the minimum trim speed (~16 m/s at sea level).
    * Ground contacts are three simple bogeys under the fuselage and two wing-tip points so JSBSim
      has a valid gear set; the project's plant detects terrain strike itself.
-->
<fdm_config name="aerosonde" version="2.0" release="ALPHA"
    xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
    xsi:noNamespaceSchemaLocation="http://jsbsim.sourceforge.net/JSBSim.xsd">

  <fileheader>
    <author> flightworthy project </author>
    <filecreationdate> 2026-12-13 </filecreationdate>
    <version> 1.0 </version>
    <description> Aerosonde-class small electric UAV after Beard and McLain (2012), 2nd-edition data </description>
    <reference refID="ISBN 978-0-691-14921-9" author="R. W. Beard, T. W. McLain"
               title="Small Unmanned Aircraft: Theory and Practice" date="2012"/>
  </fileheader>

  <metrics>
    <wingarea unit="M2"> 0.55 </wingarea>
    <wingspan unit="M"> 2.8956 </wingspan>
    <chord unit="M"> 0.18994 </chord>
    <htailarea unit="M2"> 0.0 </htailarea>
    <htailarm unit="M"> 0.0 </htailarm>
    <vtailarea unit="M2"> 0.0 </vtailarea>
    <vtailarm unit="M"> 0.0 </vtailarm>
    <!-- Structural frame: x aft, y right, z up. AERORP = CG because the book's moment
         coefficients are about the CG. -->
    <location name="AERORP" unit="M">
      <x> 0.60 </x> <y> 0.0 </y> <z> 0.0 </z>
    </location>
    <location name="EYEPOINT" unit="M">
      <x> 0.20 </x> <y> 0.0 </y> <z> 0.05 </z>
    </location>
    <location name="VRP" unit="M">
      <x> 0.60 </x> <y> 0.0 </y> <z> 0.0 </z>
    </location>
  </metrics>

  <!-- ixz = integral(x z dm); with x aft and z up in the structural frame this equals the book's
       body-axis Jxz (x forward, z down), hence negated_crossproduct_inertia="false". -->
  <mass_balance negated_crossproduct_inertia="false">
    <ixx unit="KG*M2"> 0.8244 </ixx>
    <iyy unit="KG*M2"> 1.135 </iyy>
    <izz unit="KG*M2"> 1.759 </izz>
    <ixy unit="KG*M2"> 0.0 </ixy>
    <ixz unit="KG*M2"> 0.1204 </ixz>
    <iyz unit="KG*M2"> 0.0 </iyz>
    <emptywt unit="KG"> 11.0 </emptywt>
    <location name="CG" unit="M">
      <x> 0.60 </x> <y> 0.0 </y> <z> 0.0 </z>
    </location>
  </mass_balance>

  <ground_reactions>
    <contact type="BOGEY" name="NOSE">
      <location unit="M"> <x> 0.20 </x> <y> 0.0 </y> <z> -0.25 </z> </location>
      <static_friction> 0.8 </static_friction>
      <dynamic_friction> 0.5 </dynamic_friction>
      <rolling_friction> 0.05 </rolling_friction>
      <spring_coeff unit="N/M"> 2000.0 </spring_coeff>
      <damping_coeff unit="N/M/SEC"> 150.0 </damping_coeff>
      <max_steer unit="DEG"> 0.0 </max_steer>
      <brake_group> NONE </brake_group>
      <retractable> 0 </retractable>
    </contact>
    <contact type="BOGEY" name="LEFT_MAIN">
      <location unit="M"> <x> 0.70 </x> <y> -0.25 </y> <z> -0.25 </z> </location>
      <static_friction> 0.8 </static_friction>
      <dynamic_friction> 0.5 </dynamic_friction>
      <rolling_friction> 0.05 </rolling_friction>
      <spring_coeff unit="N/M"> 3000.0 </spring_coeff>
      <damping_coeff unit="N/M/SEC"> 200.0 </damping_coeff>
      <max_steer unit="DEG"> 0.0 </max_steer>
      <brake_group> NONE </brake_group>
      <retractable> 0 </retractable>
    </contact>
    <contact type="BOGEY" name="RIGHT_MAIN">
      <location unit="M"> <x> 0.70 </x> <y> 0.25 </y> <z> -0.25 </z> </location>
      <static_friction> 0.8 </static_friction>
      <dynamic_friction> 0.5 </dynamic_friction>
      <rolling_friction> 0.05 </rolling_friction>
      <spring_coeff unit="N/M"> 3000.0 </spring_coeff>
      <damping_coeff unit="N/M/SEC"> 200.0 </damping_coeff>
      <max_steer unit="DEG"> 0.0 </max_steer>
      <brake_group> NONE </brake_group>
      <retractable> 0 </retractable>
    </contact>
    <contact type="STRUCTURE" name="LEFT_WING_TIP">
      <location unit="M"> <x> 0.60 </x> <y> -1.4478 </y> <z> 0.0 </z> </location>
      <static_friction> 1.0 </static_friction>
      <dynamic_friction> 1.0 </dynamic_friction>
      <spring_coeff unit="N/M"> 3000.0 </spring_coeff>
      <damping_coeff unit="N/M/SEC"> 200.0 </damping_coeff>
    </contact>
    <contact type="STRUCTURE" name="RIGHT_WING_TIP">
      <location unit="M"> <x> 0.60 </x> <y> 1.4478 </y> <z> 0.0 </z> </location>
      <static_friction> 1.0 </static_friction>
      <dynamic_friction> 1.0 </dynamic_friction>
      <spring_coeff unit="N/M"> 3000.0 </spring_coeff>
      <damping_coeff unit="N/M/SEC"> 200.0 </damping_coeff>
    </contact>
  </ground_reactions>

  <propulsion>
    <engine file="aerosonde_motor">
      <thruster file="aerosonde_prop">
        <sense> 1 </sense>
        <location unit="M"> <x> 1.20 </x> <y> 0.0 </y> <z> 0.0 </z> </location>
        <orient unit="DEG"> <roll> 0.0 </roll> <pitch> 0.0 </pitch> <yaw> 0.0 </yaw> </orient>
      </thruster>
    </engine>
  </propulsion>

  <!-- Normalized commands (-1..1) plus the trim inputs JSBSim's trimmer drives, scaled to
       surface deflections in radians. No actuator dynamics: the book models none. -->
  <flight_control name="aerosonde">
    <!-- Motor current limit. JSBSim's electric engine delivers throttle x rated power at any
         rpm, i.e. unbounded torque P/omega near zero rpm (JSBSim divides by 1 rad/s at rest).
         Scaling the power by min(1, max(omega, 1 rad/s) / 300 rad/s) turns that into a torque
         limit of throttle x 1200 W / 300 rad/s = throttle x 4.0 N m below 2865 rpm, i.e. a
         current limit K_Q i = 0.0659 N m/A x 61 A (chosen here; a typical ESC/battery limit).
         It lets the propeller spin up from rest and JSBSim's trim find the engine's steady
         state; at cruise rpm (~5000) the factor is 1. -->
    <channel name="Throttle">
      <fcs_function name="fcs/throttle-pos-norm">
        <function>
          <product>
            <property> fcs/throttle-cmd-norm </property>
            <min>
              <value> 1.0 </value>
              <quotient>
                <max>
                  <value> 1.0 </value>
                  <product> <property> propulsion/engine/propeller-rpm </property> <value> 0.10471976 </value> </product>
                </max>
                <value> 300.0 </value>
              </quotient>
            </min>
          </product>
        </function>
        <clipto> <min> 0.0 </min> <max> 1.0 </max> </clipto>
        <output> fcs/throttle-pos-norm </output>
      </fcs_function>
    </channel>

    <channel name="Pitch">
      <summer name="fcs/pitch-trim-sum">
        <input> fcs/elevator-cmd-norm </input>
        <input> fcs/pitch-trim-cmd-norm </input>
        <clipto> <min> -1.0 </min> <max> 1.0 </max> </clipto>
      </summer>
      <aerosurface_scale name="fcs/elevator-control">
        <input> fcs/pitch-trim-sum </input>
        <range> <min> -0.5236 </min> <max> 0.5236 </max> </range>
        <output> fcs/elevator-pos-rad </output>
      </aerosurface_scale>
    </channel>

    <channel name="Roll">
      <summer name="fcs/roll-trim-sum">
        <input> fcs/aileron-cmd-norm </input>
        <input> fcs/roll-trim-cmd-norm </input>
        <clipto> <min> -1.0 </min> <max> 1.0 </max> </clipto>
      </summer>
      <aerosurface_scale name="fcs/left-aileron-control">
        <input> fcs/roll-trim-sum </input>
        <range> <min> -0.5236 </min> <max> 0.5236 </max> </range>
        <output> fcs/left-aileron-pos-rad </output>
      </aerosurface_scale>
      <aerosurface_scale name="fcs/right-aileron-control">
        <input> -fcs/roll-trim-sum </input>
        <range> <min> -0.5236 </min> <max> 0.5236 </max> </range>
        <output> fcs/right-aileron-pos-rad </output>
      </aerosurface_scale>
    </channel>

    <channel name="Yaw">
      <summer name="fcs/rudder-command-sum">
        <input> fcs/rudder-cmd-norm </input>
        <input> fcs/yaw-trim-cmd-norm </input>
        <clipto> <min> -1.0 </min> <max> 1.0 </max> </clipto>
      </summer>
      <aerosurface_scale name="fcs/rudder-control">
        <input> fcs/rudder-command-sum </input>
        <range> <min> -0.5236 </min> <max> 0.5236 </max> </range>
        <output> fcs/rudder-pos-rad </output>
      </aerosurface_scale>
    </channel>
  </flight_control>

  <aerodynamics>
    <!-- Helpers, evaluated before the axes. -->
    <function name="aero/aerosonde/exp-pos">
      <description> e^{-M (alpha - alpha0)}, M = 50, alpha0 = 0.47 rad </description>
      <exp>
        <product>
          <value> -50.0 </value>
          <difference> <property> aero/alpha-rad </property> <value> 0.47 </value> </difference>
        </product>
      </exp>
    </function>
    <function name="aero/aerosonde/exp-neg">
      <description> e^{M (alpha + alpha0)} </description>
      <exp>
        <product>
          <value> 50.0 </value>
          <sum> <property> aero/alpha-rad </property> <value> 0.47 </value> </sum>
        </product>
      </exp>
    </function>
    <function name="aero/aerosonde/sigma">
      <description> stall blending function sigma(alpha), book eq. 4.10 </description>
      <quotient>
        <sum>
          <value> 1.0 </value>
          <property> aero/aerosonde/exp-pos </property>
          <property> aero/aerosonde/exp-neg </property>
        </sum>
        <product>
          <sum> <value> 1.0 </value> <property> aero/aerosonde/exp-pos </property> </sum>
          <sum> <value> 1.0 </value> <property> aero/aerosonde/exp-neg </property> </sum>
        </product>
      </quotient>
    </function>
    <function name="aero/aerosonde/CL-linear">
      <description> CL0 + CL_alpha alpha = 0.23 + 5.61 alpha </description>
      <sum>
        <value> 0.23 </value>
        <product> <value> 5.61 </value> <property> aero/alpha-rad </property> </product>
      </sum>
    </function>

    <axis name="LIFT">
      <function name="aero/force/lift_alpha">
        <description> (1 - sigma)(CL0 + CL_alpha alpha) + sigma 2 sign(a) sin^2(a) cos(a) </description>
        <product>
          <property> aero/qbar-psf </property>
          <property> metrics/Sw-sqft </property>
          <sum>
            <product>
              <difference> <value> 1.0 </value> <property> aero/aerosonde/sigma </property> </difference>
              <property> aero/aerosonde/CL-linear </property>
            </product>
            <product>
              <value> 2.0 </value>
              <property> aero/aerosonde/sigma </property>
              <abs> <sin> <property> aero/alpha-rad </property> </sin> </abs>
              <sin> <property> aero/alpha-rad </property> </sin>
              <cos> <property> aero/alpha-rad </property> </cos>
            </product>
          </sum>
        </product>
      </function>
      <function name="aero/force/lift_q">
        <description> CL_q = 7.95 times c/(2V) q </description>
        <product>
          <property> aero/qbar-psf </property>
          <property> metrics/Sw-sqft </property>
          <property> aero/ci2vel </property>
          <property> velocities/q-aero-rad_sec </property>
          <value> 7.95 </value>
        </product>
      </function>
      <function name="aero/force/lift_elevator">
        <description> CL_de = 0.13 </description>
        <product>
          <property> aero/qbar-psf </property>
          <property> metrics/Sw-sqft </property>
          <property> fcs/elevator-pos-rad </property>
          <value> 0.13 </value>
        </product>
      </function>
    </axis>

    <axis name="DRAG">
      <function name="aero/force/drag_parasitic">
        <description> CD_p = CD0 = 0.043 </description>
        <product>
          <property> aero/qbar-psf </property>
          <property> metrics/Sw-sqft </property>
          <value> 0.043 </value>
        </product>
      </function>
      <function name="aero/force/drag_induced">
        <description> (CL0 + CL_alpha alpha)^2 / (pi e AR), pi e AR = pi 0.9 15.245 = 43.10 </description>
        <product>
          <property> aero/qbar-psf </property>
          <property> metrics/Sw-sqft </property>
          <pow> <property> aero/aerosonde/CL-linear </property> <value> 2.0 </value> </pow>
          <value> 0.023199 </value>
        </product>
      </function>
      <function name="aero/force/drag_elevator">
        <description> CD_de = 0.0135 times |de| </description>
        <product>
          <property> aero/qbar-psf </property>
          <property> metrics/Sw-sqft </property>
          <abs> <property> fcs/elevator-pos-rad </property> </abs>
          <value> 0.0135 </value>
        </product>
      </function>
    </axis>

    <axis name="SIDE">
      <function name="aero/force/side_beta">
        <description> CY_beta = -0.98 </description>
        <product>
          <property> aero/qbar-psf </property>
          <property> metrics/Sw-sqft </property>
          <property> aero/beta-rad </property>
          <value> -0.98 </value>
        </product>
      </function>
      <function name="aero/force/side_aileron">
        <description> CY_da = 0.075 </description>
        <product>
          <property> aero/qbar-psf </property>
          <property> metrics/Sw-sqft </property>
          <property> fcs/left-aileron-pos-rad </property>
          <value> 0.075 </value>
        </product>
      </function>
      <function name="aero/force/side_rudder">
        <description> CY_dr = 0.19 </description>
        <product>
          <property> aero/qbar-psf </property>
          <property> metrics/Sw-sqft </property>
          <property> fcs/rudder-pos-rad </property>
          <value> 0.19 </value>
        </product>
      </function>
    </axis>

    <axis name="ROLL">
      <function name="aero/moment/roll_beta">
        <description> Cl_beta = -0.13 </description>
        <product>
          <property> aero/qbar-psf </property>
          <property> metrics/Sw-sqft </property>
          <property> metrics/bw-ft </property>
          <property> aero/beta-rad </property>
          <value> -0.13 </value>
        </product>
      </function>
      <function name="aero/moment/roll_p">
        <description> Cl_p = -0.51 times b/(2V) p </description>
        <product>
          <property> aero/qbar-psf </property>
          <property> metrics/Sw-sqft </property>
          <property> metrics/bw-ft </property>
          <property> aero/bi2vel </property>
          <property> velocities/p-aero-rad_sec </property>
          <value> -0.51 </value>
        </product>
      </function>
      <function name="aero/moment/roll_r">
        <description> Cl_r = 0.25 times b/(2V) r </description>
        <product>
          <property> aero/qbar-psf </property>
          <property> metrics/Sw-sqft </property>
          <property> metrics/bw-ft </property>
          <property> aero/bi2vel </property>
          <property> velocities/r-aero-rad_sec </property>
          <value> 0.25 </value>
        </product>
      </function>
      <function name="aero/moment/roll_aileron">
        <description> Cl_da = 0.17 </description>
        <product>
          <property> aero/qbar-psf </property>
          <property> metrics/Sw-sqft </property>
          <property> metrics/bw-ft </property>
          <property> fcs/left-aileron-pos-rad </property>
          <value> 0.17 </value>
        </product>
      </function>
      <function name="aero/moment/roll_rudder">
        <description> Cl_dr = 0.0024 </description>
        <product>
          <property> aero/qbar-psf </property>
          <property> metrics/Sw-sqft </property>
          <property> metrics/bw-ft </property>
          <property> fcs/rudder-pos-rad </property>
          <value> 0.0024 </value>
        </product>
      </function>
    </axis>

    <axis name="PITCH">
      <function name="aero/moment/pitch_basic">
        <description> Cm0 + Cm_alpha alpha = 0.0135 - 2.74 alpha </description>
        <product>
          <property> aero/qbar-psf </property>
          <property> metrics/Sw-sqft </property>
          <property> metrics/cbarw-ft </property>
          <sum>
            <value> 0.0135 </value>
            <product> <value> -2.74 </value> <property> aero/alpha-rad </property> </product>
          </sum>
        </product>
      </function>
      <function name="aero/moment/pitch_q">
        <description> Cm_q = -38.21 times c/(2V) q </description>
        <product>
          <property> aero/qbar-psf </property>
          <property> metrics/Sw-sqft </property>
          <property> metrics/cbarw-ft </property>
          <property> aero/ci2vel </property>
          <property> velocities/q-aero-rad_sec </property>
          <value> -38.21 </value>
        </product>
      </function>
      <function name="aero/moment/pitch_elevator">
        <description> Cm_de = -0.99 </description>
        <product>
          <property> aero/qbar-psf </property>
          <property> metrics/Sw-sqft </property>
          <property> metrics/cbarw-ft </property>
          <property> fcs/elevator-pos-rad </property>
          <value> -0.99 </value>
        </product>
      </function>
    </axis>

    <axis name="YAW">
      <function name="aero/moment/yaw_beta">
        <description> Cn_beta = 0.073 </description>
        <product>
          <property> aero/qbar-psf </property>
          <property> metrics/Sw-sqft </property>
          <property> metrics/bw-ft </property>
          <property> aero/beta-rad </property>
          <value> 0.073 </value>
        </product>
      </function>
      <function name="aero/moment/yaw_p">
        <description> Cn_p = 0.069 times b/(2V) p </description>
        <product>
          <property> aero/qbar-psf </property>
          <property> metrics/Sw-sqft </property>
          <property> metrics/bw-ft </property>
          <property> aero/bi2vel </property>
          <property> velocities/p-aero-rad_sec </property>
          <value> 0.069 </value>
        </product>
      </function>
      <function name="aero/moment/yaw_r">
        <description> Cn_r = -0.095 times b/(2V) r </description>
        <product>
          <property> aero/qbar-psf </property>
          <property> metrics/Sw-sqft </property>
          <property> metrics/bw-ft </property>
          <property> aero/bi2vel </property>
          <property> velocities/r-aero-rad_sec </property>
          <value> -0.095 </value>
        </product>
      </function>
      <function name="aero/moment/yaw_aileron">
        <description> Cn_da = -0.011 </description>
        <product>
          <property> aero/qbar-psf </property>
          <property> metrics/Sw-sqft </property>
          <property> metrics/bw-ft </property>
          <property> fcs/left-aileron-pos-rad </property>
          <value> -0.011 </value>
        </product>
      </function>
      <function name="aero/moment/yaw_rudder">
        <description> Cn_dr = -0.069 </description>
        <product>
          <property> aero/qbar-psf </property>
          <property> metrics/Sw-sqft </property>
          <property> metrics/bw-ft </property>
          <property> fcs/rudder-pos-rad </property>
          <value> -0.069 </value>
        </product>
      </function>
    </axis>
  </aerodynamics>
</fdm_config>
