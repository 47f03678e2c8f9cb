<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription
  fmiVersion="2.0"
  modelName="CrankshaftTorqueDVM"
  guid="{8c4e8f3e-5b7a-4d2f-9a61-3c2d7e1f0b41}"
  description="Torque design verification method: wheel torque sensors walked back through the driveline to a processed crankshaft torque, compared with the ECM's modeled torque (causal form)"
  author="crankcheck"
  version="0.1.0"
  generationTool="crankcheck"
  variableNamingConvention="structured"
  numberOfEventIndicators="0">
  <CoSimulation
    modelIdentifier="CrankshaftTorqueDVM"
    needsExecutionTool="false"
    canHandleVariableCommunicationStepSize="true"
    canInterpolateInputs="false"
    maxOutputDerivativeOrder="0"
    canRunAsynchronuously="false"
    canBeInstantiatedOnlyOncePerProcess="false"
    canNotUseMemoryManagementFunctions="true"
    canGetAndSetFMUstate="true"
    canSerializeFMUstate="true"
    providesDirectionalDerivative="false"/>
  <UnitDefinitions>
    <Unit name="1"/>
    <Unit name="Hz">
      <BaseUnit s="-1"/>
    </Unit>
    <Unit name="K">
      <BaseUnit K="1"/>
      <DisplayUnit name="degC" offset="-273.15"/>
    </Unit>
    <Unit name="N.m">
      <BaseUnit kg="1" m="2" s="-2"/>
    </Unit>
    <Unit name="kg.m2">
      <BaseUnit kg="1" m="2"/>
    </Unit>
    <Unit name="rad/s">
      <BaseUnit s="-1" rad="1"/>
      <DisplayUnit name="rpm" factor="9.549296585513721"/>
    </Unit>
    <Unit name="s">
      <BaseUnit s="1"/>
    </Unit>
  </UnitDefinitions>
  <LogCategories>
    <Category name="logEvents" description="Informational messages (only while debug logging is on)"/>
    <Category name="logStatusWarning" description="Warnings (always logged)"/>
    <Category name="logStatusError" description="Errors, with the function, the expected and the actual value (always logged)"/>
    <Category name="logStatusFatal" description="Fatal errors (always logged)"/>
    <Category name="logAll" description="All of the above"/>
  </LogCategories>
  <DefaultExperiment startTime="0" stopTime="10" stepSize="0.01"/>
  <ModelVariables>
    <!-- 1 -->
    <ScalarVariable name="wheelTorqueLeft" valueReference="1" causality="input" description="Raw left wheel torque sensor signal">
      <Real start="0" unit="N.m"/>
    </ScalarVariable>
    <!-- 2 -->
    <ScalarVariable name="wheelTorqueRight" valueReference="2" causality="input" description="Raw right wheel torque sensor signal">
      <Real start="0" unit="N.m"/>
    </ScalarVariable>
    <!-- 3 -->
    <ScalarVariable name="engineSpeed" valueReference="3" causality="input" description="Engine speed (crankshaft = converter pump)">
      <Real start="0" unit="rad/s" displayUnit="rpm"/>
    </ScalarVariable>
    <!-- 4 -->
    <ScalarVariable name="turbineSpeed" valueReference="4" causality="input" description="Converter turbine speed = gearbox input speed">
      <Real start="0" unit="rad/s" displayUnit="rpm"/>
    </ScalarVariable>
    <!-- 5 -->
    <ScalarVariable name="gearboxOutputSpeed" valueReference="5" causality="input" description="Gearbox output shaft speed">
      <Real start="0" unit="rad/s" displayUnit="rpm"/>
    </ScalarVariable>
    <!-- 6 -->
    <ScalarVariable name="oilTemperature" valueReference="6" causality="input" description="Transmission oil temperature">
      <Real start="353.15" unit="K" displayUnit="degC"/>
    </ScalarVariable>
    <!-- 7 -->
    <ScalarVariable name="referenceTorque" valueReference="7" causality="input" description="ECM modeled actual crankshaft torque">
      <Real start="0" unit="N.m"/>
    </ScalarVariable>
    <!-- 8 -->
    <ScalarVariable name="gear" valueReference="8" causality="input" variability="discrete" description="Engaged gear: 0 neutral, -1 reverse">
      <Integer start="3"/>
    </ScalarVariable>
    <!-- 9 -->
    <ScalarVariable name="lockupClosed" valueReference="9" causality="input" variability="discrete" description="Lock-up clutch closed">
      <Boolean start="true"/>
    </ScalarVariable>
    <!-- 10 -->
    <ScalarVariable name="crankshaftTorque" valueReference="100" causality="output" description="Processed crankshaft torque (stages switched by compensateEngineInertia and compensateResidualLoss)">
      <Real unit="N.m"/>
    </ScalarVariable>
    <!-- 11 -->
    <ScalarVariable name="torque.wheelSum" valueReference="101" causality="output" description="Filtered conditioned wheel torque sum (stages 0-1)">
      <Real unit="N.m"/>
    </ScalarVariable>
    <!-- 12 -->
    <ScalarVariable name="torque.gearboxOutput" valueReference="102" causality="output" description="Gearbox output torque after final drive and output inertia (stage 3)">
      <Real unit="N.m"/>
    </ScalarVariable>
    <!-- 13 -->
    <ScalarVariable name="torque.gearboxInput" valueReference="103" causality="output" description="Gearbox input torque after loss and gearbox inertia (stages 4-5)">
      <Real unit="N.m"/>
    </ScalarVariable>
    <!-- 14 -->
    <ScalarVariable name="torque.converterEfficiency" valueReference="104" causality="output" description="Torque after the converter factor F(SR) (stage 6)">
      <Real unit="N.m"/>
    </ScalarVariable>
    <!-- 15 -->
    <ScalarVariable name="torque.oilPump" valueReference="105" causality="output" description="Torque after the oil pump loss (stage 7)">
      <Real unit="N.m"/>
    </ScalarVariable>
    <!-- 16 -->
    <ScalarVariable name="torque.converter" valueReference="106" causality="output" description="Torque after the converter inertia (stage 8)">
      <Real unit="N.m"/>
    </ScalarVariable>
    <!-- 17 -->
    <ScalarVariable name="crankshaftTorqueVariant[1]" valueReference="107" causality="output" description="Crankshaft torque without engine inertia and without residual loss">
      <Real unit="N.m"/>
    </ScalarVariable>
    <!-- 18 -->
    <ScalarVariable name="crankshaftTorqueVariant[2]" valueReference="108" causality="output" description="Crankshaft torque without engine inertia, with residual loss">
      <Real unit="N.m"/>
    </ScalarVariable>
    <!-- 19 -->
    <ScalarVariable name="crankshaftTorqueVariant[3]" valueReference="109" causality="output" description="Crankshaft torque with engine inertia, without residual loss">
      <Real unit="N.m"/>
    </ScalarVariable>
    <!-- 20 -->
    <ScalarVariable name="crankshaftTorqueVariant[4]" valueReference="110" causality="output" description="Crankshaft torque with engine inertia and residual loss">
      <Real unit="N.m"/>
    </ScalarVariable>
    <!-- 21 -->
    <ScalarVariable name="referenceTorqueFiltered" valueReference="111" causality="output" description="Reference torque through the same filter and referenceDelay">
      <Real unit="N.m"/>
    </ScalarVariable>
    <!-- 22 -->
    <ScalarVariable name="deviation" valueReference="112" causality="output" description="crankshaftTorque - referenceTorqueFiltered">
      <Real unit="N.m"/>
    </ScalarVariable>
    <!-- 23 -->
    <ScalarVariable name="relativeDeviation" valueReference="113" causality="output" description="deviation / max(|referenceTorqueFiltered|, 1 N.m)">
      <Real unit="1"/>
    </ScalarVariable>
    <!-- 24 -->
    <ScalarVariable name="withinTolerance" valueReference="114" causality="output" variability="discrete" description="|deviation| &lt;= max(tolerance*|referenceTorqueFiltered|, toleranceAbsolute)">
      <Boolean/>
    </ScalarVariable>
    <!-- 25 -->
    <ScalarVariable name="evaluationValid" valueReference="115" causality="output" variability="discrete" description="Evaluation gate: gear, lock-up closed, oil warm, no recent shift">
      <Boolean/>
    </ScalarVariable>
    <!-- 26 -->
    <ScalarVariable name="tableClamped" valueReference="116" causality="output" variability="discrete" description="A table lookup of this step was clamped at its axes">
      <Boolean/>
    </ScalarVariable>
    <!-- 27 -->
    <ScalarVariable name="inputValid" valueReference="117" causality="output" variability="discrete" description="Every real input of this step was finite (else the last valid value is held)">
      <Boolean/>
    </ScalarVariable>
    <!-- 28 -->
    <ScalarVariable name="gearboxLossIterations" valueReference="118" causality="output" variability="discrete" description="Fixed-point iterations of the gearbox loss inversion this step">
      <Integer/>
    </ScalarVariable>
    <!-- 29 -->
    <ScalarVariable name="wheelSign.left" valueReference="200" causality="parameter" variability="fixed" description="Sign of the left wheel torque in the sum">
      <Real start="1"/>
    </ScalarVariable>
    <!-- 30 -->
    <ScalarVariable name="wheelSign.right" valueReference="201" causality="parameter" variability="fixed" description="Sign of the right wheel torque in the sum (-1: inverted sensor)">
      <Real start="-1"/>
    </ScalarVariable>
    <!-- 31 -->
    <ScalarVariable name="wheelGain.left" valueReference="202" causality="parameter" variability="fixed" description="Gain of the left wheel torque sensor">
      <Real start="1"/>
    </ScalarVariable>
    <!-- 32 -->
    <ScalarVariable name="wheelGain.right" valueReference="203" causality="parameter" variability="fixed" description="Gain of the right wheel torque sensor">
      <Real start="1"/>
    </ScalarVariable>
    <!-- 33 -->
    <ScalarVariable name="wheelOffset.left" valueReference="204" causality="parameter" variability="fixed" description="Offset of the left wheel torque sensor (subtracted before the gain)">
      <Real start="0" unit="N.m"/>
    </ScalarVariable>
    <!-- 34 -->
    <ScalarVariable name="wheelOffset.right" valueReference="205" causality="parameter" variability="fixed" description="Offset of the right wheel torque sensor (subtracted before the gain)">
      <Real start="0" unit="N.m"/>
    </ScalarVariable>
    <!-- 35 -->
    <ScalarVariable name="finalDriveRatio" valueReference="206" causality="parameter" variability="fixed" description="Final drive ratio (&gt; 0)">
      <Real start="3.075"/>
    </ScalarVariable>
    <!-- 36 -->
    <ScalarVariable name="finalDriveEfficiency" valueReference="207" causality="parameter" variability="fixed" description="Final drive efficiency (0 &lt; eta &lt;= 1)">
      <Real start="0.97"/>
    </ScalarVariable>
    <!-- 37 -->
    <ScalarVariable name="gearRatio[1]" valueReference="208" causality="parameter" variability="fixed" description="Ratio of gear 1 (&gt; 0)">
      <Real start="5.25"/>
    </ScalarVariable>
    <!-- 38 -->
    <ScalarVariable name="gearRatio[2]" valueReference="209" causality="parameter" variability="fixed" description="Ratio of gear 2 (&gt; 0)">
      <Real start="3.029"/>
    </ScalarVariable>
    <!-- 39 -->
    <ScalarVariable name="gearRatio[3]" valueReference="210" causality="parameter" variability="fixed" description="Ratio of gear 3 (&gt; 0)">
      <Real start="1.95"/>
    </ScalarVariable>
    <!-- 40 -->
    <ScalarVariable name="gearRatio[4]" valueReference="211" causality="parameter" variability="fixed" description="Ratio of gear 4 (&gt; 0)">
      <Real start="1.457"/>
    </ScalarVariable>
    <!-- 41 -->
    <ScalarVariable name="gearRatio[5]" valueReference="212" causality="parameter" variability="fixed" description="Ratio of gear 5 (&gt; 0)">
      <Real start="1.221"/>
    </ScalarVariable>
    <!-- 42 -->
    <ScalarVariable name="gearRatio[6]" valueReference="213" causality="parameter" variability="fixed" description="Ratio of gear 6 (&gt; 0)">
      <Real start="1"/>
    </ScalarVariable>
    <!-- 43 -->
    <ScalarVariable name="gearRatio[7]" valueReference="214" causality="parameter" variability="fixed" description="Ratio of gear 7 (&gt; 0)">
      <Real start="0.809"/>
    </ScalarVariable>
    <!-- 44 -->
    <ScalarVariable name="gearRatio[8]" valueReference="215" causality="parameter" variability="fixed" description="Ratio of gear 8 (&gt; 0)">
      <Real start="0.673"/>
    </ScalarVariable>
    <!-- 45 -->
    <ScalarVariable name="inertia.output" valueReference="216" causality="parameter" variability="fixed" description="Inertia between gearbox output and sensors, referred to the gearbox output">
      <Real start="0.05" unit="kg.m2"/>
    </ScalarVariable>
    <!-- 46 -->
    <ScalarVariable name="inertia.gearbox" valueReference="217" causality="parameter" variability="fixed" description="Gearbox inertia referred to its input shaft">
      <Real start="0.035" unit="kg.m2"/>
    </ScalarVariable>
    <!-- 47 -->
    <ScalarVariable name="inertia.converter" valueReference="218" causality="parameter" variability="fixed" description="Torque converter inertia">
      <Real start="0.12" unit="kg.m2"/>
    </ScalarVariable>
    <!-- 48 -->
    <ScalarVariable name="inertia.engine" valueReference="219" causality="parameter" variability="fixed" description="Engine and flexplate inertia">
      <Real start="0.18" unit="kg.m2"/>
    </ScalarVariable>
    <!-- 49 -->
    <ScalarVariable name="filter.order" valueReference="220" causality="parameter" variability="fixed" description="Butterworth low-pass order (&gt;= 1)">
      <Integer start="2"/>
    </ScalarVariable>
    <!-- 50 -->
    <ScalarVariable name="filter.cutoffFrequency" valueReference="221" causality="parameter" variability="fixed" description="Butterworth low-pass cutoff (below the Nyquist frequency of the step)">
      <Real start="1" unit="Hz"/>
    </ScalarVariable>
    <!-- 51 -->
    <ScalarVariable name="lossIteration.maxIterations" valueReference="222" causality="parameter" variability="fixed" description="Maximum fixed-point iterations of the loss inversions">
      <Integer start="5"/>
    </ScalarVariable>
    <!-- 52 -->
    <ScalarVariable name="lossIteration.tolerance" valueReference="223" causality="parameter" variability="fixed" description="Convergence tolerance of the loss inversions">
      <Real start="0.1" unit="N.m"/>
    </ScalarVariable>
    <!-- 53 -->
    <ScalarVariable name="tolerance" valueReference="224" causality="parameter" variability="fixed" description="Relative tolerance band of the comparison">
      <Real start="0.05" unit="1"/>
    </ScalarVariable>
    <!-- 54 -->
    <ScalarVariable name="toleranceAbsolute" valueReference="234" causality="parameter" variability="fixed" description="Smallest half-width of the tolerance band (band = max(tolerance*|reference|, toleranceAbsolute))">
      <Real start="5" unit="N.m"/>
    </ScalarVariable>
    <!-- 55 -->
    <ScalarVariable name="referenceDelay" valueReference="225" causality="parameter" variability="fixed" description="Delay applied to the filtered reference torque">
      <Real start="0" unit="s"/>
    </ScalarVariable>
    <!-- 56 -->
    <ScalarVariable name="gate.gear" valueReference="226" causality="parameter" variability="fixed" description="Gear evaluated by the gate">
      <Integer start="3"/>
    </ScalarVariable>
    <!-- 57 -->
    <ScalarVariable name="gate.minOilTemperature" valueReference="227" causality="parameter" variability="fixed" description="Minimum oil temperature of the gate">
      <Real start="343.15" unit="K" displayUnit="degC"/>
    </ScalarVariable>
    <!-- 58 -->
    <ScalarVariable name="compensateEngineInertia" valueReference="228" causality="parameter" variability="fixed" description="Stage 10 (engine inertia) on for crankshaftTorque">
      <Boolean start="true"/>
    </ScalarVariable>
    <!-- 59 -->
    <ScalarVariable name="compensateResidualLoss" valueReference="229" causality="parameter" variability="fixed" description="Stage 9 (residual loss) on for crankshaftTorque">
      <Boolean start="true"/>
    </ScalarVariable>
    <!-- 60 -->
    <ScalarVariable name="table.gearboxLoss" valueReference="230" causality="parameter" variability="fixed" description="Gearbox loss table file under resources/ (gear,oil_temperature_degC,speed_rpm,torque_Nm,loss_Nm)">
      <String start="gearbox_loss.csv"/>
    </ScalarVariable>
    <!-- 61 -->
    <ScalarVariable name="table.oilPumpLoss" valueReference="231" causality="parameter" variability="fixed" description="Oil pump loss table file under resources/ (gear,oil_temperature_degC,speed_rpm,torque_Nm,loss_Nm)">
      <String start="oil_pump_loss.csv"/>
    </ScalarVariable>
    <!-- 62 -->
    <ScalarVariable name="table.converter" valueReference="232" causality="parameter" variability="fixed" description="Converter factor table file under resources/ (speed_ratio,factor)">
      <String start="converter.csv"/>
    </ScalarVariable>
    <!-- 63 -->
    <ScalarVariable name="table.residualLoss" valueReference="233" causality="parameter" variability="fixed" description="Residual loss table file under resources/ (speed_rpm,residual_Nm)">
      <String start="residual_loss.csv"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="10" dependencies="1 2 3 4 5 6 7 8 9"/>
      <Unknown index="11" dependencies="1 2 3 4 5 6 7 8 9"/>
      <Unknown index="12" dependencies="1 2 3 4 5 6 7 8 9"/>
      <Unknown index="13" dependencies="1 2 3 4 5 6 7 8 9"/>
      <Unknown index="14" dependencies="1 2 3 4 5 6 7 8 9"/>
      <Unknown index="15" dependencies="1 2 3 4 5 6 7 8 9"/>
      <Unknown index="16" dependencies="1 2 3 4 5 6 7 8 9"/>
      <Unknown index="17" dependencies="1 2 3 4 5 6 7 8 9"/>
      <Unknown index="18" dependencies="1 2 3 4 5 6 7 8 9"/>
      <Unknown index="19" dependencies="1 2 3 4 5 6 7 8 9"/>
      <Unknown index="20" dependencies="1 2 3 4 5 6 7 8 9"/>
      <Unknown index="21" dependencies="1 2 3 4 5 6 7 8 9"/>
      <Unknown index="22" dependencies="1 2 3 4 5 6 7 8 9"/>
      <Unknown index="23" dependencies="1 2 3 4 5 6 7 8 9"/>
      <Unknown index="24" dependencies="1 2 3 4 5 6 7 8 9"/>
      <Unknown index="25" dependencies="1 2 3 4 5 6 7 8 9"/>
      <Unknown index="26" dependencies="1 2 3 4 5 6 7 8 9"/>
      <Unknown index="27" dependencies="1 2 3 4 5 6 7 8 9"/>
      <Unknown index="28" dependencies="1 2 3 4 5 6 7 8 9"/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="10"/>
      <Unknown index="11"/>
      <Unknown index="12"/>
      <Unknown index="13"/>
      <Unknown index="14"/>
      <Unknown index="15"/>
      <Unknown index="16"/>
      <Unknown index="17"/>
      <Unknown index="18"/>
      <Unknown index="19"/>
      <Unknown index="20"/>
      <Unknown index="21"/>
      <Unknown index="22"/>
      <Unknown index="23"/>
      <Unknown index="24"/>
      <Unknown index="25"/>
      <Unknown index="26"/>
      <Unknown index="27"/>
      <Unknown index="28"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
