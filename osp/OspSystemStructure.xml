<?xml version="1.0" encoding="UTF-8"?>
<!--
  The closed loop of the paper's Section V-A example for libcosim (Open Simulation Platform):
  etsmc controlling lti_plant (n = 2), libcosim's fixed-step algorithm, h = 1 ms. Build the
  FMUs first (scripts/build-fmus 2 writes them to dist/), then load this directory, e.g.
  CosimExecution.from_osp_config_file("osp") with libcosimpy, and simulate to 30 s.

  The trigger rule is the Integer parameter "trigger" (docs/semantics.md section 3):
    1 = periodic, 2 = outputSampling, 3 = estimateSampling, 4 = intermittent.
  Every other parameter keeps the FMUs' defaults, which are the Section V-A example.
  libcosim hands no input derivatives to the plant: u is held over each step (the README's
  "hold" coupling), so the event counts equal those of the hold-u master.
-->
<OspSystemStructure xmlns="http://opensimulationplatform.com/MSMI/OSPSystemStructure" version="0.1">
  <StartTime>0.0</StartTime>
  <BaseStepSize>0.001</BaseStepSize>
  <Algorithm>fixedStep</Algorithm>
  <Simulators>
    <Simulator name="controller" source="../dist/etsmc.fmu" stepSize="0.001">
      <InitialValues>
        <InitialValue variable="trigger">
          <Integer value="3"/>
        </InitialValue>
      </InitialValues>
    </Simulator>
    <Simulator name="plant" source="../dist/lti_plant.fmu" stepSize="0.001"/>
  </Simulators>
  <Connections>
    <VariableConnection>
      <Variable simulator="plant" name="x[1]"/>
      <Variable simulator="controller" name="x[1]"/>
    </VariableConnection>
    <VariableConnection>
      <Variable simulator="plant" name="x[2]"/>
      <Variable simulator="controller" name="x[2]"/>
    </VariableConnection>
    <VariableConnection>
      <Variable simulator="plant" name="y"/>
      <Variable simulator="controller" name="y"/>
    </VariableConnection>
    <VariableConnection>
      <Variable simulator="controller" name="u"/>
      <Variable simulator="plant" name="u"/>
    </VariableConnection>
  </Connections>
</OspSystemStructure>
