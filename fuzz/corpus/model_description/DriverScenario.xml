<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription
  fmiVersion="2.0"
  modelName="DriverScenario"
  guid="{e7a4b2c9-6d13-4f80-b5e2-9c3a1f7d0e58}"
  description="The demo car's driver and TCU strategy. Scenario 1, the thesis test (3rd gear, lock-up closed): 0 s cruise 20 N.m; 2.0 s 250 N.m plateau (1200-4000 rpm); 9.5 s full load to 5500 rpm; 12.5 s fuel cut, coast-down to 800 rpm; 63.9 s 60 N.m back to 1200 rpm; 69.9 s 300 N.m plateau; 76.1 s full load; 79.0 s fuel cut; 130.5 s 60 N.m; 136.4 s 350 N.m plateau; 141.8 s full load; 144.6 s fuel cut; end 190.3 s. Scenario 2: fuel-cut coast-down in 3rd from t = 0 (60 s). Closed loop on vehicleSpeed, engineSpeed and gear: 3 the thesis test in gears 2-6 (1300 s), 4 WLTC class 3b with PI speed driver and shift and lock-up schedules (1800 s), 5 launches at 30/60/90 % pedal (90 s), 6 tip-ins and tip-outs in 3rd and 5th (80 s), 7 coast-downs from 100 km/h (300 s)"
  author="crankcheck"
  version="0.1.0"
  generationTool="crankcheck"
  variableNamingConvention="structured"
  numberOfEventIndicators="0">
  <CoSimulation
    modelIdentifier="DriverScenario"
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
    <Unit name="m/s">
      <BaseUnit m="1" s="-1"/>
      <DisplayUnit name="km/h" factor="3.6"/>
    </Unit>
    <Unit name="rad/s">
      <BaseUnit s="-1" rad="1"/>
      <DisplayUnit name="rpm" factor="9.549296585513721"/>
    </Unit>
  </UnitDefinitions>
  <LogCategories>
    <Category name="logEvents" description="Informational messages (only while debug logging is on)"/>
    <Category name="logStatusWarning" description="Warnings (always logged)"/>
    <Category name="logStatusError" description="Errors, with the function, the expected and the actual value (always logged)"/>
    <Category name="logStatusFatal" description="Fatal errors (always logged)"/>
    <Category name="logAll" description="All of the above"/>
  </LogCategories>
  <DefaultExperiment startTime="0" stopTime="190.3" stepSize="0.1"/>
  <ModelVariables>
    <!-- 1 -->
    <ScalarVariable name="scenario" valueReference="0" causality="parameter" variability="fixed" description="Built-in scenario: 1 = thesis test (3rd gear, lock-up closed; 250/300/350 N.m plateaus 1200-4000 rpm, full load to 5500 rpm, fuel-cut coast-down to 800 rpm; 190.3 s), 2 = fuel-cut coast-down in 3rd, 3 = thesis test in gears 2-6, 4 = WLTC class 3b, 5 = launches, 6 = tip-ins and tip-outs, 7 = coast-downs with downshifts">
      <Integer start="1"/>
    </ScalarVariable>
    <!-- 2 -->
    <ScalarVariable name="torqueRequest" valueReference="1" causality="output" description="Requested crankshaft torque (&lt;= 0: fuel cut)">
      <Real unit="N.m"/>
    </ScalarVariable>
    <!-- 3 -->
    <ScalarVariable name="gearRequest" valueReference="2" causality="output" variability="discrete" description="Requested gear">
      <Integer/>
    </ScalarVariable>
    <!-- 4 -->
    <ScalarVariable name="lockupCommand" valueReference="3" causality="output" variability="discrete" description="Lock-up clutch command (true = closed)">
      <Boolean/>
    </ScalarVariable>
    <!-- 5 -->
    <ScalarVariable name="vehicleSpeed" valueReference="4" causality="input" description="Vehicle speed (from the Driveline)">
      <Real start="0" unit="m/s" displayUnit="km/h"/>
    </ScalarVariable>
    <!-- 6 -->
    <ScalarVariable name="engineSpeed" valueReference="5" causality="input" description="Engine speed (from the Driveline)">
      <Real start="125.66" unit="rad/s" displayUnit="rpm"/>
    </ScalarVariable>
    <!-- 7 -->
    <ScalarVariable name="gear" valueReference="6" causality="input" variability="discrete" description="Engaged gear (from the Driveline)">
      <Integer start="3"/>
    </ScalarVariable>
    <!-- 8 -->
    <ScalarVariable name="pedal" valueReference="7" causality="output" description="Accelerator pedal, 0..1">
      <Real unit="1"/>
    </ScalarVariable>
    <!-- 9 -->
    <ScalarVariable name="brakeTorque" valueReference="8" causality="output" description="Brake torque, total at the wheels (&gt;= 0)">
      <Real unit="N.m"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="2" dependencies=""/>
      <Unknown index="3" dependencies=""/>
      <Unknown index="4" dependencies=""/>
      <Unknown index="8" dependencies=""/>
      <Unknown index="9" dependencies=""/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="2"/>
      <Unknown index="3"/>
      <Unknown index="4"/>
      <Unknown index="8"/>
      <Unknown index="9"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
