<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="filter3_cs"
    instantiationToken="{5d1c7e2a-93b4-4f0e-a8c1-3e7f0b9d4a61}"
    description="First-order low-pass k/(T s + 1), exact over each step (cosim test FMU, FMI 3)"
    generationTool="cosim tests" variableNamingConvention="flat">
  <CoSimulation modelIdentifier="filter3_cs" canHandleVariableCommunicationStepSize="true"
      hasEventMode="false" canReturnEarlyAfterIntermediateUpdate="false"/>
  <UnitDefinitions>
    <Unit name="s"><BaseUnit s="1"/></Unit>
    <Unit name="N.m"><BaseUnit kg="1" m="2" s="-2"/></Unit>
  </UnitDefinitions>
  <DefaultExperiment startTime="0" stopTime="1" stepSize="0.001"/>
  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous"
        description="simulation time" unit="s"/>
    <Float64 name="u" valueReference="1" causality="input" variability="continuous"
        start="0" unit="N.m" description="filter input"/>
    <Float64 name="y" valueReference="2" causality="output" variability="continuous"
        initial="exact" start="0" unit="N.m" description="filter state and output"/>
    <Float64 name="yd" valueReference="3" causality="output" variability="continuous"
        initial="calculated" unit="N.m" description="y + d u"/>
    <Float64 name="k" valueReference="4" causality="parameter" variability="fixed"
        start="1" description="DC gain"/>
    <Float64 name="T" valueReference="5" causality="parameter" variability="fixed"
        start="0.01" unit="s" description="time constant"/>
    <Float64 name="d" valueReference="6" causality="parameter" variability="fixed"
        start="0" description="feedthrough gain"/>
    <Float64 name="stop_time" valueReference="7" causality="parameter" variability="fixed"
        start="1e300" unit="s" description="the FMU asks to terminate when it reaches it"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="2" dependencies=""/>
    <Output valueReference="3" dependencies="1" dependenciesKind="fixed"/>
    <InitialUnknown valueReference="3" dependencies="1 2 6"/>
  </ModelStructure>
</fmiModelDescription>
