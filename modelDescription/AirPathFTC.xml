<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="AirPathFTC" guid="{e6c1e807-bf0d-3333-3eba-91ed25f14b01}" description="Sliding-mode FDI/FTC controller of the EGR/VGT diesel air path (STA, VGSTA, CESTA, ISM with adaptive fault estimation, leak detection, directional anti-windup), sampled at sample_period" author="diesel-airpath-ftc contributors" version="0.1.0" license="LGPL-3.0-or-later" generationTool="fmi2-rs 0.1.0" variableNamingConvention="structured" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="AirPathFTC" needsExecutionTool="false" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="false" maxOutputDerivativeOrder="0" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="false"/>
  <UnitDefinitions>
    <Unit name="%">
      <BaseUnit factor="0.01"/>
    </Unit>
    <Unit name="1/s">
      <BaseUnit s="-1"/>
    </Unit>
    <Unit name="K">
      <BaseUnit K="1"/>
      <DisplayUnit name="degC" factor="1" offset="-273.15"/>
    </Unit>
    <Unit name="Pa">
      <BaseUnit kg="1" m="-1" s="-2"/>
      <DisplayUnit name="bar" factor="1e-5" offset="0"/>
    </Unit>
    <Unit name="Pa/s2"/>
    <Unit name="kg/s">
      <BaseUnit kg="1" s="-1"/>
      <DisplayUnit name="g/s" factor="1000" offset="0"/>
    </Unit>
    <Unit name="kg/s3"/>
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
    <SimpleType name="Diagnosis">
      <Enumeration>
        <Item name="NONE" value="1" description="No fault detected"/>
        <Item name="EGR_FLOW" value="2" description="Multiplicative EGR flow fault"/>
        <Item name="VGT_FLOW" value="3" description="Multiplicative VGT flow fault"/>
        <Item name="EGR_LEAK" value="4" description="Additive EGR leak"/>
        <Item name="EGR_STUCK" value="5" description="EGR valve stuck"/>
        <Item name="VGT_STUCK" value="6" description="VGT stuck"/>
        <Item name="SENSOR_P_IM" value="7" description="Bias of the p_im sensor"/>
        <Item name="SENSOR_P_EM" value="8" description="Bias of the p_em sensor"/>
        <Item name="SENSOR_W_C" value="9" description="Bias of the W_c sensor"/>
        <Item name="UNKNOWN" value="10" description="A fault is detected but not (yet) isolated"/>
      </Enumeration>
    </SimpleType>
    <SimpleType name="Algorithm">
      <Enumeration>
        <Item name="STA" value="1" description="Super-twisting algorithm (thesis 5.1-5.2, docs/controller.md#sta)"/>
        <Item name="VGSTA" value="2" description="Variable-gain STA (thesis 5.15-5.24)"/>
        <Item name="CESTA" value="3" description="Certainty-equivalence STA with the sign-integral adaptation law (thesis 6.13, MIMO normalised form)"/>
        <Item name="CESTA_L2" value="4" description="CESTA with the Lyapunov-2 adaptation law (thesis 6.3.1.2, docs/controller.md#cesta_l2)"/>
        <Item name="ISM" value="5" description="Integral sliding mode (docs/controller.md#ism-formulation: the thesis (6.40) is degenerate)"/>
        <Item name="ISM_ADAPTIVE" value="6" description="ISM with the adaptive part (thesis 6.44-6.47, docs/controller.md#ism_adaptive)"/>
        <Item name="PI" value="7" description="Decoupled PI baseline on the same W_c / p_em outputs"/>
      </Enumeration>
    </SimpleType>
    <SimpleType name="Discretisation">
      <Enumeration>
        <Item name="EULER" value="1" description="Explicit Euler with sign(s)"/>
        <Item name="BOUNDARY_LAYER" value="2" description="sign(s) replaced by sat(s/eps_bl)"/>
        <Item name="IMPLICIT" value="3" description="Implicit (Brogliato-Polyakov-Efimov) discretisation of the STA"/>
      </Enumeration>
    </SimpleType>
    <SimpleType name="SetpointSource">
      <Enumeration>
        <Item name="MAP" value="1" description="lambda_O / x_egr set-points from the generated map (docs/controller.md#set-point-map)"/>
        <Item name="INPUTS" value="2" description="lambda_O / x_egr set-points from the inputs lambda_O_ref_in, x_egr_ref_in"/>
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
    <ScalarVariable name="n_e" valueReference="100" description="Engine speed (exogenous); clamped to [500, 2000] rpm inside" causality="input" variability="continuous">
      <Real unit="rpm" min="0" max="10000" start="1500"/>
    </ScalarVariable>
    <ScalarVariable name="u_delta" valueReference="101" description="Injected fuel per cycle and cylinder (exogenous); clamped to [1, 250] inside" causality="input" variability="continuous">
      <Real unit="mg/cycle" min="0" max="1000" start="120"/>
    </ScalarVariable>
    <ScalarVariable name="p_im" valueReference="102" description="Measured intake manifold pressure (clamped &gt;= 1.005 p_amb inside, docs/controller.md#measurement-clamps)" causality="input" variability="continuous">
      <Real unit="Pa" displayUnit="bar" min="1" max="5000000" start="209268.89"/>
    </ScalarVariable>
    <ScalarVariable name="p_em" valueReference="103" description="Measured exhaust manifold pressure (clamped &gt;= 1.001 p_amb inside)" causality="input" variability="continuous">
      <Real unit="Pa" displayUnit="bar" min="1" max="5000000" start="259239.75"/>
    </ScalarVariable>
    <ScalarVariable name="W_c" valueReference="104" description="Measured compressor mass flow" causality="input" variability="continuous">
      <Real unit="kg/s" displayUnit="g/s" min="0" max="10" start="0.25716058"/>
    </ScalarVariable>
    <ScalarVariable name="omega_t" valueReference="105" description="Turbocharger speed (for the eta_tm gain scheduling)" causality="input" variability="continuous">
      <Real unit="rad/s" displayUnit="rpm" min="0" max="50000" start="7818.8898"/>
    </ScalarVariable>
    <ScalarVariable name="T_em" valueReference="106" description="Exhaust manifold temperature (for k2, b and the inversions)" causality="input" variability="continuous">
      <Real unit="K" displayUnit="degC" min="1" max="3000" start="701.56974"/>
    </ScalarVariable>
    <ScalarVariable name="lambda_O_ref_in" valueReference="107" description="Oxygen/fuel ratio set-point, used when setpoint_source = INPUTS (clamped to [1, 20])" causality="input" variability="continuous">
      <Real min="0" max="100" start="2"/>
    </ScalarVariable>
    <ScalarVariable name="x_egr_ref_in" valueReference="108" description="EGR fraction set-point, used when setpoint_source = INPUTS (clamped to [0, 0.6])" causality="input" variability="continuous">
      <Real min="0" max="0.99" start="0.25"/>
    </ScalarVariable>
    <ScalarVariable name="u_egr" valueReference="200" description="EGR valve command (0 closed), within [u_egr_min, u_egr_max]" causality="output" variability="continuous">
      <Real unit="%"/>
    </ScalarVariable>
    <ScalarVariable name="u_vgt" valueReference="201" description="VGT command (0 closed), within [u_vgt_min, u_vgt_max]" causality="output" variability="continuous">
      <Real unit="%"/>
    </ScalarVariable>
    <ScalarVariable name="lambda_O_ref" valueReference="202" description="lambda_O set-point in use" causality="local" variability="continuous">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="x_egr_ref" valueReference="203" description="x_egr set-point in use" causality="local" variability="continuous">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="W_c_ref" valueReference="204" description="Prefiltered compressor flow set-point W_c^d (docs/controller.md#set-point-transform)" causality="local" variability="continuous">
      <Real unit="kg/s" displayUnit="g/s"/>
    </ScalarVariable>
    <ScalarVariable name="p_im_ref" valueReference="205" description="Prefiltered intake pressure set-point p_im^d (Newton on eta_vol)" causality="local" variability="continuous">
      <Real unit="Pa" displayUnit="bar"/>
    </ScalarVariable>
    <ScalarVariable name="p_em_ref" valueReference="206" description="Prefiltered exhaust pressure set-point p_em^d (eta_cmt and T_em at the set-point)" causality="local" variability="continuous">
      <Real unit="Pa" displayUnit="bar"/>
    </ScalarVariable>
    <ScalarVariable name="S_1" valueReference="207" description="Relative W_c tracking error (W_c - W_c_ref)/W_c_ref" causality="local" variability="continuous">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="S_2" valueReference="208" description="Relative p_em tracking error (p_em - p_em_ref)/p_em_ref" causality="local" variability="continuous">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="W_egr_dem" valueReference="209" description="Demanded (actual) EGR flow after reallocation" causality="local" variability="continuous">
      <Real unit="kg/s" displayUnit="g/s"/>
    </ScalarVariable>
    <ScalarVariable name="W_t_dem" valueReference="210" description="Demanded (actual) turbine flow after reallocation" causality="local" variability="continuous">
      <Real unit="kg/s" displayUnit="g/s"/>
    </ScalarVariable>
    <ScalarVariable name="Delta_hat_egr" valueReference="211" description="EGR flow fault estimate (W_act = (1 + Delta) W_nom); 0 for non-adaptive algorithms" causality="output" variability="continuous">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="Delta_hat_vgt" valueReference="212" description="VGT flow fault estimate; 0 for non-adaptive algorithms" causality="output" variability="continuous">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="leak_hat_egr" valueReference="213" description="Additive EGR leak estimate (regression of the intake-balance EGR flow excess on the nominal valve flow and a constant)" causality="output" variability="continuous">
      <Real unit="kg/s" displayUnit="g/s"/>
    </ScalarVariable>
    <ScalarVariable name="fault_egr" valueReference="214" description="EGR flow fault detected (|Delta_hat_egr| &gt; threshold for the hold time, not gated)" causality="output" variability="discrete">
      <Boolean/>
    </ScalarVariable>
    <ScalarVariable name="fault_vgt" valueReference="215" description="VGT flow fault detected" causality="output" variability="discrete">
      <Boolean/>
    </ScalarVariable>
    <ScalarVariable name="fault_leak" valueReference="216" description="Additive EGR leak detected (leak_hat_egr &gt; leak_threshold for the hold time)" causality="output" variability="discrete">
      <Boolean/>
    </ScalarVariable>
    <ScalarVariable name="sat_egr" valueReference="217" description="EGR command saturated (demand outside [u_egr_min, u_egr_max])" causality="local" variability="discrete">
      <Boolean/>
    </ScalarVariable>
    <ScalarVariable name="sat_vgt" valueReference="218" description="VGT command saturated" causality="local" variability="discrete">
      <Boolean/>
    </ScalarVariable>
    <ScalarVariable name="u_delta_max" valueReference="219" description="Smoke limit: the largest fuel that keeps lambda_O &gt;= lambda_min for the oxygen the cylinders receive now (observer of the intake/exhaust oxygen fractions on the measured flows); a master applies min(driver fuel, u_delta_max) to the engine" causality="output" variability="continuous">
      <Real unit="mg/cycle"/>
    </ScalarVariable>
    <ScalarVariable name="fault_egr_stuck" valueReference="220" description="EGR valve stuck isolated (detectable only once the command moves away from the stuck position); the valve is then held" causality="output" variability="discrete">
      <Boolean/>
    </ScalarVariable>
    <ScalarVariable name="fault_vgt_stuck" valueReference="221" description="VGT stuck isolated (detectable only once the command moves away from the stuck position); the VGT is then held" causality="output" variability="discrete">
      <Boolean/>
    </ScalarVariable>
    <ScalarVariable name="fault_sensor_p_im" valueReference="222" description="Bias of the p_im sensor isolated; the controller then uses p_im - sensor_bias_hat" causality="output" variability="discrete">
      <Boolean/>
    </ScalarVariable>
    <ScalarVariable name="fault_sensor_p_em" valueReference="223" description="Bias of the p_em sensor isolated; the controller then uses p_em - sensor_bias_hat" causality="output" variability="discrete">
      <Boolean/>
    </ScalarVariable>
    <ScalarVariable name="fault_sensor_W_c" valueReference="224" description="Bias of the W_c sensor isolated; the controller then uses W_c - sensor_bias_hat" causality="output" variability="discrete">
      <Boolean/>
    </ScalarVariable>
    <ScalarVariable name="diagnosis" valueReference="225" description="Isolated fault class (UNKNOWN: detected, not yet isolable; see docs/diagnosis.md)" causality="output" variability="discrete">
      <Enumeration declaredType="Diagnosis"/>
    </ScalarVariable>
    <ScalarVariable name="diagnosis_code" valueReference="226" description="Integer mirror of the Diagnosis Enumeration (1 NONE, 2 EGR_FLOW, 3 VGT_FLOW, 4 EGR_LEAK, 5 EGR_STUCK, 6 VGT_STUCK, 7 SENSOR_P_IM, 8 SENSOR_P_EM, 9 SENSOR_W_C, 10 UNKNOWN) for importers without Enumeration support" causality="output" variability="discrete">
      <Integer min="1" max="10"/>
    </ScalarVariable>
    <ScalarVariable name="sensor_bias_hat" valueReference="227" description="Estimated bias of the isolated sensor in that sensor's unit (Pa for p_im and p_em, kg/s for W_c); 0 when no sensor fault is isolated" causality="output" variability="continuous">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="algorithm" valueReference="300" description="Control algorithm" causality="parameter" variability="fixed">
      <Enumeration declaredType="Algorithm" start="4"/>
    </ScalarVariable>
    <ScalarVariable name="algorithm_code" valueReference="362" description="Integer mirror of the Algorithm Enumeration (1 STA, 2 VGSTA, 3 CESTA, 4 CESTA_L2, 5 ISM, 6 ISM_ADAPTIVE, 7 PI) for importers without Enumeration support" causality="parameter" variability="fixed">
      <Integer min="1" max="7" start="4"/>
    </ScalarVariable>
    <ScalarVariable name="discretisation" valueReference="302" description="Discretisation of the sliding-mode terms (docs/controller.md#discretisation)" causality="parameter" variability="fixed">
      <Enumeration declaredType="Discretisation" start="2"/>
    </ScalarVariable>
    <ScalarVariable name="discretisation_code" valueReference="363" description="Integer mirror of the Discretisation Enumeration (1 EULER, 2 BOUNDARY_LAYER, 3 IMPLICIT) for importers without Enumeration support" causality="parameter" variability="fixed">
      <Integer min="1" max="3" start="2"/>
    </ScalarVariable>
    <ScalarVariable name="setpoint_source" valueReference="303" description="Source of the lambda_O / x_egr set-points" causality="parameter" variability="fixed">
      <Enumeration declaredType="SetpointSource" start="1"/>
    </ScalarVariable>
    <ScalarVariable name="setpoint_source_code" valueReference="364" description="Integer mirror of the SetpointSource Enumeration (1 MAP, 2 INPUTS) for importers without Enumeration support" causality="parameter" variability="fixed">
      <Integer min="1" max="2" start="1"/>
    </ScalarVariable>
    <ScalarVariable name="sample_period" valueReference="301" description="Controller sample period Ts (own sample clock t_k = t0 + k Ts), in [1e-4, 0.1] s" causality="parameter" variability="fixed">
      <Real unit="s" min="0.0001" max="0.1" start="0.01"/>
    </ScalarVariable>
    <ScalarVariable name="eps_bl" valueReference="304" description="Boundary-layer width eps in normalised units (sign(s) -&gt; sat(s/eps))" causality="parameter" variability="fixed">
      <Real min="1e-5" max="10" start="0.05"/>
    </ScalarVariable>
    <ScalarVariable name="tau" valueReference="305" description="Reduced-model turbo time constant tau (constant 0.08 s, docs/controller.md#reduced-model)" causality="parameter" variability="fixed">
      <Real unit="s" min="0.001" max="10" start="0.08"/>
    </ScalarVariable>
    <ScalarVariable name="tau_f" valueReference="306" description="Set-point prefilter time constant (derivative fed forward)" causality="parameter" variability="fixed">
      <Real unit="s" min="0.001" max="100" start="0.3"/>
    </ScalarVariable>
    <ScalarVariable name="w_scale" valueReference="307" description="Normalisation of s1 = (W_c - W_c_ref)/w_scale" causality="parameter" variability="fixed">
      <Real unit="kg/s" displayUnit="g/s" min="0.0001" max="100" start="0.1"/>
    </ScalarVariable>
    <ScalarVariable name="p_scale" valueReference="308" description="Normalisation of s2 = (p_em - p_em_ref)/p_scale" causality="parameter" variability="fixed">
      <Real unit="Pa" displayUnit="bar" min="100" max="100000000" start="100000"/>
    </ScalarVariable>
    <ScalarVariable name="sta_k1[1]" valueReference="309" description="STA/CESTA gain k1 of the W_c channel (normalised)" causality="parameter" variability="fixed">
      <Real min="0.001" max="1000" start="3"/>
    </ScalarVariable>
    <ScalarVariable name="sta_k1[2]" valueReference="310" description="STA/CESTA gain k1 of the p_em channel" causality="parameter" variability="fixed">
      <Real min="0.001" max="1000" start="3"/>
    </ScalarVariable>
    <ScalarVariable name="sta_k2[1]" valueReference="311" description="STA/CESTA gain k2 of the W_c channel" causality="parameter" variability="fixed">
      <Real min="0.001" max="1000" start="3"/>
    </ScalarVariable>
    <ScalarVariable name="sta_k2[2]" valueReference="312" description="STA/CESTA gain k2 of the p_em channel" causality="parameter" variability="fixed">
      <Real min="0.001" max="1000" start="3"/>
    </ScalarVariable>
    <ScalarVariable name="cesta_k1[1]" valueReference="355" description="STA gain k1 of CESTA / CESTA_L2, W_c channel" causality="parameter" variability="fixed">
      <Real min="0.001" max="1000" start="3.6"/>
    </ScalarVariable>
    <ScalarVariable name="cesta_k1[2]" valueReference="356" description="STA gain k1 of CESTA / CESTA_L2, p_em channel" causality="parameter" variability="fixed">
      <Real min="0.001" max="1000" start="3.6"/>
    </ScalarVariable>
    <ScalarVariable name="cesta_k2[1]" valueReference="357" description="STA gain k2 of CESTA / CESTA_L2 (and K2 of the 6.13 law), W_c channel" causality="parameter" variability="fixed">
      <Real min="0.001" max="1000" start="2.8"/>
    </ScalarVariable>
    <ScalarVariable name="cesta_k2[2]" valueReference="358" description="STA gain k2 of CESTA / CESTA_L2, p_em channel" causality="parameter" variability="fixed">
      <Real min="0.001" max="1000" start="2.8"/>
    </ScalarVariable>
    <ScalarVariable name="vg_eps" valueReference="313" description="VGSTA epsilon (thesis 5.23)" causality="parameter" variability="fixed">
      <Real min="0.001" max="100" start="0.3"/>
    </ScalarVariable>
    <ScalarVariable name="vg_beta" valueReference="314" description="VGSTA beta (thesis 5.23)" causality="parameter" variability="fixed">
      <Real min="0.001" max="100" start="0.5"/>
    </ScalarVariable>
    <ScalarVariable name="vg_delta" valueReference="315" description="VGSTA delta (thesis 5.23)" causality="parameter" variability="fixed">
      <Real min="0.001" max="1000" start="1.4"/>
    </ScalarVariable>
    <ScalarVariable name="vg_k3" valueReference="316" description="VGSTA linear gain k3 (thesis 5.16)" causality="parameter" variability="fixed">
      <Real min="0" max="1000" start="2"/>
    </ScalarVariable>
    <ScalarVariable name="vg_delta_bar[1]" valueReference="317" description="VGSTA EGR fault bound in rho2" causality="parameter" variability="fixed">
      <Real min="0" max="10" start="0.2"/>
    </ScalarVariable>
    <ScalarVariable name="vg_delta_bar[2]" valueReference="318" description="VGSTA VGT fault bound in rho2" causality="parameter" variability="fixed">
      <Real min="0" max="10" start="0.1"/>
    </ScalarVariable>
    <ScalarVariable name="vg_k1_max" valueReference="319" description="Cap of the VGSTA gain k1" causality="parameter" variability="fixed">
      <Real min="0.001" max="10000" start="10"/>
    </ScalarVariable>
    <ScalarVariable name="ism_lambda" valueReference="320" description="ISM Lambda" causality="parameter" variability="fixed">
      <Real unit="1/s" min="0.001" max="1000" start="3"/>
    </ScalarVariable>
    <ScalarVariable name="ism_m" valueReference="321" description="ISM M" causality="parameter" variability="fixed">
      <Real min="0.001" max="1000" start="3"/>
    </ScalarVariable>
    <ScalarVariable name="isma_m" valueReference="359" description="M of ISM_ADAPTIVE" causality="parameter" variability="fixed">
      <Real min="0.001" max="1000" start="2.75"/>
    </ScalarVariable>
    <ScalarVariable name="ism_sigma" valueReference="322" description="ISM sigma (leakage of the integral)" causality="parameter" variability="fixed">
      <Real unit="1/s" min="0" max="100" start="0.05"/>
    </ScalarVariable>
    <ScalarVariable name="pi_kp[1]" valueReference="323" description="PI proportional gain, W_c channel" causality="parameter" variability="fixed">
      <Real unit="1/s" min="0" max="1000" start="3"/>
    </ScalarVariable>
    <ScalarVariable name="pi_kp[2]" valueReference="324" description="PI proportional gain, p_em channel" causality="parameter" variability="fixed">
      <Real unit="1/s" min="0" max="1000" start="3"/>
    </ScalarVariable>
    <ScalarVariable name="pi_ki[1]" valueReference="325" description="PI integral gain, W_c channel [1/s2]" causality="parameter" variability="fixed">
      <Real min="0" max="1000" start="3"/>
    </ScalarVariable>
    <ScalarVariable name="pi_ki[2]" valueReference="326" description="PI integral gain, p_em channel [1/s2]" causality="parameter" variability="fixed">
      <Real min="0" max="1000" start="3"/>
    </ScalarVariable>
    <ScalarVariable name="gamma[1]" valueReference="327" description="Adaptation gain of Delta_hat_egr (normalised law)" causality="parameter" variability="fixed">
      <Real unit="1/s" min="0" max="1000" start="0.7"/>
    </ScalarVariable>
    <ScalarVariable name="gamma[2]" valueReference="328" description="Adaptation gain of Delta_hat_vgt" causality="parameter" variability="fixed">
      <Real unit="1/s" min="0" max="1000" start="0.7"/>
    </ScalarVariable>
    <ScalarVariable name="phi0" valueReference="329" description="Regressor normalisation phi0" causality="parameter" variability="fixed">
      <Real min="0.001" max="10000" start="4"/>
    </ScalarVariable>
    <ScalarVariable name="delta_min" valueReference="330" description="Projection lower bound of Delta_hat" causality="parameter" variability="fixed">
      <Real min="-0.99" max="0" start="-0.8"/>
    </ScalarVariable>
    <ScalarVariable name="delta_max" valueReference="331" description="Projection upper bound of Delta_hat" causality="parameter" variability="fixed">
      <Real min="0" max="10" start="3"/>
    </ScalarVariable>
    <ScalarVariable name="fdi_threshold[1]" valueReference="332" description="Detection threshold on |Delta_hat_egr|" causality="parameter" variability="fixed">
      <Real min="0.0001" max="10" start="0.05"/>
    </ScalarVariable>
    <ScalarVariable name="fdi_threshold[2]" valueReference="333" description="Detection threshold on |Delta_hat_vgt|" causality="parameter" variability="fixed">
      <Real min="0.0001" max="10" start="0.08"/>
    </ScalarVariable>
    <ScalarVariable name="fdi_hold" valueReference="334" description="Detection hold time" causality="parameter" variability="fixed">
      <Real unit="s" min="0" max="3600" start="0.5"/>
    </ScalarVariable>
    <ScalarVariable name="fdi_gate" valueReference="335" description="Detection gated for this long after a set-point step" causality="parameter" variability="fixed">
      <Real unit="s" min="0" max="3600" start="2"/>
    </ScalarVariable>
    <ScalarVariable name="leak_threshold" valueReference="336" description="Leak detection threshold on leak_hat_egr" causality="parameter" variability="fixed">
      <Real unit="kg/s" displayUnit="g/s" min="1e-5" max="1" start="0.01"/>
    </ScalarVariable>
    <ScalarVariable name="leak_window" valueReference="337" description="Forgetting window of the leak regression (excess EGR flow from the intake balance on nominal valve flow and a constant)" causality="parameter" variability="fixed">
      <Real unit="s" min="0.01" max="10000" start="10"/>
    </ScalarVariable>
    <ScalarVariable name="leak_ridge" valueReference="338" description="Ridge weight of the additive leak in the regression (prefers the multiplicative explanation when the data cannot tell them apart)" causality="parameter" variability="fixed">
      <Real min="0" max="100000000" start="100"/>
    </ScalarVariable>
    <ScalarVariable name="leak_delta_max" valueReference="360" description="The leak hypothesis needs the regression's multiplicative part |Delta_ls| &lt;= this" causality="parameter" variability="fixed">
      <Real min="0.001" max="100" start="0.5"/>
    </ScalarVariable>
    <ScalarVariable name="leak_reset" valueReference="361" description="Prediction error of the leak regression that restarts it (fault onset)" causality="parameter" variability="fixed">
      <Real unit="kg/s" displayUnit="g/s" min="1e-5" max="10" start="0.008"/>
    </ScalarVariable>
    <ScalarVariable name="u_egr_min" valueReference="340" description="Lower EGR command limit" causality="parameter" variability="fixed">
      <Real unit="%" min="0" max="100" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="u_egr_max" valueReference="341" description="Upper EGR command limit (f_egr is flat above 80.06 %)" causality="parameter" variability="fixed">
      <Real unit="%" min="0" max="100" start="80"/>
    </ScalarVariable>
    <ScalarVariable name="u_vgt_min" valueReference="342" description="Lower VGT command limit" causality="parameter" variability="fixed">
      <Real unit="%" min="20" max="100" start="20"/>
    </ScalarVariable>
    <ScalarVariable name="u_vgt_max" valueReference="343" description="Upper VGT command limit" causality="parameter" variability="fixed">
      <Real unit="%" min="20" max="100" start="100"/>
    </ScalarVariable>
    <ScalarVariable name="u_egr_start" valueReference="344" description="Bumpless start EGR position (output before the first sample; the integrators start so that the first command equals it)" causality="parameter" variability="fixed">
      <Real unit="%" min="0" max="100" start="40"/>
    </ScalarVariable>
    <ScalarVariable name="u_vgt_start" valueReference="345" description="Bumpless start VGT position" causality="parameter" variability="fixed">
      <Real unit="%" min="20" max="100" start="25"/>
    </ScalarVariable>
    <ScalarVariable name="pem_bracket_min" valueReference="346" description="Lower clamp of the bracket in the p_em^d formula (docs/controller.md#exhaust-pressure-set-point)" causality="parameter" variability="fixed">
      <Real min="0.001" max="0.99" start="0.05"/>
    </ScalarVariable>
    <ScalarVariable name="step_n_e" valueReference="347" description="A change of n_e above this in one sample counts as a set-point step (FDI gating)" causality="parameter" variability="fixed">
      <Real unit="rpm" min="0.001" max="10000" start="5"/>
    </ScalarVariable>
    <ScalarVariable name="step_u_delta" valueReference="348" description="A change of u_delta above this in one sample counts as a set-point step" causality="parameter" variability="fixed">
      <Real unit="mg/cycle" min="0.001" max="1000" start="2"/>
    </ScalarVariable>
    <ScalarVariable name="step_rel" valueReference="349" description="A relative change of the raw W_c^d or p_em^d above this in one sample counts as a set-point step" causality="parameter" variability="fixed">
      <Real min="1e-6" max="10" start="0.01"/>
    </ScalarVariable>
    <ScalarVariable name="tau_op" valueReference="350" description="Time constant of the n_e / u_delta filter of the reduced-model drift (0 = off)" causality="parameter" variability="fixed">
      <Real unit="s" min="0" max="100" start="0.1"/>
    </ScalarVariable>
    <ScalarVariable name="sat_hyst" valueReference="351" description="Saturation hysteresis: a saturated actuator leaves the reallocated mode when its demand is this far inside its range" causality="parameter" variability="fixed">
      <Real unit="%" min="0" max="100" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="rate_egr" valueReference="352" description="Slew-rate limit of the EGR command [%/s] (0 = off)" causality="parameter" variability="fixed">
      <Real min="0" max="1000000" start="200"/>
    </ScalarVariable>
    <ScalarVariable name="rate_vgt" valueReference="353" description="Slew-rate limit of the VGT command [%/s] (0 = off)" causality="parameter" variability="fixed">
      <Real min="0" max="1000000" start="100"/>
    </ScalarVariable>
    <ScalarVariable name="freeze_all" valueReference="354" description="Under saturation adapt only from the served row, and freeze both fault estimates during set-point transients" causality="parameter" variability="fixed">
      <Boolean start="true"/>
    </ScalarVariable>
    <ScalarVariable name="lambda_min" valueReference="365" description="Smoke limit: lowest oxygen/fuel ratio lambda_O that the fuel limit u_delta_max allows" causality="parameter" variability="fixed">
      <Real min="1" max="5" start="1.2"/>
    </ScalarVariable>
    <ScalarVariable name="fdi_gate_rel" valueReference="366" description="Detection also gated while the prefiltered W_c_ref or p_em_ref lags its raw target by more than this (relative; ramps, start-up)" causality="parameter" variability="fixed">
      <Real min="0.0001" max="10" start="0.02"/>
    </ScalarVariable>
    <ScalarVariable name="bumpless_v_max" valueReference="367" description="Bound of the start-up sdot that the bumpless integrator initialisation reproduces (normalised units/s); beyond it the start positions are taken as not the plant's" causality="parameter" variability="fixed">
      <Real min="0.001" max="1000" start="0.5"/>
    </ScalarVariable>
    <ScalarVariable name="boost_floor" valueReference="392" description="Boost floor of the reduced model's W_c row relative to p_im_ref: below it the row is scaled down by the ratio of the pressure-ratio terms (0 = off)" causality="parameter" variability="fixed">
      <Real min="0" max="1" start="1"/>
    </ScalarVariable>
    <ScalarVariable name="turbo_k" valueReference="390" description="Gain of the turbo-speed correction of the p_em reference: p_em_ref is raised by turbo_k*p_em_ref*(omega_t_ref - omega_t)/omega_t_ref (0 = off)" causality="parameter" variability="fixed">
      <Real min="0" max="5" start="0.25"/>
    </ScalarVariable>
    <ScalarVariable name="turbo_max" valueReference="391" description="Bound of the turbo-speed correction of the p_em reference, relative to p_em_ref" causality="parameter" variability="fixed">
      <Real min="0" max="0.5" start="0.15"/>
    </ScalarVariable>
    <ScalarVariable name="turbo_hold" valueReference="393" description="In a set-point transient the fault estimates hold while the turbo-speed correction exceeds this (relative to p_em_ref)" causality="parameter" variability="fixed">
      <Real min="0" max="0.5" start="0.01"/>
    </ScalarVariable>
    <ScalarVariable name="air_on" valueReference="394" description="Air priority at start-up: with the turbo speed more than this below omega_t_ref (relative) the EGR is held closed (0 = off)" causality="parameter" variability="fixed">
      <Real min="0" max="0.9" start="0.1"/>
    </ScalarVariable>
    <ScalarVariable name="air_off" valueReference="395" description="Air priority: release (and end of the landing) once the turbo-speed lag is below this (relative to omega_t_ref)" causality="parameter" variability="fixed">
      <Real min="0" max="0.9" start="0.02"/>
    </ScalarVariable>
    <ScalarVariable name="air_stall" valueReference="396" description="Air priority: release once the turbo-speed lag has not fallen for this long" causality="parameter" variability="fixed">
      <Real unit="s" min="0" max="30" start="0.5"/>
    </ScalarVariable>
    <ScalarVariable name="air_rate" valueReference="399" description="Air priority: the fall of the turbo-speed lag per second that counts as progress" causality="parameter" variability="fixed">
      <Real unit="1/s" min="0" max="1" start="0.02"/>
    </ScalarVariable>
    <ScalarVariable name="air_max" valueReference="397" description="Air priority: longest hold of the EGR, and longest landing after it" causality="parameter" variability="fixed">
      <Real unit="s" min="0" max="30" start="3"/>
    </ScalarVariable>
    <ScalarVariable name="air_lam" valueReference="387" description="Air priority: release once the fresh air per fuel is this times lambda_O_ref (0 = never)" causality="parameter" variability="fixed">
      <Real min="0" max="2" start="1.04"/>
    </ScalarVariable>
    <ScalarVariable name="air_share" valueReference="388" description="Air priority: armed only if the set-point EGR flow is less than this share of the exhaust flow (0 = always)" causality="parameter" variability="fixed">
      <Real min="0" max="1" start="0.33"/>
    </ScalarVariable>
    <ScalarVariable name="air_wc" valueReference="389" description="Air priority: after the hold the W_c reference is lowered by this times the relative turbo-speed lag" causality="parameter" variability="fixed">
      <Real min="0" max="3" start="1"/>
    </ScalarVariable>
    <ScalarVariable name="air_handover" valueReference="398" description="Air priority: the W_c reference follows the measured W_c during the hold (bumpless release)" causality="parameter" variability="fixed">
      <Boolean start="true"/>
    </ScalarVariable>
    <ScalarVariable name="obs_sigma[1]" valueReference="339" description="Law-path observer: largest measurement noise sigma (the gains follow the measured noise up to it) of p_im (0 = unfiltered)" causality="parameter" variability="fixed">
      <Real unit="Pa" displayUnit="bar" min="0" max="1000000" start="500"/>
    </ScalarVariable>
    <ScalarVariable name="obs_sigma[2]" valueReference="368" description="Law-path observer: largest measurement noise sigma (the gains follow the measured noise up to it) of p_em (0 = unfiltered)" causality="parameter" variability="fixed">
      <Real unit="Pa" displayUnit="bar" min="0" max="1000000" start="1000"/>
    </ScalarVariable>
    <ScalarVariable name="obs_sigma[3]" valueReference="369" description="Law-path observer: largest measurement noise sigma (the gains follow the measured noise up to it) of W_c (0 = unfiltered)" causality="parameter" variability="fixed">
      <Real unit="kg/s" displayUnit="g/s" min="0" max="1000000" start="0.002"/>
    </ScalarVariable>
    <ScalarVariable name="obs_accel[1]" valueReference="384" description="Law-path observer: rate of change of the model error of p_im" causality="parameter" variability="fixed">
      <Real unit="Pa/s2" min="1e-9" max="1000000000000" start="3000"/>
    </ScalarVariable>
    <ScalarVariable name="obs_accel[2]" valueReference="385" description="Law-path observer: rate of change of the model error of p_em" causality="parameter" variability="fixed">
      <Real unit="Pa/s2" min="1e-9" max="1000000000000" start="100000"/>
    </ScalarVariable>
    <ScalarVariable name="obs_accel[3]" valueReference="386" description="Law-path observer: rate of change of the model error of W_c" causality="parameter" variability="fixed">
      <Real unit="kg/s3" min="1e-9" max="1000000000000" start="0.1"/>
    </ScalarVariable>
    <ScalarVariable name="diag_tau" valueReference="370" description="Diagnosis residual filter time constant (docs/diagnosis.md)" causality="parameter" variability="fixed">
      <Real unit="s" min="0.02" max="2" start="0.2"/>
    </ScalarVariable>
    <ScalarVariable name="diag_drift[1]" valueReference="371" description="Diagnosis CUSUM drift of r_comp (largest fault-free residual level)" causality="parameter" variability="fixed">
      <Real unit="kg/s" displayUnit="g/s" min="1e-6" max="1" start="0.002"/>
    </ScalarVariable>
    <ScalarVariable name="diag_drift[2]" valueReference="372" description="Diagnosis CUSUM drift of r_turbo (largest fault-free residual level)" causality="parameter" variability="fixed">
      <Real unit="kg/s" displayUnit="g/s" min="1e-6" max="1" start="0.004"/>
    </ScalarVariable>
    <ScalarVariable name="diag_drift[3]" valueReference="373" description="Diagnosis CUSUM drift of r_turbo_map (largest fault-free residual level)" causality="parameter" variability="fixed">
      <Real unit="kg/s" displayUnit="g/s" min="1e-6" max="1" start="0.004"/>
    </ScalarVariable>
    <ScalarVariable name="diag_drift[4]" valueReference="374" description="Diagnosis CUSUM drift of r_egr (largest fault-free residual level)" causality="parameter" variability="fixed">
      <Real unit="kg/s" displayUnit="g/s" min="1e-6" max="1" start="0.002"/>
    </ScalarVariable>
    <ScalarVariable name="diag_drift[5]" valueReference="375" description="Diagnosis CUSUM drift of r_vgt (below the largest fault-free residual, docs/diagnosis.md#thresholds)" causality="parameter" variability="fixed">
      <Real unit="kg/s" displayUnit="g/s" min="1e-6" max="1" start="0.003"/>
    </ScalarVariable>
    <ScalarVariable name="diag_alarm[1]" valueReference="376" description="Diagnosis CUSUM threshold of r_comp [kg/s s]" causality="parameter" variability="fixed">
      <Real min="1e-6" max="1" start="0.001"/>
    </ScalarVariable>
    <ScalarVariable name="diag_alarm[2]" valueReference="377" description="Diagnosis CUSUM threshold of r_turbo [kg/s s]" causality="parameter" variability="fixed">
      <Real min="1e-6" max="1" start="0.002"/>
    </ScalarVariable>
    <ScalarVariable name="diag_alarm[3]" valueReference="378" description="Diagnosis CUSUM threshold of r_turbo_map [kg/s s]" causality="parameter" variability="fixed">
      <Real min="1e-6" max="1" start="0.002"/>
    </ScalarVariable>
    <ScalarVariable name="diag_alarm[4]" valueReference="379" description="Diagnosis CUSUM threshold of r_egr [kg/s s]" causality="parameter" variability="fixed">
      <Real min="1e-6" max="1" start="0.001"/>
    </ScalarVariable>
    <ScalarVariable name="diag_alarm[5]" valueReference="380" description="Diagnosis CUSUM threshold of r_vgt [kg/s s]" causality="parameter" variability="fixed">
      <Real min="1e-6" max="1" start="0.0025"/>
    </ScalarVariable>
    <ScalarVariable name="diag_fit_sigma[1]" valueReference="381" description="Noise level in the fault-model tests of the filtered EGR path residual" causality="parameter" variability="fixed">
      <Real unit="kg/s" displayUnit="g/s" min="1e-6" max="1" start="0.0008"/>
    </ScalarVariable>
    <ScalarVariable name="diag_fit_sigma[2]" valueReference="382" description="Noise level in the fault-model tests of the filtered VGT path residual" causality="parameter" variability="fixed">
      <Real unit="kg/s" displayUnit="g/s" min="1e-6" max="1" start="0.0015"/>
    </ScalarVariable>
    <ScalarVariable name="diag_ftc" valueReference="383" description="Diagnosis fault tolerance: an isolated sensor bias is removed from that measurement (virtual sensor), a stuck valve is held" causality="parameter" variability="fixed">
      <Boolean start="true"/>
    </ScalarVariable>
    <ScalarVariable name="s1" valueReference="600" description="Normalised sliding variable s1" causality="local" variability="continuous">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="s2" valueReference="601" description="Normalised sliding variable s2" causality="local" variability="continuous">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="z1" valueReference="602" description="Integrator state of row 1 (STA z, ISM z_I or PI)" causality="local" variability="continuous">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="z2" valueReference="603" description="Integrator state of row 2" causality="local" variability="continuous">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="v1" valueReference="604" description="Desired ds1/dt (normalised)" causality="local" variability="continuous">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="v2" valueReference="605" description="Desired ds2/dt (normalised)" causality="local" variability="continuous">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="eta_cmt" valueReference="606" description="Scheduled eta_c eta_tm on the measured signals" causality="local" variability="continuous">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="eta_cmt_ref" valueReference="607" description="eta_c eta_tm at the set-point" causality="local" variability="continuous">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="a" valueReference="608" description="Reduced-model a (thesis 5.11)" causality="local" variability="continuous">
      <Real unit="1/s"/>
    </ScalarVariable>
    <ScalarVariable name="b" valueReference="609" description="Reduced-model b (corrected bracket, docs/controller.md#output-dynamics-bracket)" causality="local" variability="continuous">
      <Real unit="1/s"/>
    </ScalarVariable>
    <ScalarVariable name="k1_1" valueReference="610" description="k1 gain of row 1 in use (VGSTA variable gain)" causality="local" variability="continuous">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="k1_2" valueReference="611" description="k1 gain of row 2 in use" causality="local" variability="continuous">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="W_c_ref_raw" valueReference="612" description="Unfiltered W_c^d" causality="local" variability="continuous">
      <Real unit="kg/s" displayUnit="g/s"/>
    </ScalarVariable>
    <ScalarVariable name="p_em_ref_raw" valueReference="613" description="Unfiltered p_em^d" causality="local" variability="continuous">
      <Real unit="Pa" displayUnit="bar"/>
    </ScalarVariable>
    <ScalarVariable name="W_egr_cmd" valueReference="614" description="Nominal EGR valve flow of the command" causality="local" variability="continuous">
      <Real unit="kg/s" displayUnit="g/s"/>
    </ScalarVariable>
    <ScalarVariable name="W_t_cmd" valueReference="615" description="Nominal turbine flow of the command" causality="local" variability="continuous">
      <Real unit="kg/s" displayUnit="g/s"/>
    </ScalarVariable>
    <ScalarVariable name="W_egr_meas" valueReference="616" description="EGR flow from the intake-manifold balance (filtered)" causality="local" variability="continuous">
      <Real unit="kg/s" displayUnit="g/s"/>
    </ScalarVariable>
    <ScalarVariable name="fault_egr_type" valueReference="617" description="EGR fault type: +1 over-flow, -1 under-flow, 0 none" causality="local" variability="discrete">
      <Integer/>
    </ScalarVariable>
    <ScalarVariable name="fault_vgt_type" valueReference="618" description="VGT fault type: +1 over-flow, -1 under-flow, 0 none" causality="local" variability="discrete">
      <Integer/>
    </ScalarVariable>
    <ScalarVariable name="fdi_gated" valueReference="619" description="Detection gated (within fdi_gate after a set-point step)" causality="local" variability="discrete">
      <Boolean/>
    </ScalarVariable>
    <ScalarVariable name="samples" valueReference="620" description="Number of controller samples taken" causality="local" variability="discrete">
      <Integer/>
    </ScalarVariable>
    <ScalarVariable name="diag_r_comp" valueReference="630" description="Diagnosis residual r_comp (filtered, docs/diagnosis.md)" causality="local" variability="continuous">
      <Real unit="kg/s" displayUnit="g/s"/>
    </ScalarVariable>
    <ScalarVariable name="diag_r_turbo" valueReference="631" description="Diagnosis residual r_turbo (filtered, docs/diagnosis.md)" causality="local" variability="continuous">
      <Real unit="kg/s" displayUnit="g/s"/>
    </ScalarVariable>
    <ScalarVariable name="diag_r_turbo_map" valueReference="632" description="Diagnosis residual r_turbo_map (filtered, docs/diagnosis.md)" causality="local" variability="continuous">
      <Real unit="kg/s" displayUnit="g/s"/>
    </ScalarVariable>
    <ScalarVariable name="diag_r_egr" valueReference="633" description="Diagnosis residual r_egr (filtered, docs/diagnosis.md)" causality="local" variability="continuous">
      <Real unit="kg/s" displayUnit="g/s"/>
    </ScalarVariable>
    <ScalarVariable name="diag_r_vgt" valueReference="634" description="Diagnosis residual r_vgt (filtered, docs/diagnosis.md)" causality="local" variability="continuous">
      <Real unit="kg/s" displayUnit="g/s"/>
    </ScalarVariable>
    <ScalarVariable name="diag_delta_egr" valueReference="635" description="Diagnosis estimate of the EGR flow gain fault (0 unless EGR_FLOW is isolated)" causality="local" variability="continuous">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="diag_delta_vgt" valueReference="636" description="Diagnosis estimate of the VGT flow gain fault (0 unless VGT_FLOW is isolated)" causality="local" variability="continuous">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="diag_leak" valueReference="637" description="Diagnosis estimate of the EGR leak (0 unless EGR_LEAK is isolated)" causality="local" variability="continuous">
      <Real unit="kg/s" displayUnit="g/s"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="10" dependencies="" dependenciesKind=""/>
      <Unknown index="11" dependencies="" dependenciesKind=""/>
      <Unknown index="21" dependencies="" dependenciesKind=""/>
      <Unknown index="22" dependencies="" dependenciesKind=""/>
      <Unknown index="23" dependencies="" dependenciesKind=""/>
      <Unknown index="24" dependencies="" dependenciesKind=""/>
      <Unknown index="25" dependencies="" dependenciesKind=""/>
      <Unknown index="26" dependencies="" dependenciesKind=""/>
      <Unknown index="29" dependencies="" dependenciesKind=""/>
      <Unknown index="30" dependencies="" dependenciesKind=""/>
      <Unknown index="31" dependencies="" dependenciesKind=""/>
      <Unknown index="32" dependencies="" dependenciesKind=""/>
      <Unknown index="33" dependencies="" dependenciesKind=""/>
      <Unknown index="34" dependencies="" dependenciesKind=""/>
      <Unknown index="35" dependencies="" dependenciesKind=""/>
      <Unknown index="36" dependencies="" dependenciesKind=""/>
      <Unknown index="37" dependencies="" dependenciesKind=""/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="10"/>
      <Unknown index="11"/>
      <Unknown index="21"/>
      <Unknown index="22"/>
      <Unknown index="23"/>
      <Unknown index="24"/>
      <Unknown index="25"/>
      <Unknown index="26"/>
      <Unknown index="29"/>
      <Unknown index="30"/>
      <Unknown index="31"/>
      <Unknown index="32"/>
      <Unknown index="33"/>
      <Unknown index="34"/>
      <Unknown index="35"/>
      <Unknown index="36"/>
      <Unknown index="37"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
