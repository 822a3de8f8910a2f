<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="stair_me"
    guid="{6e2b9a41-3c5d-4f7e-8a19-2b4c6d8e0f13}"
    description="A counter stepping up at time events, no continuous state (cosim test FMU)"
    generationTool="cosim tests" variableNamingConvention="flat" numberOfEventIndicators="0">
  <ModelExchange modelIdentifier="stair_me"/>
  <DefaultExperiment startTime="0" stopTime="10"/>
  <ModelVariables>
    <ScalarVariable name="counter" valueReference="0" causality="output" variability="discrete"
        initial="exact"><Real start="1"/></ScalarVariable>
    <ScalarVariable name="period" valueReference="1" causality="parameter" variability="fixed"
        initial="exact"><Real start="1"/></ScalarVariable>
    <ScalarVariable name="stop_count" valueReference="2" causality="parameter" variability="fixed"
        initial="exact"><Real start="1e300"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="1" dependencies=""/>
    </Outputs>
  </ModelStructure>
</fmiModelDescription>
