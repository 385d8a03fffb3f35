<?xml version="1.0"?>
<!--
  The short-range tactical UAV of Prach (METU, 2015), Chapter 7, for JSBSim.

  Mass and inertia: Table 7.2.  Span and speeds: Table 7.1.  Aerodynamics: (7.11),
  (7.13), (7.14) with the derivatives of Table 7.3, written as body-axis forces so
  that X = -D cos(alpha) + L sin(alpha), Z = -D sin(alpha) - L cos(alpha) (the exact
  (7.11), not the small-angle (7.12)) and Y = CY qbar S along body y.
  The rates are nondimensionalised with a fixed reference speed u0 = 40 m/s,
  b/(2 u0) = 0.05375 s and c/(2 u0) = 0.00465 s, as in (7.14) (JSBSim's aero/bi2vel
  would use the current airspeed instead).

  Values the thesis does not give (documented in flightfaux/aircraft/parameters.py,
  whose TacticalUAV must agree with this file; tests/aircraft checks it):
  S = 1.6 m^2, c = 0.372 m, maximum thrust 350 N, surfaces +-25 deg.

  Surfaces (rad): positive elevator = trailing edge down, positive aileron = right
  aileron trailing edge up (right roll), positive rudder = trailing edge left.
  Commands are normalised: fcs/elevator-cmd-norm + fcs/pitch-trim-cmd-norm,
  fcs/aileron-cmd-norm and fcs/rudder-cmd-norm in [-1, 1] map to +-25 deg.

  Thrust: an electric engine with a direct thruster has no dynamics and gives
  thrust = power * throttle * 550 / 745.7 lbf (power in W).  106.68 W makes full
  throttle 350 N.  JSBSim does not clip the throttle: the caller must.
  Engine, thruster, CG and aerodynamic reference point coincide, so thrust and
  aerodynamic forces add no moment.  There are no wheels (the UAV is only flown).
