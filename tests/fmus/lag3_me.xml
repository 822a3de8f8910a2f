<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="lag3_me"
    instantiationToken="{5b0e7d62-93a1-4c1f-b8e2-6a4f0d3c9e17}"
    description="x' = (u - x)/T, y = x + d u, with exact directional derivatives (cosim test FMU)"
    generationTool="cosim tests" variableNamingConvention="structured">
  <ModelExchange modelIdentifier="lag3_me" providesDirectionalDerivatives="true"/>
  <DefaultExperiment startTime="0" stopTime="1"/>
  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous"/>
    <Float64 name="x" valueReference="1" causality="local" variability="continuous" initial="exact" start="0"/>
    <Float64 name="der(x)" valueReference="2" causality="local" variability="continuous" derivative="1"/>
    <Float64 name="u" valueReference="3" causality="input" variability="continuous" start="0"/>
    <Float64 name="y" valueReference="4" causality="output" variability="continuous"/>
    <Float64 name="T" valueReference="5" causality="parameter" variability="fixed" start="0.1"/>
    <Float64 name="d" valueReference="6" causality="parameter" variability="fixed" start="0.5"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="4" dependencies="1 3"/>
    <ContinuousStateDerivative valueReference="2" dependencies="1 3"/>
    <InitialUnknown valueReference="2" dependencies="1 3"/>
    <InitialUnknown valueReference="4" dependencies="1 3"/>
  </ModelStructure>
</fmiModelDescription>
