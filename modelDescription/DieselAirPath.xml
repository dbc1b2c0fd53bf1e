<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="DieselAirPath" guid="{cd37b273-bc06-f4d2-20f0-f96144459c25}" description="Wahlstrom &amp; Eriksson (2011) mean value model of a 6-cylinder Scania diesel engine air path with EGR and VGT, with actuator and sensor fault injection" author="diesel-airpath-ftc contributors" version="0.1.0" license="LGPL-3.0-or-later" generationTool="fmi2-rs 0.1.0" variableNamingConvention="structured" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="DieselAirPath" needsExecutionTool="false" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="false" maxOutputDerivativeOrder="0" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="false"/>
  <UnitDefinitions>
    <Unit name="%">
      <BaseUnit factor="0.01"/>
    </Unit>
    <Unit name="J/(kg.K)">
      <BaseUnit m="2" s="-2" K="-1"/>
    </Unit>
    <Unit name="J/kg">
      <BaseUnit m="2" s="-2"/>
    </Unit>
    <Unit name="K">
      <BaseUnit K="1"/>
      <DisplayUnit name="degC" factor="1" offset="-273.15"/>
    </Unit>
    <Unit name="N.m">
      <BaseUnit kg="1" m="2" s="-2"/>
    </Unit>
    <Unit name="Pa">
      <BaseUnit kg="1" m="-1" s="-2"/>
      <DisplayUnit name="bar" factor="1e-5" offset="0"/>
    </Unit>
    <Unit name="W">
      <BaseUnit kg="1" m="2" s="-3"/>
    </Unit>
    <Unit name="W/(m2.K)">
      <BaseUnit kg="1" s="-3" K="-1"/>
    </Unit>
    <Unit name="bar">
      <BaseUnit kg="1" m="-1" s="-2" factor="100000"/>
    </Unit>
    <Unit name="kg.m2">
      <BaseUnit kg="1" m="2"/>
    </Unit>
    <Unit name="kg/s">
      <BaseUnit kg="1" s="-1"/>
      <DisplayUnit name="g/s" factor="1000" offset="0"/>
    </Unit>
    <Unit name="m">
      <BaseUnit m="1"/>
    </Unit>
    <Unit name="m2">
      <BaseUnit m="2"/>
    </Unit>
    <Unit name="m3">
      <BaseUnit m="3"/>
    </Unit>
    <Unit name="mg/cycle"/>
    <Unit name="rad/s">
      <BaseUnit s="-1" rad="1"/>
      <DisplayUnit name="rpm" factor="9.549296585513721" offset="0"/>
    </Unit>
    <Unit name="rpm">
      <BaseUnit s="-1" rad="1" factor="0.10471975511965977"/>
    </Unit>
    <Unit name="s">
      <BaseUnit s="1"/>
    </Unit>
  </UnitDefinitions>
  <TypeDefinitions>
    <SimpleType name="Solver">
      <Enumeration>
        <Item name="RK4" value="1" description="Classical RK4 at the fixed step h_max with the Simulink memory semantics of the cylinder loop (the authors' model; default)"/>
        <Item name="ADAPTIVE" value="2" description="Rosenbrock-W method ROS34PW2 with error control (relative tolerance: the experiment's, else rel_tol), cylinder loop converged at every evaluation; long communication steps cost what the dynamics need"/>
      </Enumeration>
    </SimpleType>
  </TypeDefinitions>
  <LogCategories>
    <Category name="logEvents" description="Life-cycle events and informational messages"/>
    <Category name="logStatusWarning" description="Messages of calls that returned fmi2Warning (always logged)"/>
    <Category name="logStatusDiscard" description="Messages of calls that returned fmi2Discard"/>
    <Category name="logStatusError" description="Messages of calls that returned fmi2Error (always logged)"/>
    <Category name="logStatusFatal" description="Messages of calls that returned fmi2Fatal (always logged)"/>
    <Category name="logAll" description="All of the above"/>
  </LogCategories>
  <DefaultExperiment startTime="0" stopTime="10" tolerance="1e-6" stepSize="0.01"/>
  <ModelVariables>
    <ScalarVariable name="n_e" valueReference="100" description="Engine speed; saturated to [500, 2000] rpm inside the model (docs/plant-model.md#inputs-and-their-saturation, saturation row 1)" causality="input" variability="continuous">
      <Real unit="rpm" min="500" max="2000" start="1500"/>
    </ScalarVariable>
    <ScalarVariable name="u_delta" valueReference="101" description="Injected fuel per cycle and cylinder; saturated to [1, 250] (docs/plant-model.md#inputs-and-their-saturation, saturation row 2)" causality="input" variability="continuous">
      <Real unit="mg/cycle" min="1" max="250" start="110"/>
    </ScalarVariable>
    <ScalarVariable name="u_egr" valueReference="102" description="EGR valve command (0 closed, 100 open), before the dead time tau_degr; saturated to [0, 100] (docs/plant-model.md#inputs-and-their-saturation, docs/plant-model.md#egr-actuator)" causality="input" variability="continuous">
      <Real unit="%" min="0" max="100" start="80"/>
    </ScalarVariable>
    <ScalarVariable name="u_vgt" valueReference="103" description="VGT command (0 closed, 100 open), before the dead time tau_dvgt; saturated to [20, 100] (docs/plant-model.md#inputs-and-their-saturation, docs/plant-model.md#turbine-and-vgt)" causality="input" variability="continuous">
      <Real unit="%" min="20" max="100" start="65"/>
    </ScalarVariable>
    <ScalarVariable name="p_im" valueReference="200" description="Intake manifold pressure as measured (true value + sensor bias fault_p_im_bias), state 1 (thesis eq. 4.1, D1 in docs/plant-model.md#state-equations)" causality="output" variability="continuous">
      <Real unit="Pa" displayUnit="bar"/>
    </ScalarVariable>
    <ScalarVariable name="p_em" valueReference="201" description="Exhaust manifold pressure as measured (true value + fault_p_em_bias), state 2 (D2 in docs/plant-model.md#state-equations)" causality="output" variability="continuous">
      <Real unit="Pa" displayUnit="bar"/>
    </ScalarVariable>
    <ScalarVariable name="W_c" valueReference="202" description="Compressor mass flow as measured (true value + fault_W_c_bias) (K5 in docs/plant-model.md#compressor)" causality="output" variability="continuous">
      <Real unit="kg/s" displayUnit="g/s"/>
    </ScalarVariable>
    <ScalarVariable name="p_im_true" valueReference="203" description="True intake manifold pressure, state 1 (D1 in docs/plant-model.md#state-equations)" causality="output" variability="continuous">
      <Real unit="Pa" displayUnit="bar"/>
    </ScalarVariable>
    <ScalarVariable name="p_em_true" valueReference="204" description="True exhaust manifold pressure, state 2 (D2 in docs/plant-model.md#state-equations)" causality="output" variability="continuous">
      <Real unit="Pa" displayUnit="bar"/>
    </ScalarVariable>
    <ScalarVariable name="W_c_true" valueReference="205" description="True compressor mass flow (W_c &gt;= 1e-4; K5 in docs/plant-model.md#compressor)" causality="output" variability="continuous">
      <Real unit="kg/s" displayUnit="g/s"/>
    </ScalarVariable>
    <ScalarVariable name="X_Oim" valueReference="206" description="O2 mass fraction in the intake manifold, state 3 (D3 in docs/plant-model.md#state-equations)" causality="output" variability="continuous">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="X_Oem" valueReference="207" description="O2 mass fraction in the exhaust manifold, state 4 (D4 in docs/plant-model.md#state-equations)" causality="output" variability="continuous">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="omega_t" valueReference="208" description="Turbocharger speed, state 5 (D5 in docs/plant-model.md#state-equations)" causality="output" variability="continuous">
      <Real unit="rad/s" displayUnit="rpm"/>
    </ScalarVariable>
    <ScalarVariable name="n_t" valueReference="209" description="Turbocharger speed n_t = 30 omega_t / pi (docs/plant-model.md#auxiliary-outputs)" causality="local" variability="continuous">
      <Real unit="rpm"/>
    </ScalarVariable>
    <ScalarVariable name="u_egr_act" valueReference="210" description="Effective EGR valve position (incl. offset/stuck faults; E1 in docs/plant-model.md#egr-valve)" causality="output" variability="continuous">
      <Real unit="%"/>
    </ScalarVariable>
    <ScalarVariable name="u_vgt_act" valueReference="211" description="Effective VGT position, state 8 (incl. offset/stuck faults; V1 in docs/plant-model.md#turbine-and-vgt)" causality="output" variability="continuous">
      <Real unit="%"/>
    </ScalarVariable>
    <ScalarVariable name="W_egr" valueReference="212" description="EGR mass flow incl. flow fault and leak (E5 in docs/plant-model.md#egr-valve)" causality="output" variability="continuous">
      <Real unit="kg/s" displayUnit="g/s"/>
    </ScalarVariable>
    <ScalarVariable name="W_t" valueReference="213" description="Turbine mass flow incl. flow fault (V7 in docs/plant-model.md#turbine-and-vgt)" causality="output" variability="continuous">
      <Real unit="kg/s" displayUnit="g/s"/>
    </ScalarVariable>
    <ScalarVariable name="W_ei" valueReference="214" description="Cylinder gas in-flow (C2 in docs/plant-model.md#cylinder-flows)" causality="local" variability="continuous">
      <Real unit="kg/s" displayUnit="g/s"/>
    </ScalarVariable>
    <ScalarVariable name="W_eo" valueReference="215" description="Cylinder gas out-flow W_ei + W_f (C4 in docs/plant-model.md#cylinder-flows)" causality="local" variability="continuous">
      <Real unit="kg/s" displayUnit="g/s"/>
    </ScalarVariable>
    <ScalarVariable name="W_f" valueReference="216" description="Fuel mass flow (C3 in docs/plant-model.md#cylinder-flows)" causality="local" variability="continuous">
      <Real unit="kg/s" displayUnit="g/s"/>
    </ScalarVariable>
    <ScalarVariable name="lambda_O" valueReference="217" description="Oxygen/fuel ratio (C5 in docs/plant-model.md#cylinder-flows)" causality="output" variability="continuous">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="x_egr" valueReference="218" description="EGR fraction W_egr/(W_c + W_egr), &lt;= 0.9 (docs/plant-model.md#auxiliary-outputs)" causality="output" variability="continuous">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="M_e" valueReference="219" description="Engine torque (Q4 in docs/plant-model.md#engine-torque)" causality="output" variability="continuous">
      <Real unit="N.m"/>
    </ScalarVariable>
    <ScalarVariable name="T_em" valueReference="220" description="Exhaust manifold temperature (X1 in docs/plant-model.md#exhaust-pipe-heat-loss)" causality="output" variability="continuous">
      <Real unit="K" displayUnit="degC"/>
    </ScalarVariable>
    <ScalarVariable name="T_e" valueReference="221" description="Cylinder-out temperature, &lt;= 1500 K (T4 in docs/plant-model.md#cylinder-out-temperature)" causality="local" variability="continuous">
      <Real unit="K" displayUnit="degC"/>
    </ScalarVariable>
    <ScalarVariable name="T_c" valueReference="222" description="Compressor-out temperature (K8 in docs/plant-model.md#compressor)" causality="local" variability="continuous">
      <Real unit="K" displayUnit="degC"/>
    </ScalarVariable>
    <ScalarVariable name="T_1" valueReference="223" description="Cylinder temperature at intake valve closing, memory output (T7 in docs/plant-model.md#cylinder-out-temperature; docs/plant-model.md#memory-semantics)" causality="local" variability="continuous">
      <Real unit="K" displayUnit="degC"/>
    </ScalarVariable>
    <ScalarVariable name="x_r" valueReference="224" description="Residual gas fraction, memory output (T6 in docs/plant-model.md#cylinder-out-temperature; docs/plant-model.md#memory-semantics)" causality="local" variability="continuous">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="P_c" valueReference="225" description="Compressor power (K9 in docs/plant-model.md#compressor)" causality="local" variability="continuous">
      <Real unit="W"/>
    </ScalarVariable>
    <ScalarVariable name="P_tm" valueReference="226" description="Turbine power times mechanical efficiency (V8 in docs/plant-model.md#turbine-and-vgt)" causality="local" variability="continuous">
      <Real unit="W"/>
    </ScalarVariable>
    <ScalarVariable name="eta_c" valueReference="227" description="Compressor efficiency, &gt;= 0.2 (K7 in docs/plant-model.md#compressor)" causality="local" variability="continuous">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="eta_tm" valueReference="228" description="Turbine mechanical efficiency in [0.2, 1] (V5 in docs/plant-model.md#turbine-and-vgt)" causality="local" variability="continuous">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="eta_vol" valueReference="229" description="Volumetric efficiency (C1 in docs/plant-model.md#cylinder-flows)" causality="local" variability="continuous">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="BSR" valueReference="230" description="Blade speed ratio in [0, 2 BSR_opt] (V3 in docs/plant-model.md#turbine-and-vgt)" causality="local" variability="continuous">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="Pi_c" valueReference="231" description="Compressor pressure ratio, &gt;= 1 (K1 in docs/plant-model.md#compressor)" causality="local" variability="continuous">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="Pi_t" valueReference="232" description="Turbine pressure ratio, &lt;= 0.9999 (V2 in docs/plant-model.md#turbine-and-vgt)" causality="local" variability="continuous">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="n_e_sat" valueReference="233" description="Engine speed after the input saturation [500, 2000] (docs/plant-model.md#saturations, row 1)" causality="local" variability="continuous">
      <Real unit="rpm"/>
    </ScalarVariable>
    <ScalarVariable name="u_delta_sat" valueReference="234" description="Injected fuel after the input saturation [1, 250] (docs/plant-model.md#saturations, row 2)" causality="local" variability="continuous">
      <Real unit="mg/cycle"/>
    </ScalarVariable>
    <ScalarVariable name="u_egr_sat" valueReference="235" description="EGR command after the input saturation [0, 100] (docs/plant-model.md#saturations, row 3)" causality="local" variability="continuous">
      <Real unit="%"/>
    </ScalarVariable>
    <ScalarVariable name="u_vgt_sat" valueReference="236" description="VGT command after the input saturation [20, 100] (docs/plant-model.md#saturations, row 4)" causality="local" variability="continuous">
      <Real unit="%"/>
    </ScalarVariable>
    <ScalarVariable name="c_pa" valueReference="300" description="Specific heat of air at constant pressure, c_pa [J/(kg K)]" causality="parameter" variability="fixed">
      <Real unit="J/(kg.K)" min="505.5" max="2022" start="1011"/>
    </ScalarVariable>
    <ScalarVariable name="c_pe" valueReference="301" description="Specific heat of exhaust gas at constant pressure, c_pe [J/(kg K)]" causality="parameter" variability="fixed">
      <Real unit="J/(kg.K)" min="666" max="2664" start="1332"/>
    </ScalarVariable>
    <ScalarVariable name="R_a" valueReference="302" description="Gas constant of air, R_a [J/(kg K)]" causality="parameter" variability="fixed">
      <Real unit="J/(kg.K)" min="143.5" max="574" start="287"/>
    </ScalarVariable>
    <ScalarVariable name="R_e" valueReference="303" description="Gas constant of exhaust gas, R_e [J/(kg K)]" causality="parameter" variability="fixed">
      <Real unit="J/(kg.K)" min="143" max="572" start="286"/>
    </ScalarVariable>
    <ScalarVariable name="c_va" valueReference="304" description="Specific heat of air at constant volume, c_va [J/(kg K)]" causality="parameter" variability="fixed">
      <Real unit="J/(kg.K)" min="362" max="1448" start="724"/>
    </ScalarVariable>
    <ScalarVariable name="c_ve" valueReference="305" description="Specific heat of exhaust gas at constant volume (not used by any equation, docs/plant-model.md#parameters), c_ve [J/(kg K)]" causality="parameter" variability="fixed">
      <Real unit="J/(kg.K)" min="523" max="2092" start="1046"/>
    </ScalarVariable>
    <ScalarVariable name="gamma_a" valueReference="306" description="Specific heat ratio of air, γ_a [-]" causality="parameter" variability="fixed">
      <Real min="1.05" max="1.6666666666666667" start="1.3964088397790055"/>
    </ScalarVariable>
    <ScalarVariable name="gamma_e" valueReference="307" description="Specific heat ratio of exhaust gas, γ_e [-]" causality="parameter" variability="fixed">
      <Real min="1.05" max="1.6666666666666667" start="1.2734225621414914"/>
    </ScalarVariable>
    <ScalarVariable name="gamma_c" valueReference="308" description="Specific heat ratio in the cylinder (ideal Otto efficiency term of W_ig), γ_cyl [-]" causality="parameter" variability="fixed">
      <Real min="1.05" max="1.6666666666666667" start="1.35"/>
    </ScalarVariable>
    <ScalarVariable name="T_amb" valueReference="309" description="Ambient temperature (compressor inlet), T_amb [K]" causality="parameter" variability="fixed">
      <Real unit="K" displayUnit="degC" min="223.15" max="333.15" start="298.4636219512196"/>
    </ScalarVariable>
    <ScalarVariable name="p_amb" valueReference="310" description="Ambient pressure (compressor inlet, turbine outlet), p_amb [Pa]" causality="parameter" variability="fixed">
      <Real unit="Pa" displayUnit="bar" min="50000" max="120000" start="101111.34146341463"/>
    </ScalarVariable>
    <ScalarVariable name="V_im" valueReference="311" description="Intake manifold volume, V_im [m^3]" causality="parameter" variability="fixed">
      <Real unit="m3" min="0.0021999999999999997" max="0.21999999999999997" start="0.022"/>
    </ScalarVariable>
    <ScalarVariable name="p_im_Init" valueReference="312" description="Initial intake manifold pressure (IC only), p_im(0) [Pa]" causality="parameter" variability="fixed">
      <Real unit="Pa" displayUnit="bar" min="50000" max="500000" start="101111.34146341463"/>
    </ScalarVariable>
    <ScalarVariable name="T_im" valueReference="313" description="Intake manifold temperature (constant), T_im [K]" causality="parameter" variability="fixed">
      <Real unit="K" displayUnit="degC" min="223.15" max="423.15" start="300.6185731707316"/>
    </ScalarVariable>
    <ScalarVariable name="V_em" valueReference="314" description="Exhaust manifold volume, V_em [m^3]" causality="parameter" variability="fixed">
      <Real unit="m3" min="0.002" max="0.2" start="0.02"/>
    </ScalarVariable>
    <ScalarVariable name="p_em_Init" valueReference="315" description="Initial exhaust manifold pressure (IC only), p_em(0) [Pa]" causality="parameter" variability="fixed">
      <Real unit="Pa" displayUnit="bar" min="50000" max="500000" start="101111.34146341463"/>
    </ScalarVariable>
    <ScalarVariable name="r_c" valueReference="316" description="Compression ratio, r_c [-]" causality="parameter" variability="fixed">
      <Real min="8" max="25" start="17"/>
    </ScalarVariable>
    <ScalarVariable name="V_d" valueReference="317" description="Displaced volume, V_d [m^3]" causality="parameter" variability="fixed">
      <Real unit="m3" min="0.001274" max="0.12739999999999999" start="0.01274"/>
    </ScalarVariable>
    <ScalarVariable name="q_HV" valueReference="318" description="Fuel heating value, q_HV [J/kg]" causality="parameter" variability="fixed">
      <Real unit="J/kg" min="20000000" max="50000000" start="42900000"/>
    </ScalarVariable>
    <ScalarVariable name="AFs" valueReference="319" description="Stoichiometric air/fuel ratio, AFs [-]" causality="parameter" variability="fixed">
      <Real min="6" max="17.5" start="14.57"/>
    </ScalarVariable>
    <ScalarVariable name="n_cyl" valueReference="320" description="Number of cylinders, n_cyl [-]" causality="parameter" variability="fixed">
      <Real min="1" max="16" start="6"/>
    </ScalarVariable>
    <ScalarVariable name="T_w" valueReference="321" description="Exhaust pipe wall temperature (docs/plant-model.md#exhaust-pipe-heat-loss, docs/plant-model.md#differences-from-the-thesis), T_w [K]" causality="parameter" variability="fixed">
      <Real unit="K" displayUnit="degC" min="223.15" max="773.15" start="298.4636219512196"/>
    </ScalarVariable>
    <ScalarVariable name="d_pipe" valueReference="322" description="Exhaust pipe diameter, d_pipe [m]" causality="parameter" variability="fixed">
      <Real unit="m" min="0.01" max="1" start="0.1"/>
    </ScalarVariable>
    <ScalarVariable name="l_pipe" valueReference="323" description="Exhaust pipe length, l_pipe [m]" causality="parameter" variability="fixed">
      <Real unit="m" min="0.1" max="10" start="1"/>
    </ScalarVariable>
    <ScalarVariable name="n_pipe" valueReference="324" description="Number of exhaust pipes, n_pipe [-]" causality="parameter" variability="fixed">
      <Real min="1" max="16" start="2"/>
    </ScalarVariable>
    <ScalarVariable name="R_c" valueReference="325" description="Compressor blade radius, R_c [m]" causality="parameter" variability="fixed">
      <Real unit="m" min="0.004" max="0.4" start="0.04"/>
    </ScalarVariable>
    <ScalarVariable name="c_psi2" valueReference="326" description="Compressor head parameter offset, c_Ψ2 [-]" causality="parameter" variability="fixed">
      <Real min="-0.5" max="0.5" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="c_phi2" valueReference="327" description="Compressor flow parameter offset, c_Φ2 [-]" causality="parameter" variability="fixed">
      <Real min="-0.5" max="0.5" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="c_wpsiVec[1]" valueReference="328" description="Polynomial in ω_t for c_Ψ1 (highest power first), [c_wΨ1, c_wΨ2, c_wΨ3] [-] — element 1" causality="parameter" variability="fixed">
      <Real min="1.0882051052898696e-9" max="1.0882051052898697e-7" start="1.0882051052898697e-8"/>
    </ScalarVariable>
    <ScalarVariable name="c_wpsiVec[2]" valueReference="329" description="Polynomial in ω_t for c_Ψ1 (highest power first), [c_wΨ1, c_wΨ2, c_wΨ3] [-] — element 2" causality="parameter" variability="fixed">
      <Real min="-0.0017319760359675626" max="-1.7319760359675624e-5" start="-0.00017319760359675625"/>
    </ScalarVariable>
    <ScalarVariable name="c_wpsiVec[3]" valueReference="330" description="Polynomial in ω_t for c_Ψ1 (highest power first), [c_wΨ1, c_wΨ2, c_wΨ3] [-] — element 3" causality="parameter" variability="fixed">
      <Real min="0.10286164756408622" max="10.286164756408622" start="1.0286164756408622"/>
    </ScalarVariable>
    <ScalarVariable name="c_wphiVec[1]" valueReference="331" description="Polynomial in ω_t for c_Φ1 (highest power first), [c_wΦ1, c_wΦ2, c_wΦ3] [-] — element 1" causality="parameter" variability="fixed">
      <Real min="-1.429778268510973e-7" max="-1.429778268510973e-9" start="-1.4297782685109732e-8"/>
    </ScalarVariable>
    <ScalarVariable name="c_wphiVec[2]" valueReference="332" description="Polynomial in ω_t for c_Φ1 (highest power first), [c_wΦ1, c_wΦ2, c_wΦ3] [-] — element 2" causality="parameter" variability="fixed">
      <Real min="-0.015498814145503597" max="-0.00015498814145503597" start="-0.0015498814145503597"/>
    </ScalarVariable>
    <ScalarVariable name="c_wphiVec[3]" valueReference="333" description="Polynomial in ω_t for c_Φ1 (highest power first), [c_wΦ1, c_wΦ2, c_wΦ3] [-] — element 3" causality="parameter" variability="fixed">
      <Real min="2.9646172151290826" max="296.4617215129083" start="29.646172151290827"/>
    </ScalarVariable>
    <ScalarVariable name="Q_c[1,1]" valueReference="334" description="Compressor efficiency ellipse matrix, Q_c = [[a1, a3], [a3, a2]] [-] — element (1,1)" causality="parameter" variability="fixed">
      <Real min="0.30918977685318494" max="30.91897768531849" start="3.091897768531849"/>
    </ScalarVariable>
    <ScalarVariable name="Q_c[1,2]" valueReference="335" description="Compressor efficiency ellipse matrix, Q_c = [[a1, a3], [a3, a2]] [-] — element (1,2)" causality="parameter" variability="fixed">
      <Real min="-24.823201383170016" max="-0.24823201383170015" start="-2.4823201383170015"/>
    </ScalarVariable>
    <ScalarVariable name="Q_c[2,1]" valueReference="336" description="Compressor efficiency ellipse matrix, Q_c = [[a1, a3], [a3, a2]] [-] — element (2,1)" causality="parameter" variability="fixed">
      <Real min="-24.823201383170016" max="-0.24823201383170015" start="-2.4823201383170015"/>
    </ScalarVariable>
    <ScalarVariable name="Q_c[2,2]" valueReference="337" description="Compressor efficiency ellipse matrix, Q_c = [[a1, a3], [a3, a2]] [-] — element (2,2)" causality="parameter" variability="fixed">
      <Real min="0.21478559620438134" max="21.478559620438133" start="2.1478559620438133"/>
    </ScalarVariable>
    <ScalarVariable name="eta_cmax" valueReference="338" description="Maximum compressor efficiency, η_cmax [-]" causality="parameter" variability="fixed">
      <Real min="0.3" max="1" start="0.7363607879724583"/>
    </ScalarVariable>
    <ScalarVariable name="w_copt" valueReference="339" description="Compressor flow at optimum efficiency, W_copt [kg/s]" causality="parameter" variability="fixed">
      <Real unit="kg/s" displayUnit="g/s" min="0.027533757461959213" max="2.753375746195921" start="0.27533757461959213"/>
    </ScalarVariable>
    <ScalarVariable name="pi_copt" valueReference="340" description="Transformed pressure ratio at optimum compressor efficiency, π_copt [-]" causality="parameter" variability="fixed">
      <Real min="0.10455177468256369" max="10.45517746825637" start="1.045517746825637"/>
    </ScalarVariable>
    <ScalarVariable name="c_volVec[1]" valueReference="341" description="Volumetric efficiency coefficients (of √p_im, √n_e, 1), [c_vol1, c_vol2, c_vol3] [-] — element 1" causality="parameter" variability="fixed">
      <Real min="-0.0020816619843224997" max="-2.0816619843224997e-5" start="-0.00020816619843224996"/>
    </ScalarVariable>
    <ScalarVariable name="c_volVec[2]" valueReference="342" description="Volumetric efficiency coefficients (of √p_im, √n_e, 1), [c_vol1, c_vol2, c_vol3] [-] — element 2" causality="parameter" variability="fixed">
      <Real min="-0.010339547415810177" max="-0.00034465158052700593" start="-0.0034465158052700592"/>
    </ScalarVariable>
    <ScalarVariable name="c_volVec[3]" valueReference="343" description="Volumetric efficiency coefficients (of √p_im, √n_e, 1), [c_vol1, c_vol2, c_vol3] [-] — element 3" causality="parameter" variability="fixed">
      <Real min="0.5" max="11.497021021059144" start="1.1497021021059144"/>
    </ScalarVariable>
    <ScalarVariable name="T_1_Init" valueReference="344" description="Initial value of the T_1 memory, T_1(0) [K]" causality="parameter" variability="fixed">
      <Real unit="K" displayUnit="degC" min="273" max="773.15" start="300.64178823529403"/>
    </ScalarVariable>
    <ScalarVariable name="x_r_Init" valueReference="345" description="Initial value of the x_r memory, x_r(0) [-]" causality="parameter" variability="fixed">
      <Real min="0" max="1" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="eta_sc" valueReference="346" description="Seliger cycle compensation factor, η_sc [-]" causality="parameter" variability="fixed">
      <Real min="0.11015294624801442" max="11.015294624801442" start="1.1015294624801442"/>
    </ScalarVariable>
    <ScalarVariable name="x_cv" valueReference="347" description="Fraction of fuel burnt at constant volume, x_cv [-]" causality="parameter" variability="fixed">
      <Real min="0" max="1" start="2.3370584441920436e-14"/>
    </ScalarVariable>
    <ScalarVariable name="h_tot" valueReference="348" description="Total heat transfer coefficient of the exhaust pipes, h_tot [W/(m^2 K)]" causality="parameter" variability="fixed">
      <Real unit="W/(m2.K)" min="9.627545984019156" max="962.7545984019156" start="96.27545984019156"/>
    </ScalarVariable>
    <ScalarVariable name="eta_igch" valueReference="349" description="Combustion chamber efficiency, η_igch [-]" causality="parameter" variability="fixed">
      <Real min="0.2" max="1" start="0.6893563004149508"/>
    </ScalarVariable>
    <ScalarVariable name="A_egrmax" valueReference="350" description="Maximum EGR valve effective area, A_egrmax [m^2]" causality="parameter" variability="fixed">
      <Real unit="m2" min="4e-5" max="0.004" start="0.0004"/>
    </ScalarVariable>
    <ScalarVariable name="tau_degr" valueReference="351" description="EGR actuator dead time, τ_degr [s]" causality="parameter" variability="fixed">
      <Real unit="s" min="0.001" max="1" start="0.065"/>
    </ScalarVariable>
    <ScalarVariable name="uInit_egr" valueReference="352" description="Initial EGR actuator position / delay output, uInit_egr [%]" causality="parameter" variability="fixed">
      <Real unit="%" min="0" max="100" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="PI_egropt" valueReference="353" description="EGR pressure ratio at optimum flow (tuned parameter, docs/plant-model.md#differences-from-the-thesis), Π_egropt [-]" causality="parameter" variability="fixed">
      <Real min="0.05" max="0.95" start="0.6500040483261396"/>
    </ScalarVariable>
    <ScalarVariable name="A_vgtmax" valueReference="354" description="Maximum VGT effective area, A_vgtmax [m^2]" causality="parameter" variability="fixed">
      <Real unit="m2" min="8.455767262643881e-5" max="0.008455767262643882" start="0.0008455767262643882"/>
    </ScalarVariable>
    <ScalarVariable name="R_t" valueReference="355" description="Turbine blade radius, R_t [m]" causality="parameter" variability="fixed">
      <Real unit="m" min="0.004" max="0.4" start="0.04"/>
    </ScalarVariable>
    <ScalarVariable name="BSR_opt" valueReference="356" description="Blade speed ratio at maximum turbine efficiency, BSR_opt [-]" causality="parameter" variability="fixed">
      <Real min="0.09755203161802092" max="9.755203161802092" start="0.9755203161802092"/>
    </ScalarVariable>
    <ScalarVariable name="c_mVec[1]" valueReference="357" description="Turbine efficiency curvature law c_m = c_m1 (ω_t - c_m2)^c_m3, [c_m1, c_m2, c_m3] [-, rad/s, -] — element 1" causality="parameter" variability="fixed">
      <Real min="0.13563440681098632" max="13.563440681098633" start="1.3563440681098633"/>
    </ScalarVariable>
    <ScalarVariable name="c_mVec[2]" valueReference="358" description="Turbine efficiency curvature law c_m = c_m1 (ω_t - c_m2)^c_m3, [c_m1, c_m2, c_m3] [-, rad/s, -] — element 2" causality="parameter" variability="fixed">
      <Real unit="rad/s" displayUnit="rpm" min="276.9209201576692" max="2796" start="2769.2092015766916"/>
    </ScalarVariable>
    <ScalarVariable name="c_mVec[3]" valueReference="359" description="Turbine efficiency curvature law c_m = c_m1 (ω_t - c_m2)^c_m3, [c_m1, c_m2, c_m3] [-, rad/s, -] — element 3" causality="parameter" variability="fixed">
      <Real min="0.0010000098744565608" max="0.10000098744565608" start="0.010000098744565608"/>
    </ScalarVariable>
    <ScalarVariable name="w_tlin" valueReference="360" description="Turbo speed below which c_m is linear (V4 in docs/plant-model.md#turbine-and-vgt), w_tlin [rad/s]" causality="parameter" variability="fixed">
      <Real unit="rad/s" displayUnit="rpm" min="2769.3" max="27969.012935924584" start="2796.9012935924584"/>
    </ScalarVariable>
    <ScalarVariable name="c_mlin" valueReference="361" description="c_m at w_tlin (linear branch), c_mlin [-]" causality="parameter" variability="fixed">
      <Real min="0.14021470818125312" max="14.021470818125312" start="1.4021470818125312"/>
    </ScalarVariable>
    <ScalarVariable name="tau_vgt" valueReference="362" description="VGT actuator time constant, τ_vgt [s]" causality="parameter" variability="fixed">
      <Real unit="s" min="0.0025" max="0.25" start="0.025"/>
    </ScalarVariable>
    <ScalarVariable name="uInit_vgt" valueReference="363" description="Initial VGT actuator position / delay output, uInit_vgt [%]" causality="parameter" variability="fixed">
      <Real unit="%" min="0" max="100" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="K_t" valueReference="364" description="Turbine flow exponent, K_t [-]" causality="parameter" variability="fixed">
      <Real min="0.289019266110711" max="28.901926611071097" start="2.89019266110711"/>
    </ScalarVariable>
    <ScalarVariable name="c_f1" valueReference="365" description="VGT area ellipse amplitude, c_f1 [-]" causality="parameter" variability="fixed">
      <Real min="0.19479627004385558" max="19.47962700438556" start="1.9479627004385558"/>
    </ScalarVariable>
    <ScalarVariable name="c_f2" valueReference="366" description="VGT area ellipse offset, c_f2 [-]" causality="parameter" variability="fixed">
      <Real min="-7.7631189328675045" max="-0.07763118932867505" start="-0.7763118932867504"/>
    </ScalarVariable>
    <ScalarVariable name="c_vgt1" valueReference="367" description="VGT area ellipse half width, c_vgt1 [%]" causality="parameter" variability="fixed">
      <Real unit="%" min="12.687193572285548" max="1268.7193572285548" start="126.87193572285548"/>
    </ScalarVariable>
    <ScalarVariable name="c_vgt2" valueReference="368" description="VGT area ellipse centre, c_vgt2 [%]" causality="parameter" variability="fixed">
      <Real unit="%" min="11.714474688230768" max="1171.4474688230766" start="117.14474688230767"/>
    </ScalarVariable>
    <ScalarVariable name="J_t" valueReference="369" description="Turbocharger inertia, J_t [kg m^2]" causality="parameter" variability="fixed">
      <Real unit="kg.m2" min="2e-5" max="0.002" start="0.0002"/>
    </ScalarVariable>
    <ScalarVariable name="omega_t_Init" valueReference="370" description="Initial turbo speed, ω_t(0) [rad/s]" causality="parameter" variability="fixed">
      <Real unit="rad/s" displayUnit="rpm" min="100" max="20000" start="5235.987755982988"/>
    </ScalarVariable>
    <ScalarVariable name="c_egr[1]" valueReference="371" description="EGR effective area polynomial in ũ_egr [%] (highest power first), [c_egr1, c_egr2, c_egr3] [-] — element 1" causality="parameter" variability="fixed">
      <Real min="-0.0011104237992346044" max="-1.1104237992346043e-5" start="-0.00011104237992346043"/>
    </ScalarVariable>
    <ScalarVariable name="c_egr[2]" valueReference="372" description="EGR effective area polynomial in ũ_egr [%] (highest power first), [c_egr1, c_egr2, c_egr3] [-] — element 2" causality="parameter" variability="fixed">
      <Real min="0.001778061228607777" max="0.1778061228607777" start="0.01778061228607777"/>
    </ScalarVariable>
    <ScalarVariable name="c_egr[3]" valueReference="373" description="EGR effective area polynomial in ũ_egr [%] (highest power first), [c_egr1, c_egr2, c_egr3] [-] — element 3" causality="parameter" variability="fixed">
      <Real min="-0.1" max="0.1" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="eta_tmmax" valueReference="374" description="Maximum turbine mechanical efficiency, η_tm,max [-]" causality="parameter" variability="fixed">
      <Real min="0.3" max="1" start="0.818002726891074"/>
    </ScalarVariable>
    <ScalarVariable name="tau_egr1" valueReference="375" description="EGR actuator time constant 1, τ_egr1 [s]" causality="parameter" variability="fixed">
      <Real unit="s" min="0.005" max="0.5" start="0.05"/>
    </ScalarVariable>
    <ScalarVariable name="tau_egr2" valueReference="376" description="EGR actuator time constant 2, τ_egr2 [s]" causality="parameter" variability="fixed">
      <Real unit="s" min="0.013000000000000001" max="1.3" start="0.13"/>
    </ScalarVariable>
    <ScalarVariable name="K_egr" valueReference="377" description="EGR actuator overshoot gain, K_egr [-]" causality="parameter" variability="fixed">
      <Real min="0.18" max="18" start="1.8"/>
    </ScalarVariable>
    <ScalarVariable name="tau_dvgt" valueReference="378" description="VGT actuator dead time, τ_dvgt [s]" causality="parameter" variability="fixed">
      <Real unit="s" min="0.001" max="1" start="0.04"/>
    </ScalarVariable>
    <ScalarVariable name="X_Oc" valueReference="379" description="Oxygen mass fraction of fresh air, X_Oc [-]" causality="parameter" variability="fixed">
      <Real min="0.05" max="1" start="0.2314"/>
    </ScalarVariable>
    <ScalarVariable name="c_pi" valueReference="380" description="Exponent of the transformed compressor pressure ratio, c_π [-]" causality="parameter" variability="fixed">
      <Real min="0.027075947387648992" max="2.7075947387648993" start="0.2707594738764899"/>
    </ScalarVariable>
    <ScalarVariable name="c_fricVec[1]" valueReference="381" description="Friction mean effective pressure polynomial in n_e/1000 (highest power first), [c_fric1, c_fric2, c_fric3] [bar] — element 1" causality="parameter" variability="fixed">
      <Real unit="bar" min="0.09727227568984634" max="9.727227568984633" start="0.9727227568984633"/>
    </ScalarVariable>
    <ScalarVariable name="c_fricVec[2]" valueReference="382" description="Friction mean effective pressure polynomial in n_e/1000 (highest power first), [c_fric1, c_fric2, c_fric3] [bar] — element 2" causality="parameter" variability="fixed">
      <Real unit="bar" min="-6.768830302567218" max="-0.06768830302567218" start="-0.6768830302567218"/>
    </ScalarVariable>
    <ScalarVariable name="c_fricVec[3]" valueReference="383" description="Friction mean effective pressure polynomial in n_e/1000 (highest power first), [c_fric1, c_fric2, c_fric3] [bar] — element 3" causality="parameter" variability="fixed">
      <Real unit="bar" min="0.059818912597212025" max="5.981891259721203" start="0.5981891259721203"/>
    </ScalarVariable>
    <ScalarVariable name="fault_egr_flow" valueReference="400" description="EGR flow fault Δ: from fault_egr_flow_time the EGR valve flow is (1 + Δ) times nominal (+0.1 = 10 % over-flow; thesis §6.4 fault class) [-]" causality="parameter" variability="tunable">
      <Real min="-1" max="10" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="fault_egr_flow_time" valueReference="401" description="Onset time of fault_egr_flow [s]" causality="parameter" variability="tunable">
      <Real unit="s" min="-1.7976931348623157e308" max="1.7976931348623157e308" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="fault_vgt_flow" valueReference="402" description="VGT flow fault Δ: from fault_vgt_flow_time the turbine flow W_t is (1 + Δ) times nominal (also in the turbine power) [-]" causality="parameter" variability="tunable">
      <Real min="-1" max="10" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="fault_vgt_flow_time" valueReference="403" description="Onset time of fault_vgt_flow [s]" causality="parameter" variability="tunable">
      <Real unit="s" min="-1.7976931348623157e308" max="1.7976931348623157e308" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="fault_egr_leak" valueReference="404" description="Additive EGR leak flow from the exhaust to the intake manifold, also with the valve closed: W_egr = (1 + fault_egr_flow) W_egr,valve + leak (thesis: 0.065 and 0.07 kg/s) [kg/s]" causality="parameter" variability="tunable">
      <Real unit="kg/s" displayUnit="g/s" min="0" max="1" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="fault_egr_leak_time" valueReference="405" description="Onset time of fault_egr_leak [s]" causality="parameter" variability="tunable">
      <Real unit="s" min="-1.7976931348623157e308" max="1.7976931348623157e308" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="fault_egr_stuck_time" valueReference="406" description="EGR valve jams from this time: its lag states freeze (without actuator dynamics the saturated command at onset is held); default the largest double, never reached [s]" causality="parameter" variability="tunable">
      <Real unit="s" min="-1.7976931348623157e308" max="1.7976931348623157e308" start="1.7976931348623157e308"/>
    </ScalarVariable>
    <ScalarVariable name="fault_vgt_stuck_time" valueReference="407" description="VGT jams from this time, as fault_egr_stuck_time; default the largest double, never reached [s]" causality="parameter" variability="tunable">
      <Real unit="s" min="-1.7976931348623157e308" max="1.7976931348623157e308" start="1.7976931348623157e308"/>
    </ScalarVariable>
    <ScalarVariable name="fault_egr_offset" valueReference="408" description="Additive offset on the effective EGR position (before f_egr) [%]" causality="parameter" variability="tunable">
      <Real unit="%" min="-100" max="100" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="fault_egr_offset_time" valueReference="409" description="Onset time of fault_egr_offset [s]" causality="parameter" variability="tunable">
      <Real unit="s" min="-1.7976931348623157e308" max="1.7976931348623157e308" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="fault_vgt_offset" valueReference="410" description="Additive offset on the effective VGT position (before f_vgt) [%]" causality="parameter" variability="tunable">
      <Real unit="%" min="-100" max="100" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="fault_vgt_offset_time" valueReference="411" description="Onset time of fault_vgt_offset [s]" causality="parameter" variability="tunable">
      <Real unit="s" min="-1.7976931348623157e308" max="1.7976931348623157e308" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="fault_p_im_bias" valueReference="412" description="Additive bias of the p_im sensor (output p_im; p_im_true and the dynamics are unaffected) [Pa]" causality="parameter" variability="tunable">
      <Real unit="Pa" displayUnit="bar" min="-1000000" max="1000000" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="fault_p_im_bias_time" valueReference="413" description="Onset time of fault_p_im_bias [s]" causality="parameter" variability="tunable">
      <Real unit="s" min="-1.7976931348623157e308" max="1.7976931348623157e308" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="fault_p_em_bias" valueReference="414" description="Additive bias of the p_em sensor [Pa]" causality="parameter" variability="tunable">
      <Real unit="Pa" displayUnit="bar" min="-1000000" max="1000000" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="fault_p_em_bias_time" valueReference="415" description="Onset time of fault_p_em_bias [s]" causality="parameter" variability="tunable">
      <Real unit="s" min="-1.7976931348623157e308" max="1.7976931348623157e308" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="fault_W_c_bias" valueReference="416" description="Additive bias of the W_c sensor [kg/s]" causality="parameter" variability="tunable">
      <Real unit="kg/s" displayUnit="g/s" min="-1" max="1" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="fault_W_c_bias_time" valueReference="417" description="Onset time of fault_W_c_bias [s]" causality="parameter" variability="tunable">
      <Real unit="s" min="-1.7976931348623157e308" max="1.7976931348623157e308" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="h_max" valueReference="500" description="Internal fixed RK4 step (docs/plant-model.md#integration); sub-steps are also cut at dead-time switching instants and fault onsets. Allowed (0, 5 ms]; above 2 ms a warning" causality="parameter" variability="fixed">
      <Real unit="s" min="1e-6" max="0.005" start="0.001"/>
    </ScalarVariable>
    <ScalarVariable name="egr_actuator_dynamics" valueReference="501" description="EGR actuator dead time and lags on (Simulink control.u_egract; docs/plant-model.md#egr-actuator); off: the saturated command acts directly" causality="parameter" variability="fixed">
      <Boolean start="true"/>
    </ScalarVariable>
    <ScalarVariable name="vgt_actuator_dynamics" valueReference="502" description="VGT actuator dead time and lag on (Simulink control.u_vgtact; docs/plant-model.md#turbine-and-vgt); off: the saturated command acts directly" causality="parameter" variability="fixed">
      <Boolean start="true"/>
    </ScalarVariable>
    <ScalarVariable name="init_steady_state" valueReference="503" description="Start at the steady state of the initial inputs (docs/plant-model.md#initialisation); false: the Simulink initial conditions (docs/plant-model.md#states)" causality="parameter" variability="fixed">
      <Boolean start="true"/>
    </ScalarVariable>
    <ScalarVariable name="converged_loop" valueReference="504" description="Solve the cylinder-temperature loop at every evaluation (docs/plant-model.md#cylinder-out-temperature; not Simulink-exact); default false = one iteration with memory" causality="parameter" variability="fixed">
      <Boolean start="false"/>
    </ScalarVariable>
    <ScalarVariable name="solver" valueReference="505" description="Time integration: RK4 (fixed step h_max, Simulink memory semantics, default) or ADAPTIVE (error-controlled Rosenbrock-W ROS34PW2, cylinder loop converged, relative tolerance of fmi2SetupExperiment else rel_tol)" causality="parameter" variability="fixed">
      <Enumeration declaredType="Solver" start="1"/>
    </ScalarVariable>
    <ScalarVariable name="solver_code" valueReference="507" description="Integer mirror of the Solver Enumeration (1 RK4, 2 ADAPTIVE) for importers without Enumeration support" causality="parameter" variability="fixed">
      <Integer min="1" max="2" start="1"/>
    </ScalarVariable>
    <ScalarVariable name="rel_tol" valueReference="506" description="Relative tolerance of the ADAPTIVE solver when fmi2SetupExperiment defines none (importers that pass the DefaultExperiment tolerance, 1e-6, as fmpy and fmuCheck do, define one: set the tolerance in the importer; absolute tolerances rel_tol times the typical size of each state: 1e5 Pa, 0.2, 1e4 rad/s, 100 %)" causality="parameter" variability="fixed">
      <Real min="1e-12" max="0.01" start="1e-6"/>
    </ScalarVariable>
    <ScalarVariable name="init_u_egr" valueReference="508" description="EGR command of the steady state the plant starts at (init_steady_state) when the input u_egr is not set before initialization; a u_egr set before initialization is used instead (docs/fmi-design.md#default-run)" causality="parameter" variability="fixed">
      <Real unit="%" min="0" max="100" start="80"/>
    </ScalarVariable>
    <ScalarVariable name="init_u_vgt" valueReference="509" description="VGT command of the steady state the plant starts at (init_steady_state) when the input u_vgt is not set before initialization; a u_vgt set before initialization is used instead. Default 75 % with the start value u_vgt = 65 %: the default run is the published VGT step 75 -&gt; 65 % at t = 0 (docs/fmi-design.md#default-run)" causality="parameter" variability="fixed">
      <Real unit="%" min="20" max="100" start="75"/>
    </ScalarVariable>
    <ScalarVariable name="u_egr1" valueReference="600" description="EGR actuator lag state 1, state 6 (docs/plant-model.md#egr-actuator)" causality="local" variability="continuous">
      <Real unit="%"/>
    </ScalarVariable>
    <ScalarVariable name="u_egr2" valueReference="601" description="EGR actuator lag state 2, state 7 (docs/plant-model.md#egr-actuator)" causality="local" variability="continuous">
      <Real unit="%"/>
    </ScalarVariable>
    <ScalarVariable name="f_egr" valueReference="602" description="EGR effective area ratio (E2 in docs/plant-model.md#egr-valve)" causality="local" variability="continuous">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="Psi_egr" valueReference="603" description="EGR pressure-ratio function (E4 in docs/plant-model.md#egr-valve)" causality="local" variability="continuous">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="f_vgt" valueReference="604" description="VGT effective area ratio (V6 in docs/plant-model.md#turbine-and-vgt)" causality="local" variability="continuous">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="Phi_c" valueReference="605" description="Compressor flow coefficient (K4 in docs/plant-model.md#compressor)" causality="local" variability="continuous">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="c_m" valueReference="606" description="Turbine efficiency curvature (V4 in docs/plant-model.md#turbine-and-vgt)" causality="local" variability="continuous">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="X_Oe" valueReference="607" description="Cylinder-out O2 mass fraction (C6 in docs/plant-model.md#cylinder-flows)" causality="local" variability="continuous">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="rhs_evaluations" valueReference="608" description="Right-hand-side evaluations made by fmi2DoStep since initialization (solver work: 4 per internal RK4 step; the ADAPTIVE stages and Jacobians)" causality="local" variability="discrete">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="solver_steps" valueReference="609" description="Internal solver steps accepted since initialization" causality="local" variability="discrete">
      <Real/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="5" dependencies="" dependenciesKind=""/>
      <Unknown index="6" dependencies="" dependenciesKind=""/>
      <Unknown index="7" dependencies="" dependenciesKind=""/>
      <Unknown index="8" dependencies="" dependenciesKind=""/>
      <Unknown index="9" dependencies="" dependenciesKind=""/>
      <Unknown index="10" dependencies="" dependenciesKind=""/>
      <Unknown index="11" dependencies="" dependenciesKind=""/>
      <Unknown index="12" dependencies="" dependenciesKind=""/>
      <Unknown index="13" dependencies="" dependenciesKind=""/>
      <Unknown index="15" dependencies="3" dependenciesKind="dependent"/>
      <Unknown index="16" dependencies="4" dependenciesKind="dependent"/>
      <Unknown index="17" dependencies="1 2 3" dependenciesKind="dependent dependent dependent"/>
      <Unknown index="18" dependencies="1 2 4" dependenciesKind="dependent dependent dependent"/>
      <Unknown index="22" dependencies="1 2" dependenciesKind="dependent dependent"/>
      <Unknown index="23" dependencies="1 2 3" dependenciesKind="dependent dependent dependent"/>
      <Unknown index="24" dependencies="1 2" dependenciesKind="dependent dependent"/>
      <Unknown index="25" dependencies="1 2" dependenciesKind="dependent dependent"/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="5"/>
      <Unknown index="6"/>
      <Unknown index="7"/>
      <Unknown index="8"/>
      <Unknown index="9"/>
      <Unknown index="10"/>
      <Unknown index="11"/>
      <Unknown index="12"/>
      <Unknown index="13"/>
      <Unknown index="15"/>
      <Unknown index="16"/>
      <Unknown index="17"/>
      <Unknown index="18"/>
      <Unknown index="22"/>
      <Unknown index="23"/>
      <Unknown index="24"/>
      <Unknown index="25"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