-->
<fdm_config name="tactical_uav" version="2.0" release="BETA"
            xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
            xsi:noNamespaceSchemaLocation="http://jsbsim.sourceforge.net/JSBSim.xsd">

  <fileheader>
    <author>flightfaux</author>
    <description>Tactical fixed-wing UAV of Prach (2015), Ch. 7, Tables 7.1-7.3</description>
    <reference refID="Prach2015" author="A. Prach" date="2015"
               title="Faux-Riccati equation techniques for feedback control of nonlinear
                      and time-varying systems, PhD thesis, METU"/>
  </fileheader>

  <metrics>
    <wingarea unit="M2"> 1.6 </wingarea>
    <wingspan unit="M"> 4.3 </wingspan>
    <chord unit="M"> 0.372 </chord>
    <location name="AERORP" unit="M"> <x> 1.0 </x> <y> 0.0 </y> <z> 0.0 </z> </location>
    <location name="EYEPOINT" unit="M"> <x> 1.0 </x> <y> 0.0 </y> <z> 0.0 </z> </location>
    <location name="VRP" unit="M"> <x> 1.0 </x> <y> 0.0 </y> <z> 0.0 </z> </location>
  </metrics>

  <!-- With negated_crossproduct_inertia="false" JSBSim builds its inertia matrix with
       J[0][2] = J[2][0] = -ixz, the -Jxz of (7.4)-(7.6), so Table 7.2's Jxz goes in as
       printed.  (JSBSim's default, "true", would take ixz as the matrix entry itself.) -->
  <mass_balance negated_crossproduct_inertia="false">
    <!-- Table 7.2 in kg m^2 (37.58, 34.12, 67.04, -6.91), written in slug ft^2 with
         1 slug ft^2 = 1.35581795 kg m^2: JSBSim's own KG*M2 factor (1.35594) is 1e-4 off. -->
    <ixx unit="SLUG*FT2"> 27.71758557 </ixx>
    <iyy unit="SLUG*FT2"> 25.16562053 </iyy>
    <izz unit="SLUG*FT2"> 49.44616649 </izz>
    <ixz unit="SLUG*FT2"> -5.09655445 </ixz>
    <!-- 105 kg; JSBSim's KG factor (2.20462 lb) is 1e-6 off. -->
    <emptywt unit="LBS"> 231.48535686 </emptywt>
    <location name="CG" unit="M"> <x> 1.0 </x> <y> 0.0 </y> <z> 0.0 </z> </location>
  </mass_balance>

  <ground_reactions/>

  <propulsion>
    <engine>
      <electric_engine name="direct_motor">
        <power unit="WATTS"> 106.68001837 </power>
      </electric_engine>
      <thruster>
        <direct name="direct_thrust"/>
        <location unit="M"> <x> 1.0 </x> <y> 0.0 </y> <z> 0.0 </z> </location>
        <orient unit="DEG"> <roll> 0.0 </roll> <pitch> 0.0 </pitch> <yaw> 0.0 </yaw> </orient>
      </thruster>
    </engine>
  </propulsion>

  <flight_control name="tactical_uav">
    <channel name="Pitch">
      <summer name="fcs/elevator-sum-norm">
        <input> fcs/elevator-cmd-norm </input>
        <input> fcs/pitch-trim-cmd-norm </input>
        <clipto> <min> -1.0 </min> <max> 1.0 </max> </clipto>
      </summer>
      <pure_gain name="fcs/elevator-deflection">
        <input> fcs/elevator-sum-norm </input>
        <gain> 0.4363323129985824 </gain>
        <output> fcs/elevator-pos-rad </output>
      </pure_gain>
    </channel>
    <channel name="Roll">
      <summer name="fcs/aileron-sum-norm">
        <input> fcs/aileron-cmd-norm </input>
        <clipto> <min> -1.0 </min> <max> 1.0 </max> </clipto>
      </summer>
      <pure_gain name="fcs/aileron-deflection">
        <input> fcs/aileron-sum-norm </input>
        <gain> 0.4363323129985824 </gain>
        <output> fcs/aileron-pos-rad </output>
      </pure_gain>
    </channel>
    <channel name="Yaw">
      <summer name="fcs/rudder-sum-norm">
        <input> fcs/rudder-cmd-norm </input>
        <clipto> <min> -1.0 </min> <max> 1.0 </max> </clipto>
      </summer>
      <pure_gain name="fcs/rudder-deflection">
        <input> fcs/rudder-sum-norm </input>
        <gain> 0.4363323129985824 </gain>
        <output> fcs/rudder-pos-rad </output>
      </pure_gain>
    </channel>
  </flight_control>

  <aerodynamics>
    <!-- The coefficients of (7.14), Table 7.3; rates in rad/s times b/(2 u0) or c/(2 u0) in s. -->
    <function name="aero/coefficient/CD">
      <description>CD = CD0 + CDalpha alpha + CDde de</description>
      <sum>
        <value> 0.016 </value>
        <product> <value> 0.8 </value> <property> aero/alpha-rad </property> </product>
        <product> <value> 0.0741 </value> <property> fcs/elevator-pos-rad </property> </product>
      </sum>
    </function>
    <function name="aero/coefficient/CL">
      <description>CL = CL0 + CLalpha alpha + CLalphadot c/(2u0) alphadot + CLq c/(2u0) q + CLde de</description>
      <sum>
        <value> 0.1 </value>
        <product> <value> 11.65 </value> <property> aero/alpha-rad </property> </product>
        <product> <value> 1.46 </value> <value> 0.00465 </value> <property> aero/alphadot-rad_sec </property> </product>
        <product> <value> 3.9 </value> <value> 0.00465 </value> <property> velocities/q-aero-rad_sec </property> </product>
        <product> <value> 0.4275 </value> <property> fcs/elevator-pos-rad </property> </product>
      </sum>
    </function>
    <function name="aero/coefficient/CY">
      <description>CY = CYbeta beta + CYp b/(2u0) p + CYr b/(2u0) r + CYdr dr (CYda = 0)</description>
      <sum>
        <product> <value> -0.374 </value> <property> aero/beta-rad </property> </product>
        <product> <value> -0.03 </value> <value> 0.05375 </value> <property> velocities/p-aero-rad_sec </property> </product>
        <product> <value> 0.21 </value> <value> 0.05375 </value> <property> velocities/r-aero-rad_sec </property> </product>
        <product> <value> 0.11 </value> <property> fcs/rudder-pos-rad </property> </product>
      </sum>
    </function>
    <function name="aero/coefficient/Cl">
      <description>Cl = Clbeta beta + Clp b/(2u0) p + Clr b/(2u0) r + Clda da + Cldr dr</description>
      <sum>
        <product> <value> -0.135 </value> <property> aero/beta-rad </property> </product>
        <product> <value> -0.47 </value> <value> 0.05375 </value> <property> velocities/p-aero-rad_sec </property> </product>
        <product> <value> 0.07 </value> <value> 0.05375 </value> <property> velocities/r-aero-rad_sec </property> </product>
        <product> <value> 0.23 </value> <property> fcs/aileron-pos-rad </property> </product>
        <product> <value> 0.1 </value> <property> fcs/rudder-pos-rad </property> </product>
      </sum>
    </function>
    <function name="aero/coefficient/Cm">
      <description>Cm = Cm0 + Cmalpha alpha + Cmalphadot c/(2u0) alphadot + Cmq c/(2u0) q + Cmde de</description>
      <sum>
        <value> 0.273 </value>
        <product> <value> -1.5 </value> <property> aero/alpha-rad </property> </product>
        <product> <value> -5.2 </value> <value> 0.00465 </value> <property> aero/alphadot-rad_sec </property> </product>
        <product> <value> -13.3 </value> <value> 0.00465 </value> <property> velocities/q-aero-rad_sec </property> </product>
        <product> <value> -0.75 </value> <property> fcs/elevator-pos-rad </property> </product>
      </sum>
    </function>
    <function name="aero/coefficient/Cn">
      <description>Cn = Cnbeta beta + Cnp b/(2u0) p + Cnr b/(2u0) r + Cnda da + Cndr dr</description>
      <sum>
        <product> <value> 0.6503 </value> <property> aero/beta-rad </property> </product>
        <product> <value> -0.027 </value> <value> 0.05375 </value> <property> velocities/p-aero-rad_sec </property> </product>
        <product> <value> -0.093 </value> <value> 0.05375 </value> <property> velocities/r-aero-rad_sec </property> </product>
        <product> <value> -0.0055 </value> <property> fcs/aileron-pos-rad </property> </product>
        <product> <value> -0.043 </value> <property> fcs/rudder-pos-rad </property> </product>
      </sum>
    </function>

    <!-- Body-axis forces (lbf) and moments about the CG (lbf ft), (7.11) and (7.13). -->
    <axis name="X">
      <function name="aero/force/X">
        <description>X = qbar S (-CD cos(alpha) + CL sin(alpha))</description>
        <product>
          <property> aero/qbar-psf </property>
          <property> metrics/Sw-sqft </property>
          <difference>
            <product> <property> aero/coefficient/CL </property> <sin> <property> aero/alpha-rad </property> </sin> </product>
            <product> <property> aero/coefficient/CD </property> <cos> <property> aero/alpha-rad </property> </cos> </product>
          </difference>
        </product>
      </function>
    </axis>
    <axis name="Y">
      <function name="aero/force/Y">
        <description>Y = qbar S CY</description>
        <product>
          <property> aero/qbar-psf </property>
          <property> metrics/Sw-sqft </property>
          <property> aero/coefficient/CY </property>
        </product>
      </function>
    </axis>
    <axis name="Z">
      <function name="aero/force/Z">
        <description>Z = -qbar S (CD sin(alpha) + CL cos(alpha))</description>
        <product>
          <value> -1.0 </value>
          <property> aero/qbar-psf </property>
          <property> metrics/Sw-sqft </property>
          <sum>
            <product> <property> aero/coefficient/CD </property> <sin> <property> aero/alpha-rad </property> </sin> </product>
            <product> <property> aero/coefficient/CL </property> <cos> <property> aero/alpha-rad </property> </cos> </product>
          </sum>
        </product>
      </function>
    </axis>
    <axis name="ROLL">
      <function name="aero/moment/L">
        <description>rolling moment = qbar S b Cl</description>
        <product>
          <property> aero/qbar-psf </property>
          <property> metrics/Sw-sqft </property>
          <property> metrics/bw-ft </property>
          <property> aero/coefficient/Cl </property>
        </product>
      </function>
    </axis>
    <axis name="PITCH">
      <function name="aero/moment/M">
        <description>pitching moment = qbar S c Cm</description>
        <product>
          <property> aero/qbar-psf </property>
          <property> metrics/Sw-sqft </property>
          <property> metrics/cbarw-ft </property>
          <property> aero/coefficient/Cm </property>
        </product>
      </function>
    </axis>
    <axis name="YAW">
      <function name="aero/moment/N">
        <description>yawing moment = qbar S b Cn</description>
        <product>
          <property> aero/qbar-psf </property>
          <property> metrics/Sw-sqft </property>
          <property> metrics/bw-ft </property>
          <property> aero/coefficient/Cn </property>
        </product>
      </function>
    </axis>
  </aerodynamics>
</fdm_config>
