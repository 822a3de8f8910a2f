<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="int64_source_cs"
    instantiationToken="{9a3e51c0-2b7d-4f86-a1c4-64e0b5d2f7a1}"
    description="Sends Int64 and UInt64 values beyond 2^53 (cosim test FMU, FMI 3)"
    generationTool="cosim tests" variableNamingConvention="flat">
  <CoSimulation modelIdentifier="int64_source_cs" canHandleVariableCommunicationStepSize="true"
      hasEventMode="false"/>
  <DefaultExperiment startTime="0" stopTime="1" stepSize="0.1"/>
  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous"/>
    <Int64 name="y" valueReference="1" causality="output" variability="discrete"
        description="2^63 - 1, -2^63, 2^53 + 1 in turn"/>
    <UInt64 name="yu" valueReference="2" causality="output" variability="discrete"
        description="2^64 - 1, 2^53 + 1, 2^63 + 1 in turn"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="1" dependencies=""/>
    <Output valueReference="2" dependencies=""/>
    <InitialUnknown valueReference="1"/>
    <InitialUnknown valueReference="2"/>
  </ModelStructure>
</fmiModelDescription>
