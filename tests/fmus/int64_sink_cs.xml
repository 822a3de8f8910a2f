<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="int64_sink_cs"
    instantiationToken="{4c7d2e90-8f1b-4a35-b6e2-91d0a3c5e8f4}"
    description="Counts the Int64 and UInt64 values received that differ from int64_source_cs's (cosim test FMU, FMI 3)"
    generationTool="cosim tests" variableNamingConvention="flat">
  <CoSimulation modelIdentifier="int64_sink_cs" canHandleVariableCommunicationStepSize="true"
      hasEventMode="false"/>
  <DefaultExperiment startTime="0" stopTime="1" stepSize="0.1"/>
  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous"/>
    <Int64 name="u" valueReference="1" causality="input" variability="discrete" start="0"/>
    <UInt64 name="uu" valueReference="2" causality="input" variability="discrete" start="0"/>
    <Float64 name="checked" valueReference="3" causality="output" variability="discrete"
        description="values compared so far"/>
    <Float64 name="mismatches" valueReference="4" causality="output" variability="discrete"
        description="values that differed from the expected ones"/>
    <Int64 name="y" valueReference="5" causality="output" variability="discrete"
        description="= u"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="3" dependencies=""/>
    <Output valueReference="4" dependencies=""/>
    <Output valueReference="5" dependencies="1"/>
    <InitialUnknown valueReference="3"/>
    <InitialUnknown valueReference="4"/>
    <InitialUnknown valueReference="5"/>
  </ModelStructure>
</fmiModelDescription>
