<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription
  fmiVersion="2.0"
  modelName="Driveline"
  guid="{5d0f3a52-8e61-4b7c-a9d2-2f4c6b8e1a07}"
  description="Driveline, vehicle and wheel torque sensors of the demo car: torque converter with lock-up clutch, clutch-to-clutch shifts 1-8, physical losses; with the true internal torques and energies"
  author="crankcheck"
  version="0.1.0"
  generationTool="crankcheck"
  variableNamingConvention="structured"
  numberOfEventIndicators="0">
  <CoSimulation
    modelIdentifier="Driveline"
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
    <Unit name="J">
      <BaseUnit kg="1" m="2" s="-2"/>
    </Unit>
    <Unit name="J/K">
      <BaseUnit kg="1" m="2" s="-2" K="-1"/>
    </Unit>
    <Unit name="K">
      <BaseUnit K="1"/>
      <DisplayUnit name="degC" offset="-273.15"/>
    </Unit>
    <Unit name="N.m">
      <BaseUnit kg="1" m="2" s="-2"/>
    </Unit>
    <Unit name="N.m.s/rad">
      <BaseUnit kg="1" m="2" s="-1" rad="-1"/>
    </Unit>
    <Unit name="N.m/K">
      <BaseUnit kg="1" m="2" s="-2" K="-1"/>
    </Unit>
    <Unit name="N.m/rad">
      <BaseUnit kg="1" m="2" s="-2" rad="-1"/>
    </Unit>
    <Unit name="W/K">
      <BaseUnit kg="1" m="2" s="-3" K="-1"/>
    </Unit>
    <Unit name="kg">
      <BaseUnit kg="1"/>
    </Unit>
    <Unit name="kg.m2">
      <BaseUnit kg="1" m="2"/>
    </Unit>
    <Unit name="kg/m3">
      <BaseUnit kg="1" m="-3"/>
    </Unit>
    <Unit name="m">
      <BaseUnit m="1"/>
    </Unit>
    <Unit name="m/s">
      <BaseUnit m="1" s="-1"/>
      <DisplayUnit name="km/h" factor="3.6"/>
    </Unit>
    <Unit name="m2">
      <BaseUnit m="2"/>
    </Unit>
    <Unit name="rad/s">
      <BaseUnit s="-1" rad="1"/>
      <DisplayUnit name="rpm" factor="9.549296585513721"/>
    </Unit>
    <Unit name="rad/s2">
      <BaseUnit s="-2" rad="1"/>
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
  <DefaultExperiment startTime="0" stopTime="20" stepSize="0.01"/>
  <ModelVariables>
    <!-- 1 -->
    <ScalarVariable name="trueCrankshaftTorque" valueReference="0" causality="input" description="True crankshaft torque produced by the engine, engine inertia excluded">
      <Real start="20" unit="N.m"/>
    </ScalarVariable>
    <!-- 2 -->
    <ScalarVariable name="gearRequest" valueReference="1" causality="input" variability="discrete" description="Requested gear 1-8: a change starts a clutch-to-clutch shift (others are ignored, with a warning)">
      <Integer start="3"/>
    </ScalarVariable>
    <!-- 3 -->
    <ScalarVariable name="lockupCommand" valueReference="2" causality="input" variability="discrete" description="Lock-up clutch command: true ramps its capacity up (it locks at zero slip), false ramps it down">
      <Boolean start="true"/>
    </ScalarVariable>
    <!-- 4 -->
    <ScalarVariable name="wheelTorqueLeft" valueReference="3" causality="output" description="Left wheel torque sensor signal (raw)">
      <Real unit="N.m"/>
    </ScalarVariable>
    <!-- 5 -->
    <ScalarVariable name="wheelTorqueRight" valueReference="4" causality="output" description="Right wheel torque sensor signal (raw, mounted inverted)">
      <Real unit="N.m"/>
    </ScalarVariable>
    <!-- 6 -->
    <ScalarVariable name="engineSpeed" valueReference="5" causality="output" description="Crankshaft = converter pump speed">
      <Real unit="rad/s" displayUnit="rpm"/>
    </ScalarVariable>
    <!-- 7 -->
    <ScalarVariable name="turbineSpeed" valueReference="6" causality="output" description="Converter turbine = gearbox input speed">
      <Real unit="rad/s" displayUnit="rpm"/>
    </ScalarVariable>
    <!-- 8 -->
    <ScalarVariable name="gearboxOutputSpeed" valueReference="7" causality="output" description="Gearbox output speed">
      <Real unit="rad/s" displayUnit="rpm"/>
    </ScalarVariable>
    <!-- 9 -->
    <ScalarVariable name="gear" valueReference="8" causality="output" variability="discrete" description="Engaged gear">
      <Integer/>
    </ScalarVariable>
    <!-- 10 -->
    <ScalarVariable name="oilTemperature" valueReference="9" causality="output" description="Transmission oil temperature">
      <Real unit="K" displayUnit="degC"/>
    </ScalarVariable>
    <!-- 11 -->
    <ScalarVariable name="lockupClosed" valueReference="10" causality="output" variability="discrete" description="Lock-up clutch closed">
      <Boolean/>
    </ScalarVariable>
    <!-- 12 -->
    <ScalarVariable name="vehicleSpeed" valueReference="11" causality="output" description="Vehicle speed">
      <Real unit="m/s"/>
    </ScalarVariable>
    <!-- 13 -->
    <ScalarVariable name="trueEngineAcceleration" valueReference="12" causality="output" description="True engine angular acceleration">
      <Real unit="rad/s2"/>
    </ScalarVariable>
    <!-- 14 -->
    <ScalarVariable name="trueOilPumpInputTorque" valueReference="13" causality="output" description="True oil pump input-side torque (crankshaft torque minus accessory load and the engine + converter pump inertia)">
      <Real unit="N.m"/>
    </ScalarVariable>
    <!-- 15 -->
    <ScalarVariable name="trueOilPumpLoss" valueReference="14" causality="output" description="True oil pump loss">
      <Real unit="N.m"/>
    </ScalarVariable>
    <!-- 16 -->
    <ScalarVariable name="trueGearboxInputTorque" valueReference="15" causality="output" description="True gearbox input torque: converter turbine torque plus lock-up clutch torque">
      <Real unit="N.m"/>
    </ScalarVariable>
    <!-- 17 -->
    <ScalarVariable name="trueGearboxLoss" valueReference="16" causality="output" description="True gearbox loss, input-referred: drag (bearings, churning, open clutches) plus mesh losses">
      <Real unit="N.m"/>
    </ScalarVariable>
    <!-- 18 -->
    <ScalarVariable name="trueGearboxOutputTorque" valueReference="17" causality="output" description="True gearbox output torque">
      <Real unit="N.m"/>
    </ScalarVariable>
    <!-- 19 -->
    <ScalarVariable name="trueWheelTorque" valueReference="18" causality="output" description="True sum of both half-shaft torques">
      <Real unit="N.m"/>
    </ScalarVariable>
    <!-- 20 -->
    <ScalarVariable name="trueTableClamped" valueReference="19" causality="output" variability="discrete" description="Always false: the losses are physical models, not tables (kept for existing connections)">
      <Boolean/>
    </ScalarVariable>
    <!-- 21 -->
    <ScalarVariable name="truth.gearboxLossScale" valueReference="20" causality="parameter" variability="fixed" description="True gearbox losses (drag and mesh) = this x their physical model">
      <Real start="1" unit="1"/>
    </ScalarVariable>
    <!-- 22 -->
    <ScalarVariable name="truth.oilPumpLossScale" valueReference="21" causality="parameter" variability="fixed" description="True oil pump loss = this x its physical model">
      <Real start="1" unit="1"/>
    </ScalarVariable>
    <!-- 23 -->
    <ScalarVariable name="truth.inertiaScale" valueReference="22" causality="parameter" variability="fixed" description="Multiplies the engine, converter, gearbox and output inertias">
      <Real start="1" unit="1"/>
    </ScalarVariable>
    <!-- 24 -->
    <ScalarVariable name="accessoryTorque" valueReference="23" causality="parameter" variability="fixed" description="Unmodeled accessory load at the crankshaft (positive brakes the engine)">
      <Real start="0" unit="N.m"/>
    </ScalarVariable>
    <!-- 25 -->
    <ScalarVariable name="sensor.noiseStdDev" valueReference="24" causality="parameter" variability="fixed" description="Standard deviation of the Gaussian noise of each wheel torque sensor, one draw per sample">
      <Real start="0.5" unit="N.m"/>
    </ScalarVariable>
    <!-- 26 -->
    <ScalarVariable name="sensor.gainLeft" valueReference="25" causality="parameter" variability="fixed" description="Left sensor sensitivity: signal = gain x torque + offset + noise">
      <Real start="1" unit="1"/>
    </ScalarVariable>
    <!-- 27 -->
    <ScalarVariable name="sensor.gainRight" valueReference="26" causality="parameter" variability="fixed" description="Right sensor sensitivity (mounted inverted: signal = -gain x torque + offset + noise)">
      <Real start="1" unit="1"/>
    </ScalarVariable>
    <!-- 28 -->
    <ScalarVariable name="sensor.offsetLeft" valueReference="27" causality="parameter" variability="fixed" description="Left sensor offset">
      <Real start="0" unit="N.m"/>
    </ScalarVariable>
    <!-- 29 -->
    <ScalarVariable name="sensor.offsetRight" valueReference="28" causality="parameter" variability="fixed" description="Right sensor offset">
      <Real start="0" unit="N.m"/>
    </ScalarVariable>
    <!-- 30 -->
    <ScalarVariable name="seed" valueReference="29" causality="parameter" variability="fixed" description="Seed of the sensor noise (its 32-bit pattern seeds SplitMix64)">
      <Integer start="1"/>
    </ScalarVariable>
    <!-- 31 -->
    <ScalarVariable name="initialVehicleSpeed" valueReference="30" causality="parameter" variability="fixed" description="Vehicle speed at the start (6.7 m/s = 1200 rpm in 3rd)">
      <Real start="6.7" unit="m/s"/>
    </ScalarVariable>
    <!-- 32 -->
    <ScalarVariable name="road.grade" valueReference="31" causality="parameter" variability="fixed" description="Road grade, rise over run (0.05 = 5 % uphill)">
      <Real start="0" unit="1"/>
    </ScalarVariable>
    <!-- 33 -->
    <ScalarVariable name="vehicleMass" valueReference="32" causality="parameter" variability="fixed" description="Vehicle mass as tested">
      <Real start="1700" unit="kg"/>
    </ScalarVariable>
    <!-- 34 -->
    <ScalarVariable name="initialOilTemperature" valueReference="33" causality="parameter" variability="fixed" description="Transmission oil temperature at the start">
      <Real start="363.15" unit="K" displayUnit="degC"/>
    </ScalarVariable>
    <!-- 35 -->
    <ScalarVariable name="halfShaft.stiffness" valueReference="34" causality="parameter" variability="fixed" description="Torsional stiffness of both half-shafts together">
      <Real start="9000" unit="N.m/rad"/>
    </ScalarVariable>
    <!-- 36 -->
    <ScalarVariable name="halfShaft.damping" valueReference="35" causality="parameter" variability="fixed" description="Torsional damping of both half-shafts together">
      <Real start="60" unit="N.m.s/rad"/>
    </ScalarVariable>
    <!-- 37 -->
    <ScalarVariable name="solver.maxStepSize" valueReference="36" causality="parameter" variability="fixed" description="Largest internal RK4 step (smaller where the half-shaft mode of the gear needs it, at most 0.5/omega); each communication step is cut into equal sub-steps">
      <Real start="0.001" unit="s"/>
    </ScalarVariable>
    <!-- 38 -->
    <ScalarVariable name="table.gearboxLoss" valueReference="37" causality="parameter" variability="fixed" description="Not used: the losses are physical models (kept so existing parameter sets load)">
      <String start="gearbox_loss.csv"/>
    </ScalarVariable>
    <!-- 39 -->
    <ScalarVariable name="table.oilPumpLoss" valueReference="38" causality="parameter" variability="fixed" description="Not used: the oil pump loss is a physical model (kept so existing parameter sets load)">
      <String start="oil_pump_loss.csv"/>
    </ScalarVariable>
    <!-- 40 -->
    <ScalarVariable name="finalDriveRatio" valueReference="39" causality="parameter" variability="fixed" description="Final drive ratio">
      <Real start="3.075" unit="1"/>
    </ScalarVariable>
    <!-- 41 -->
    <ScalarVariable name="finalDriveEfficiency" valueReference="40" causality="parameter" variability="fixed" description="Final drive efficiency (LossyGear rule)">
      <Real start="0.97" unit="1"/>
    </ScalarVariable>
    <!-- 42 -->
    <ScalarVariable name="gearRatio[1]" valueReference="41" causality="parameter" variability="fixed" description="Ratio of gear 1">
      <Real start="5.25" unit="1"/>
    </ScalarVariable>
    <!-- 43 -->
    <ScalarVariable name="gearRatio[2]" valueReference="42" causality="parameter" variability="fixed" description="Ratio of gear 2">
      <Real start="3.029" unit="1"/>
    </ScalarVariable>
    <!-- 44 -->
    <ScalarVariable name="gearRatio[3]" valueReference="43" causality="parameter" variability="fixed" description="Ratio of gear 3">
      <Real start="1.95" unit="1"/>
    </ScalarVariable>
    <!-- 45 -->
    <ScalarVariable name="gearRatio[4]" valueReference="44" causality="parameter" variability="fixed" description="Ratio of gear 4">
      <Real start="1.457" unit="1"/>
    </ScalarVariable>
    <!-- 46 -->
    <ScalarVariable name="gearRatio[5]" valueReference="45" causality="parameter" variability="fixed" description="Ratio of gear 5">
      <Real start="1.221" unit="1"/>
    </ScalarVariable>
    <!-- 47 -->
    <ScalarVariable name="gearRatio[6]" valueReference="46" causality="parameter" variability="fixed" description="Ratio of gear 6">
      <Real start="1" unit="1"/>
    </ScalarVariable>
    <!-- 48 -->
    <ScalarVariable name="gearRatio[7]" valueReference="47" causality="parameter" variability="fixed" description="Ratio of gear 7">
      <Real start="0.809" unit="1"/>
    </ScalarVariable>
    <!-- 49 -->
    <ScalarVariable name="gearRatio[8]" valueReference="48" causality="parameter" variability="fixed" description="Ratio of gear 8">
      <Real start="0.673" unit="1"/>
    </ScalarVariable>
    <!-- 50 -->
    <ScalarVariable name="inertia.engine" valueReference="49" causality="parameter" variability="fixed" description="Engine and flexplate inertia (nominal, before truth.inertiaScale)">
      <Real start="0.18" unit="kg.m2"/>
    </ScalarVariable>
    <!-- 51 -->
    <ScalarVariable name="inertia.converter" valueReference="50" causality="parameter" variability="fixed" description="Converter inertia (nominal)">
      <Real start="0.12" unit="kg.m2"/>
    </ScalarVariable>
    <!-- 52 -->
    <ScalarVariable name="inertia.gearbox" valueReference="51" causality="parameter" variability="fixed" description="Gearbox inertia referred to its input (nominal)">
      <Real start="0.035" unit="kg.m2"/>
    </ScalarVariable>
    <!-- 53 -->
    <ScalarVariable name="inertia.output" valueReference="52" causality="parameter" variability="fixed" description="Final drive, differential and half-shafts referred to the gearbox output (nominal)">
      <Real start="0.05" unit="kg.m2"/>
    </ScalarVariable>
    <!-- 54 -->
    <ScalarVariable name="inertia.wheel" valueReference="53" causality="parameter" variability="fixed" description="Each wheel and tyre">
      <Real start="0.78" unit="kg.m2"/>
    </ScalarVariable>
    <!-- 55 -->
    <ScalarVariable name="tyreRadius" valueReference="54" causality="parameter" variability="fixed" description="Tyre rolling radius">
      <Real start="0.32" unit="m"/>
    </ScalarVariable>
    <!-- 56 -->
    <ScalarVariable name="road.rollingCoefficient" valueReference="55" causality="parameter" variability="fixed" description="Rolling resistance coefficient">
      <Real start="0.012" unit="1"/>
    </ScalarVariable>
    <!-- 57 -->
    <ScalarVariable name="road.dragArea" valueReference="56" causality="parameter" variability="fixed" description="Aerodynamic drag area Cd x A">
      <Real start="0.68" unit="m2"/>
    </ScalarVariable>
    <!-- 58 -->
    <ScalarVariable name="road.airDensity" valueReference="57" causality="parameter" variability="fixed" description="Air density">
      <Real start="1.2" unit="kg/m3"/>
    </ScalarVariable>
    <!-- 59 -->
    <ScalarVariable name="oil.ambientTemperature" valueReference="58" causality="parameter" variability="fixed" description="Temperature the oil cools towards">
      <Real start="298.15" unit="K" displayUnit="degC"/>
    </ScalarVariable>
    <!-- 60 -->
    <ScalarVariable name="oil.heatCapacity" valueReference="59" causality="parameter" variability="fixed" description="Heat capacity of the oil and the transmission">
      <Real start="30000" unit="J/K"/>
    </ScalarVariable>
    <!-- 61 -->
    <ScalarVariable name="oil.heatConductance" valueReference="60" causality="parameter" variability="fixed" description="Heat conductance from the oil to ambient">
      <Real start="25" unit="W/K"/>
    </ScalarVariable>
    <!-- 62 -->
    <ScalarVariable name="brakeTorque" valueReference="61" causality="input" description="Brake torque, total at the wheels (&gt;= 0, opposes the wheels' rotation)">
      <Real start="0" unit="N.m"/>
    </ScalarVariable>
    <!-- 63 -->
    <ScalarVariable name="shiftPhase" valueReference="62" causality="output" variability="discrete" description="Gearbox control phase: 0 steady, 1 fill, 2 torque phase (release), 3 inertia phase (synchronization), 4 completion">
      <Integer/>
    </ScalarVariable>
    <!-- 64 -->
    <ScalarVariable name="torqueIntervention" valueReference="63" causality="output" description="Engine torque reduction the gearbox control requests during a shift (to EngineEcm)">
      <Real unit="N.m"/>
    </ScalarVariable>
    <!-- 65 -->
    <ScalarVariable name="trueConverterPumpTorque" valueReference="64" causality="output" description="True hydraulic torque the converter pump absorbs">
      <Real unit="N.m"/>
    </ScalarVariable>
    <!-- 66 -->
    <ScalarVariable name="trueConverterTurbineTorque" valueReference="65" causality="output" description="True hydraulic torque the converter turbine delivers">
      <Real unit="N.m"/>
    </ScalarVariable>
    <!-- 67 -->
    <ScalarVariable name="trueLockupClutchTorque" valueReference="66" causality="output" description="True torque through the lock-up clutch">
      <Real unit="N.m"/>
    </ScalarVariable>
    <!-- 68 -->
    <ScalarVariable name="trueFinalDriveLoss" valueReference="67" causality="output" description="True final drive loss, referred to its input">
      <Real unit="N.m"/>
    </ScalarVariable>
    <!-- 69 -->
    <ScalarVariable name="trueTurbineAcceleration" valueReference="68" causality="output" description="True turbine (gearbox input) angular acceleration">
      <Real unit="rad/s2"/>
    </ScalarVariable>
    <!-- 70 -->
    <ScalarVariable name="trueEngineWork" valueReference="69" causality="output" description="Work of the crankshaft torque since the start">
      <Real unit="J"/>
    </ScalarVariable>
    <!-- 71 -->
    <ScalarVariable name="trueDissipatedEnergy" valueReference="70" causality="output" description="Energy since the start into every loss, the brake, the accessory load and the road load">
      <Real unit="J"/>
    </ScalarVariable>
    <!-- 72 -->
    <ScalarVariable name="trueStoredEnergy" valueReference="71" causality="output" description="Kinetic and elastic energy stored now (trueEngineWork - trueDissipatedEnergy - its change is 0)">
      <Real unit="J"/>
    </ScalarVariable>
    <!-- 73 -->
    <ScalarVariable name="truth.finalDriveLossScale" valueReference="72" causality="parameter" variability="fixed" description="True final drive loss = this x its physical model">
      <Real start="1" unit="1"/>
    </ScalarVariable>
    <!-- 74 -->
    <ScalarVariable name="clutch.capacity" valueReference="73" causality="parameter" variability="fixed" description="Holding torque capacity of the engaged gear's clutches, at the gearbox input">
      <Real start="1200" unit="N.m"/>
    </ScalarVariable>
    <!-- 75 -->
    <ScalarVariable name="shift.fillTime" valueReference="74" causality="parameter" variability="fixed" description="Shift: filling of the on-coming clutch before it carries torque">
      <Real start="0.08" unit="s"/>
    </ScalarVariable>
    <!-- 76 -->
    <ScalarVariable name="shift.torquePhaseTime" valueReference="75" causality="parameter" variability="fixed" description="Shift: torque phase of an upshift (capacity exchange), release of a downshift">
      <Real start="0.2" unit="s"/>
    </ScalarVariable>
    <!-- 77 -->
    <ScalarVariable name="shift.inertiaPhaseTime" valueReference="76" causality="parameter" variability="fixed" description="Shift: aimed duration of the speed synchronization (inertia phase)">
      <Real start="0.35" unit="s"/>
    </ScalarVariable>
    <!-- 78 -->
    <ScalarVariable name="shift.interventionShare" valueReference="77" causality="parameter" variability="fixed" description="Shift: share of the synchronization torque asked of the engine (torqueIntervention) in an upshift">
      <Real start="0.7" unit="1"/>
    </ScalarVariable>
    <!-- 79 -->
    <ScalarVariable name="shift.completionTime" valueReference="78" causality="parameter" variability="fixed" description="Shift: ramp of the on-coming clutch to its holding capacity">
      <Real start="0.15" unit="s"/>
    </ScalarVariable>
    <!-- 80 -->
    <ScalarVariable name="lockup.capacity" valueReference="79" causality="parameter" variability="fixed" description="Torque capacity of the fully applied lock-up clutch">
      <Real start="700" unit="N.m"/>
    </ScalarVariable>
    <!-- 81 -->
    <ScalarVariable name="lockup.engageTime" valueReference="80" causality="parameter" variability="fixed" description="Lock-up clutch capacity ramp 0 -&gt; full on closing (slip-controlled engagement)">
      <Real start="1" unit="s"/>
    </ScalarVariable>
    <!-- 82 -->
    <ScalarVariable name="lockup.releaseTime" valueReference="81" causality="parameter" variability="fixed" description="Lock-up clutch capacity ramp full -&gt; 0 on opening">
      <Real start="0.2" unit="s"/>
    </ScalarVariable>
    <!-- 83 -->
    <ScalarVariable name="sensor.bandwidth" valueReference="83" causality="parameter" variability="fixed" description="First-order bandwidth of each wheel torque sensor (0 = none)">
      <Real start="200" unit="Hz"/>
    </ScalarVariable>
    <!-- 84 -->
    <ScalarVariable name="sensor.rippleAmplitude" valueReference="84" causality="parameter" variability="fixed" description="Once-per-wheel-revolution ripple of each sensor, half of it twice per revolution too (0 = none)">
      <Real start="1" unit="N.m"/>
    </ScalarVariable>
    <!-- 85 -->
    <ScalarVariable name="sensor.offsetDrift" valueReference="85" causality="parameter" variability="fixed" description="Offset drift of each sensor with its temperature (oil.ambientTemperature) from 20 degC (0 = none)">
      <Real start="0.05" unit="N.m/K"/>
    </ScalarVariable>
    <!-- 86 -->
    <ScalarVariable name="sensor.sampleRate" valueReference="86" causality="parameter" variability="fixed" description="Data acquisition rate of the sensors: sample and hold, one noise draw per sample (0 = every internal step)">
      <Real start="1000" unit="Hz"/>
    </ScalarVariable>
    <!-- 87 -->
    <ScalarVariable name="unitSeed" valueReference="82" causality="parameter" variability="fixed" description="Unit-to-unit variation: 0 the nominal car, any other value draws one unit's losses, inertias, converter capacity and sensor gains and offsets (give EngineEcm the same value)">
      <Integer start="0"/>
    </ScalarVariable>
    <!-- 88 -->
    <ScalarVariable name="canEngineSpeed" valueReference="87" causality="output" description="Engine speed as on the CAN bus: crank toothed wheel (60 teeth), frame cycle, jitter, resolution, delay">
      <Real unit="rad/s" displayUnit="rpm"/>
    </ScalarVariable>
    <!-- 89 -->
    <ScalarVariable name="canTurbineSpeed" valueReference="88" causality="output" description="Turbine speed as on the CAN bus (toothed wheel, 48 teeth)">
      <Real unit="rad/s" displayUnit="rpm"/>
    </ScalarVariable>
    <!-- 90 -->
    <ScalarVariable name="canGearboxOutputSpeed" valueReference="89" causality="output" description="Gearbox output speed as on the CAN bus (toothed wheel, 48 teeth)">
      <Real unit="rad/s" displayUnit="rpm"/>
    </ScalarVariable>
    <!-- 91 -->
    <ScalarVariable name="canOilTemperature" valueReference="92" causality="output" description="Oil temperature as on the CAN bus (0.1 s cycle, 1 K resolution)">
      <Real unit="K" displayUnit="degC"/>
    </ScalarVariable>
    <!-- 92 -->
    <ScalarVariable name="canGear" valueReference="90" causality="output" variability="discrete" description="Engaged gear as on the CAN bus (frame cycle, delay)">
      <Integer/>
    </ScalarVariable>
    <!-- 93 -->
    <ScalarVariable name="canLockupClosed" valueReference="91" causality="output" variability="discrete" description="Lock-up clutch locked, as on the CAN bus">
      <Boolean/>
    </ScalarVariable>
    <!-- 94 -->
    <ScalarVariable name="can.cycle" valueReference="93" causality="parameter" variability="fixed" description="Frame cycle of the can... outputs (the oil temperature: 0.1 s); 0 = every internal step">
      <Real start="0.01" unit="s"/>
    </ScalarVariable>
    <!-- 95 -->
    <ScalarVariable name="can.jitter" valueReference="94" causality="parameter" variability="fixed" description="Half-width of the uniform jitter of each frame of the can... outputs">
      <Real start="0.001" unit="s"/>
    </ScalarVariable>
    <!-- 96 -->
    <ScalarVariable name="can.delay" valueReference="95" causality="parameter" variability="fixed" description="Transport delay of the can... outputs">
      <Real start="0.02" unit="s"/>
    </ScalarVariable>
    <!-- 97 -->
    <ScalarVariable name="can.speedResolution" valueReference="96" causality="parameter" variability="fixed" description="Resolution of the can... speeds (0.25 rpm); 0 = none">
      <Real start="0.02617993877991494" unit="rad/s" displayUnit="rpm"/>
    </ScalarVariable>
    <!-- 98 -->
    <ScalarVariable name="speedSensor.timerResolution" valueReference="97" causality="parameter" variability="fixed" description="Capture timer of the toothed-wheel speed sensors behind the can... speeds; 0 = exact edge times">
      <Real start="0.000001" unit="s"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="4" dependencies=""/>
      <Unknown index="5" dependencies=""/>
      <Unknown index="6" dependencies=""/>
      <Unknown index="7" dependencies=""/>
      <Unknown index="8" dependencies=""/>
      <Unknown index="9" dependencies=""/>
      <Unknown index="10" dependencies=""/>
      <Unknown index="11" dependencies=""/>
      <Unknown index="12" dependencies=""/>
      <Unknown index="13" dependencies="1"/>
      <Unknown index="14" dependencies="1"/>
      <Unknown index="15" dependencies="1"/>
      <Unknown index="16" dependencies="1"/>
      <Unknown index="17" dependencies="1"/>
      <Unknown index="18" dependencies="1"/>
      <Unknown index="19" dependencies=""/>
      <Unknown index="20" dependencies="1"/>
      <Unknown index="63" dependencies=""/>
      <Unknown index="64" dependencies=""/>
      <Unknown index="65" dependencies=""/>
      <Unknown index="66" dependencies=""/>
      <Unknown index="67" dependencies="1"/>
      <Unknown index="68" dependencies=""/>
      <Unknown index="69" dependencies="1"/>
      <Unknown index="70" dependencies=""/>
      <Unknown index="71" dependencies=""/>
      <Unknown index="72" dependencies=""/>
      <Unknown index="88" dependencies=""/>
      <Unknown index="89" dependencies=""/>
      <Unknown index="90" dependencies=""/>
      <Unknown index="91" dependencies=""/>
      <Unknown index="92" dependencies=""/>
      <Unknown index="93" dependencies=""/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="4"/>
      <Unknown index="5"/>
      <Unknown index="6"/>
      <Unknown index="7"/>
      <Unknown index="8"/>
      <Unknown index="9"/>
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
      <Unknown index="63"/>
      <Unknown index="64"/>
      <Unknown index="65"/>
      <Unknown index="66"/>
      <Unknown index="67"/>
      <Unknown index="68"/>
      <Unknown index="69"/>
      <Unknown index="70"/>
      <Unknown index="71"/>
      <Unknown index="72"/>
      <Unknown index="88"/>
      <Unknown index="89"/>
      <Unknown index="90"/>
      <Unknown index="91"/>
      <Unknown index="92"/>
      <Unknown index="93"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
