<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="events3"
    instantiationToken="{c41f0a8e-2b6d-4e7a-9f35-81d0c2e4b7a9}"
    description="State events with early return, a time-based input clock, an output clock (cosim test FMU)"
    generationTool="cosim tests" variableNamingConvention="structured">
  <ModelExchange modelIdentifier="events3"/>
  <CoSimulation modelIdentifier="events3" canHandleVariableCommunicationStepSize="true"
      hasEventMode="true" canReturnEarlyAfterIntermediateUpdate="false"/>
  <DefaultExperiment startTime="0" stopTime="1" stepSize="0.1"/>
  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous"/>
    <Float64 name="x" valueReference="1" causality="output" variability="continuous" initial="exact" start="0" description="sawtooth"/>
    <Float64 name="der(x)" valueReference="2" causality="local" variability="continuous" derivative="1"/>
    <Float64 name="level" valueReference="3" causality="parameter" variability="fixed" start="0.25"/>
    <Float64 name="period" valueReference="4" causality="parameter" variability="fixed" start="0.15" description="the interval of tick"/>
    <Int32 name="crossings" valueReference="5" causality="output" variability="discrete" initial="exact" start="0"/>
    <Float64 name="sampled" valueReference="6" causality="output" variability="discrete" initial="exact" start="0" clocks="8" description="x at the last tick"/>
    <Int32 name="ticks" valueReference="7" causality="output" variability="discrete" initial="exact" start="0" clocks="8"/>
    <Clock name="tick" valueReference="8" causality="input" variability="discrete" intervalVariability="fixed"/>
    <Clock name="sampled_clock" valueReference="9" causality="output" variability="discrete" intervalVariability="triggered"/>
    <Float64 name="z" valueReference="10" causality="local" variability="continuous" description="x - level"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="1" dependencies=""/>
    <Output valueReference="5" dependencies=""/>
    <Output valueReference="6" dependencies=""/>
    <Output valueReference="7" dependencies=""/>
    <Output valueReference="9" dependencies=""/>
    <ContinuousStateDerivative valueReference="2" dependencies=""/>
    <InitialUnknown valueReference="2" dependencies=""/>
    <InitialUnknown valueReference="9" dependencies=""/>
    <EventIndicator valueReference="10" dependencies="1"/>
  </ModelStructure>
</fmiModelDescription>
