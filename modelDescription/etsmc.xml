<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="etsmc" guid="{27fe9df1-f6d2-8607-24b1-eeaa7fb42624}" description="Event-triggered sliding mode controller (Kong &amp; Wang) with an output estimator and four triggering rules" version="0.1.0" generationTool="fmi-export 0.1.0" variableNamingConvention="structured" numberOfEventIndicators="3">
  <ModelExchange modelIdentifier="etsmc" needsExecutionTool="false" completedIntegratorStepNotNeeded="true" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="true"/>
  <CoSimulation modelIdentifier="etsmc" needsExecutionTool="false" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="true" maxOutputDerivativeOrder="1" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="false"/>
  <UnitDefinitions>
    <Unit name="s">
      <BaseUnit s="1"/>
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
    <ScalarVariable name="lambda" valueReference="8" description="sliding variable s = y&apos; + lambda y, eq. (9)" causality="parameter" variability="fixed" initial="exact">
      <Real start="20"/>
    </ScalarVariable>
    <ScalarVariable name="K" valueReference="9" description="switching gain of the law (13)" causality="parameter" variability="tunable" initial="exact">
      <Real start="50"/>
    </ScalarVariable>
    <ScalarVariable name="beta" valueReference="10" description="estimator gain of (7)" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.1"/>
    </ScalarVariable>
    <ScalarVariable name="rho" valueReference="11" description="estimator gain of nu (7)" causality="parameter" variability="fixed" initial="exact">
      <Real start="50"/>
    </ScalarVariable>
    <ScalarVariable name="epsilon" valueReference="12" description="boundary layer of nu (7), &gt; 0" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.5"/>
    </ScalarVariable>
    <ScalarVariable name="gamma" valueReference="13" description="triggering threshold of (14)" causality="parameter" variability="tunable" initial="exact">
      <Real start="1"/>
    </ScalarVariable>
    <ScalarVariable name="theta" valueReference="14" description="intermittent rule (19)" causality="parameter" variability="tunable" initial="exact">
      <Real start="0.5"/>
    </ScalarVariable>
    <ScalarVariable name="trigger" valueReference="15" description="triggering rule, semantics section 3: 1 = periodic (every samplePeriod, 0: every communication point); 2 = outputSampling (g |y - y_k| - gamma &gt;= 0); 3 = estimateSampling (g |y - yhat_k| - gamma &gt;= 0, eqs. (12), (14)); 4 = intermittent (self-triggered schedule of eqs. (17)-(19))" causality="parameter" variability="tunable" initial="exact">
      <Integer min="1" max="4" start="3"/>
    </ScalarVariable>
    <ScalarVariable name="samplePeriod" valueReference="16" description="periodic mode: period (0: every communication point)" causality="parameter" variability="tunable" initial="exact">
      <Real unit="s" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="tauMin" valueReference="17" description="minimum inter-event time, every mode" causality="parameter" variability="tunable" initial="exact">
      <Real unit="s" start="0.001"/>
    </ScalarVariable>
    <ScalarVariable name="uStart" valueReference="18" description="u(t0) unless startOnSurface" causality="parameter" variability="fixed" initial="exact">
      <Real start="0"/>
    </ScalarVariable>
    <ScalarVariable name="startOnSurface" valueReference="19" description="start with u(t0) = -sx x(t0) / CB, so that shat(t0) = 0" causality="parameter" variability="fixed" initial="exact">
      <Boolean start="false"/>
    </ScalarVariable>
    <ScalarVariable name="estimatorTolerance" valueReference="20" description="local error bound of the estimator&apos;s integration, in units of y" causality="parameter" variability="tunable" initial="exact">
      <Real start="1e-10"/>
    </ScalarVariable>
    <ScalarVariable name="x[1]" valueReference="21" description="measured plant state" causality="input" variability="continuous">
      <Real start="0"/>
    </ScalarVariable>
    <ScalarVariable name="x[2]" valueReference="22" description="measured plant state" causality="input" variability="continuous">
      <Real start="0"/>
    </ScalarVariable>
    <ScalarVariable name="y" valueReference="23" description="measured plant output" causality="input" variability="continuous">
      <Real start="0"/>
    </ScalarVariable>
    <ScalarVariable name="u" valueReference="24" description="control to the plant (integral of omega / CB, (13))" causality="output" variability="continuous" initial="calculated">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="omega" valueReference="25" description="held rate of the law (13) [I-3]" causality="output" variability="discrete" initial="calculated">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="shat" valueReference="26" description="estimated sliding variable (9)" causality="output" variability="continuous" initial="calculated">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="dhat" valueReference="27" description="disturbance estimate (8) [I-2]" causality="output" variability="continuous" initial="calculated">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="yhat" valueReference="28" description="output estimate (7)" causality="output" variability="continuous" initial="calculated">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="e" valueReference="29" description="estimation error y - yhat (6)" causality="output" variability="continuous" initial="calculated">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="triggered" valueReference="30" description="did the last communication point trigger" causality="output" variability="discrete" initial="calculated">
      <Boolean/>
    </ScalarVariable>
    <ScalarVariable name="eventCount" valueReference="31" description="events so far (t0 counts)" causality="output" variability="discrete" initial="calculated">
      <Integer/>
    </ScalarVariable>
    <ScalarVariable name="interEventTime" valueReference="32" description="last inter-event time T_k" causality="output" variability="discrete" initial="calculated">
      <Real unit="s"/>
    </ScalarVariable>
    <ScalarVariable name="nextEventTime" valueReference="33" description="scheduled t_{k+1} (intermittent) or earliest allowed next event" causality="output" variability="discrete" initial="calculated">
      <Real unit="s"/>
    </ScalarVariable>
    <ScalarVariable name="zenoBound" valueReference="34" description="Tzeno_k of Theorem 3 (16)" causality="output" variability="discrete" initial="calculated">
      <Real unit="s"/>
    </ScalarVariable>
    <ScalarVariable name="CB" valueReference="35" description="C B (relative degree one: non-zero)" causality="calculatedParameter" variability="fixed" initial="calculated">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="g" valueReference="36" description="trigger gain ||A||^2 + |lambda| ||A|| of (14)" causality="calculatedParameter" variability="fixed" initial="calculated">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="sBand" valueReference="37" description="Theorem 2 band gamma / ||A||" causality="calculatedParameter" variability="fixed" initial="calculated">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="der(yhat)" valueReference="38" description="yhat&apos; = CA x + CB (u + nu) + beta e, eq. (7)" causality="local" variability="continuous" initial="calculated">
      <Real derivative="29"/>
    </ScalarVariable>
    <ScalarVariable name="der(u)" valueReference="39" description="u&apos; = omega / CB, eq. (13); 0 while saturated" causality="local" variability="continuous" initial="calculated">
      <Real derivative="25"/>
    </ScalarVariable>
    <ScalarVariable name="uMin" valueReference="40" description="lower actuator limit of u (-inf: none), &lt; uMax; conditional integration" causality="parameter" variability="tunable" initial="exact">
      <Real start="-INF"/>
    </ScalarVariable>
    <ScalarVariable name="uMax" valueReference="41" description="upper actuator limit of u (+inf: none), &gt; uMin; conditional integration" causality="parameter" variability="tunable" initial="exact">
      <Real start="INF"/>
    </ScalarVariable>
    <ScalarVariable name="saturated" valueReference="42" description="u sits at uMin or uMax and the law drives it outward: u&apos; = 0" causality="output" variability="discrete" initial="calculated">
      <Boolean/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="25" dependencies="25 29"/>
      <Unknown index="26" dependencies=""/>
      <Unknown index="27" dependencies="22 23 24 25 29"/>
      <Unknown index="28" dependencies="24 25 29"/>
      <Unknown index="29" dependencies="25 29"/>
      <Unknown index="30" dependencies="24 25 29"/>
      <Unknown index="31" dependencies=""/>
      <Unknown index="32" dependencies=""/>
      <Unknown index="33" dependencies=""/>
      <Unknown index="34" dependencies=""/>
      <Unknown index="35" dependencies=""/>
      <Unknown index="43" dependencies=""/>
    </Outputs>
    <Derivatives>
      <Unknown index="39"/>
      <Unknown index="40"/>
    </Derivatives>
    <InitialUnknowns>
      <Unknown index="25"/>
      <Unknown index="26"/>
      <Unknown index="27"/>
      <Unknown index="28"/>
      <Unknown index="29"/>
      <Unknown index="30"/>
      <Unknown index="31"/>
      <Unknown index="32"/>
      <Unknown index="33"/>
      <Unknown index="34"/>
      <Unknown index="35"/>
      <Unknown index="36"/>
      <Unknown index="37"/>
      <Unknown index="38"/>
      <Unknown index="39"/>
      <Unknown index="40"/>
      <Unknown index="43"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
