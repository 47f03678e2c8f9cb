<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription
  fmiVersion="2.0"
  modelName="EngineEcm"
  guid="{b3e1c7d4-2a9f-4e58-8c06-7f1d2e9a4b63}"
  description="Engine and ECM of the demo car: true crankshaft torque (first-order lag, full load, fuel-cut drag, spark intervention) and the ECM's modeled torque (gain error, offset, VVT step, friction-model error, model lag, intervention error, CAN cycle, resolution and delay)"
  author="crankcheck"
  version="0.1.0"
  generationTool="crankcheck"
  variableNamingConvention="structured"
  numberOfEventIndicators="0">
  <CoSimulation
    modelIdentifier="EngineEcm"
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
    <Unit name="N.m">
      <BaseUnit kg="1" m="2" s="-2"/>
    </Unit>
    <Unit name="N.m.s/rad">
      <BaseUnit kg="1" m="2" s="-1" rad="-1"/>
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
  <DefaultExperiment startTime="0" stopTime="20" stepSize="0.01"/>
  <ModelVariables>
    <!-- 1 -->
    <ScalarVariable name="torqueRequest" valueReference="0" causality="input" description="Requested crankshaft torque; &lt;= 0 means fuel cut">
      <Real start="20" unit="N.m"/>
    </ScalarVariable>
    <!-- 2 -->
    <ScalarVariable name="engineSpeed" valueReference="1" causality="input" description="Engine speed">
      <Real start="125.66370614359172" unit="rad/s" displayUnit="rpm"/>
    </ScalarVariable>
    <!-- 3 -->
    <ScalarVariable name="torqueIntervention" valueReference="10" causality="input" description="Torque reduction the gearbox control requests during a shift's inertia phase; &gt;= 0">
      <Real start="0" unit="N.m"/>
    </ScalarVariable>
    <!-- 4 -->
    <ScalarVariable name="trueCrankshaftTorque" valueReference="2" causality="output" description="Torque produced at the crankshaft, engine inertia excluded (the truth)">
      <Real unit="N.m"/>
    </ScalarVariable>
    <!-- 5 -->
    <ScalarVariable name="referenceTorque" valueReference="3" causality="output" description="ECM modeled actual crankshaft torque, as the CAN bus carries it (cycle, resolution, delay)">
      <Real unit="N.m"/>
    </ScalarVariable>
    <!-- 6 -->
    <ScalarVariable name="ecm.gainError" valueReference="4" causality="parameter" variability="fixed" description="Relative gain error of the ECM's modeled torque (fired)">
      <Real start="0.02" unit="1"/>
    </ScalarVariable>
    <!-- 7 -->
    <ScalarVariable name="ecm.offset" valueReference="5" causality="parameter" variability="fixed" description="Offset of the ECM's modeled torque (fired)">
      <Real start="0" unit="N.m"/>
    </ScalarVariable>
    <!-- 8 -->
    <ScalarVariable name="ecm.vvtStep" valueReference="6" causality="parameter" variability="fixed" description="Model error +vvtStep below ecm.vvtSpeed and -vvtStep at or above it (fired)">
      <Real start="3" unit="N.m"/>
    </ScalarVariable>
    <!-- 9 -->
    <ScalarVariable name="ecm.vvtSpeed" valueReference="7" causality="parameter" variability="fixed" description="Engine speed of the variable valve timing switch">
      <Real start="314.1592653589793" unit="rad/s" displayUnit="rpm"/>
    </ScalarVariable>
    <!-- 10 -->
    <ScalarVariable name="ecm.canDelay" valueReference="8" causality="parameter" variability="fixed" description="CAN transport delay of referenceTorque">
      <Real start="0.03" unit="s"/>
    </ScalarVariable>
    <!-- 11 -->
    <ScalarVariable name="engine.timeConstant" valueReference="9" causality="parameter" variability="fixed" description="Time constant of the engine torque's first-order lag (air path)">
      <Real start="0.1" unit="s"/>
    </ScalarVariable>
    <!-- 12 -->
    <ScalarVariable name="ecm.frictionError" valueReference="11" causality="parameter" variability="fixed" description="Error of the ECM's friction model (fired and in fuel cut; positive: friction underestimated)">
      <Real start="0" unit="N.m"/>
    </ScalarVariable>
    <!-- 13 -->
    <ScalarVariable name="ecm.frictionErrorSlope" valueReference="12" causality="parameter" variability="fixed" description="Speed slope of the friction model's error (1 N.m per 1000 rpm = 0.0095493 N.m.s/rad)">
      <Real start="0" unit="N.m.s/rad"/>
    </ScalarVariable>
    <!-- 14 -->
    <ScalarVariable name="ecm.modelTimeConstant" valueReference="13" causality="parameter" variability="fixed" description="Time constant of the ECM's own model of the torque build-up; 0 = engine.timeConstant">
      <Real start="0.06" unit="s"/>
    </ScalarVariable>
    <!-- 15 -->
    <ScalarVariable name="ecm.interventionError" valueReference="14" causality="parameter" variability="fixed" description="Relative error of the ECM's model of the spark intervention's torque reduction">
      <Real start="0.15" unit="1"/>
    </ScalarVariable>
    <!-- 16 -->
    <ScalarVariable name="engine.interventionTimeConstant" valueReference="15" causality="parameter" variability="fixed" description="Time constant of the spark retard's torque reduction; 0 = at once">
      <Real start="0.02" unit="s"/>
    </ScalarVariable>
    <!-- 17 -->
    <ScalarVariable name="ecm.canCycle" valueReference="16" causality="parameter" variability="fixed" description="CAN frame cycle of referenceTorque">
      <Real start="0.01" unit="s"/>
    </ScalarVariable>
    <!-- 18 -->
    <ScalarVariable name="ecm.canResolution" valueReference="17" causality="parameter" variability="fixed" description="CAN resolution of referenceTorque; 0 = not quantized">
      <Real start="0.5" unit="N.m"/>
    </ScalarVariable>
    <!-- 19 -->
    <ScalarVariable name="ecm.canJitter" valueReference="18" causality="parameter" variability="fixed" description="Half-width of the uniform CAN frame jitter of referenceTorque (below half the cycle)">
      <Real start="0" unit="s"/>
    </ScalarVariable>
    <!-- 20 -->
    <ScalarVariable name="seed" valueReference="19" causality="parameter" variability="fixed" description="Seed of the CAN jitter (its 32-bit pattern gives the channel-0 seed)">
      <Integer start="1"/>
    </ScalarVariable>
    <!-- 21 -->
    <ScalarVariable name="unitSeed" valueReference="20" causality="parameter" variability="fixed" description="Unit-to-unit variation: 0 the nominal car, any other value draws one unit's ECM gain, offset and friction-model error (give the Driveline the same value)">
      <Integer start="0"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="4" dependencies=""/>
      <Unknown index="5" dependencies=""/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="4"/>
      <Unknown index="5"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
