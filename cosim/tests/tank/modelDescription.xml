<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="Tank" guid="{tank-0001}" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="tank" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="true" maxOutputDerivativeOrder="0"/>
  <ModelVariables>
    <ScalarVariable name="level" valueReference="7" causality="output" variability="continuous" initial="calculated"><Real/></ScalarVariable>
    <ScalarVariable name="state" valueReference="3" causality="output" variability="continuous" initial="calculated"><Real/></ScalarVariable>
    <ScalarVariable name="inflow" valueReference="11" causality="input" variability="continuous"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="a" valueReference="20" causality="parameter" variability="fixed"><Real start="-0.5"/></ScalarVariable>
    <ScalarVariable name="b" valueReference="21" causality="parameter" variability="fixed"><Real start="0.02"/></ScalarVariable>
    <ScalarVariable name="c" valueReference="22" causality="parameter" variability="fixed"><Real start="1.5"/></ScalarVariable>
    <ScalarVariable name="s0" valueReference="23" causality="parameter" variability="fixed"><Real start="1"/></ScalarVariable>
    <ScalarVariable name="failAt" valueReference="30" causality="parameter" variability="fixed"><Real start="1e300"/></ScalarVariable>
    <ScalarVariable name="steps" valueReference="40" causality="output" variability="discrete" initial="calculated"><Integer/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="1" dependencies=""/>
      <Unknown index="2" dependencies=""/>
      <Unknown index="9" dependencies=""/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="1" dependencies=""/>
      <Unknown index="2" dependencies=""/>
      <Unknown index="9" dependencies=""/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
