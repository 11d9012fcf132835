<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="lti_plant" guid="{e38806bb-b1ea-6512-8d75-d354cd96ab99}" description="LTI plant x&apos; = A x + B (u + d), y = C x with a sinusoidal matched disturbance, integrated exactly for held or ramp inputs" version="0.1.0" generationTool="fmi-export 0.1.0" variableNamingConvention="structured" numberOfEventIndicators="0">
  <ModelExchange modelIdentifier="lti_plant" needsExecutionTool="false" completedIntegratorStepNotNeeded="true" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="true"/>
  <CoSimulation modelIdentifier="lti_plant" needsExecutionTool="false" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="true" maxOutputDerivativeOrder="1" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="false"/>
  <UnitDefinitions>
    <Unit name="1/s">
      <BaseUnit s="-1"/>
    </Unit>
  </UnitDefinitions>
  <LogCategories>
    <Category name="logEvents" description="Controller events and other discrete changes"/>
    <Category name="logStatusWarning" description="Calls that return fmi2Warning or fmi2Discard"/>
    <Category name="logStatusError" description="Calls that return fmi2Error or fmi2Fatal"/>
    <Category name="logAll" description="Everything"/>
  </LogCategories>
  <DefaultExperiment startTime="0" stopTime="30" stepSize="0.001"/>
  <ModelVariables>
    <ScalarVariable name="A[1,1]" valueReference="0" description="system matrix of x&apos; = A x + B (u + d)" causality="parameter" variability="fixed" initial="exact">
      <Real start="0"/>
    </ScalarVariable>
    <ScalarVariable name="A[1,2]" valueReference="1" description="system matrix of x&apos; = A x + B (u + d)" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.5"/>
    </ScalarVariable>
    <ScalarVariable name="A[2,1]" valueReference="2" description="system matrix of x&apos; = A x + B (u + d)" causality="parameter" variability="fixed" initial="exact">
      <Real start="-15"/>
    </ScalarVariable>
    <ScalarVariable name="A[2,2]" valueReference="3" description="system matrix of x&apos; = A x + B (u + d)" causality="parameter" variability="fixed" initial="exact">
      <Real start="-0.5"/>
    </ScalarVariable>
    <ScalarVariable name="B[1]" valueReference="4" description="input vector of x&apos; = A x + B (u + d)" causality="parameter" variability="fixed" initial="exact">
      <Real start="0"/>
    </ScalarVariable>
    <ScalarVariable name="B[2]" valueReference="5" description="input vector of x&apos; = A x + B (u + d)" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.02"/>
    </ScalarVariable>
    <ScalarVariable name="C[1]" valueReference="6" description="output row of y = C x" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.8"/>
    </ScalarVariable>
    <ScalarVariable name="C[2]" valueReference="7" description="output row of y = C x" causality="parameter" variability="fixed" initial="exact">
      <Real start="1.5"/>
    </ScalarVariable>
    <ScalarVariable name="x0[1]" valueReference="8" description="initial state" causality="parameter" variability="fixed" initial="exact">
      <Real start="1"/>
    </ScalarVariable>
    <ScalarVariable name="x0[2]" valueReference="9" description="initial state" causality="parameter" variability="fixed" initial="exact">
      <Real start="0"/>
    </ScalarVariable>
    <ScalarVariable name="dAmplitude" valueReference="10" description="d(t) = dAmplitude sin(dFrequency t + dPhase) + dOffset + dIn" causality="parameter" variability="tunable" initial="exact">
      <Real start="0.5"/>
    </ScalarVariable>
    <ScalarVariable name="dFrequency" valueReference="11" description="d(t) = dAmplitude sin(dFrequency t + dPhase) + dOffset + dIn" causality="parameter" variability="tunable" initial="exact">
      <Real unit="1/s" start="10"/>
    </ScalarVariable>
    <ScalarVariable name="dPhase" valueReference="12" description="d(t) = dAmplitude sin(dFrequency t + dPhase) + dOffset + dIn" causality="parameter" variability="tunable" initial="exact">
      <Real start="0"/>
    </ScalarVariable>
    <ScalarVariable name="dOffset" valueReference="13" description="d(t) = dAmplitude sin(dFrequency t + dPhase) + dOffset + dIn" causality="parameter" variability="tunable" initial="exact">
      <Real start="0"/>
    </ScalarVariable>
    <ScalarVariable name="u" valueReference="14" description="control (held, or a ramp given its derivative)" causality="input" variability="continuous">
      <Real start="0"/>
    </ScalarVariable>
    <ScalarVariable name="dIn" valueReference="15" description="extra external disturbance (held, or a ramp given its derivative)" causality="input" variability="continuous">
      <Real start="0"/>
    </ScalarVariable>
    <ScalarVariable name="x[1]" valueReference="16" description="state" causality="output" variability="continuous" initial="calculated">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="x[2]" valueReference="17" description="state" causality="output" variability="continuous" initial="calculated">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="y" valueReference="18" description="output y = C x" causality="output" variability="continuous" initial="calculated">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="d" valueReference="19" description="disturbance actually applied" causality="output" variability="continuous" initial="calculated">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="der(x[1])" valueReference="20" description="x&apos; = A x + B (u + d)" causality="local" variability="continuous" initial="calculated">
      <Real derivative="17"/>
    </ScalarVariable>
    <ScalarVariable name="der(x[2])" valueReference="21" description="x&apos; = A x + B (u + d)" causality="local" variability="continuous" initial="calculated">
      <Real derivative="18"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="17" dependencies="17 18"/>
      <Unknown index="18" dependencies="17 18"/>
      <Unknown index="19" dependencies="17 18"/>
      <Unknown index="20" dependencies="16 17 18"/>
    </Outputs>
    <Derivatives>
      <Unknown index="21"/>
      <Unknown index="22"/>
    </Derivatives>
    <InitialUnknowns>
      <Unknown index="17"/>
      <Unknown index="18"/>
      <Unknown index="19"/>
      <Unknown index="20"/>
      <Unknown index="21"/>
      <Unknown index="22"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
