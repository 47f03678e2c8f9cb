<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription
  fmiVersion="2.0"
  modelName="EngineEcm"
  guid="{b3e1c7d4-2a9f-4e58-8c06-7f1d2e9a4b63}"
  description="Engine and ECM of the demo car: true crankshaft torque (first-order lag, full load, fuel-cut drag) and the ECM's modeled torque (gain error, offset, VVT step, CAN delay)"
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
    <ScalarVariable name="trueCrankshaftTorque" valueReference="2" causality="output" description="Torque produced at the crankshaft, engine inertia excluded (the truth)">
      <Real unit="N.m"/>
    </ScalarVariable>
    <!-- 4 -->
    <ScalarVariable name="referenceTorque" valueReference="3" causality="output" description="ECM modeled actual crankshaft torque, after the CAN delay">
      <Real unit="N.m"/>
    </ScalarVariable>
    <!-- 5 -->
    <ScalarVariable name="ecm.gainError" valueReference="4" causality="parameter" variability="fixed" description="Relative gain error of the ECM's modeled torque (fired)">
      <Real start="0.02" unit="1"/>
    </ScalarVariable>
    <!-- 6 -->
    <ScalarVariable name="ecm.offset" valueReference="5" causality="parameter" variability="fixed" description="Offset of the ECM's modeled torque (fired)">
      <Real start="0" unit="N.m"/>
    </ScalarVariable>
    <!-- 7 -->
    <ScalarVariable name="ecm.vvtStep" valueReference="6" causality="parameter" variability="fixed" description="Model error +vvtStep below ecm.vvtSpeed and -vvtStep at or above it (fired)">
      <Real start="3" unit="N.m"/>
    </ScalarVariable>
    <!-- 8 -->
    <ScalarVariable name="ecm.vvtSpeed" valueReference="7" causality="parameter" variability="fixed" description="Engine speed of the variable valve timing switch">
      <Real start="314.1592653589793" unit="rad/s" displayUnit="rpm"/>
    </ScalarVariable>
    <!-- 9 -->
    <ScalarVariable name="ecm.canDelay" valueReference="8" causality="parameter" variability="fixed" description="CAN transport delay of referenceTorque">
      <Real start="0.03" unit="s"/>
    </ScalarVariable>
    <!-- 10 -->
    <ScalarVariable name="engine.timeConstant" valueReference="9" causality="parameter" variability="fixed" description="Time constant of the engine torque's first-order lag">
      <Real start="0.1" unit="s"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="3" dependencies=""/>
      <Unknown index="4" dependencies=""/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="3"/>
      <Unknown index="4"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
