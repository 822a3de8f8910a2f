<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="stair_state_me"
    guid="{6e2b9a41-3c5d-4f7e-8a19-2b4c6d8e0f14}"
    description="A counter stepping up at time events beside a continuous state (cosim test FMU)"
    generationTool="cosim tests" variableNamingConvention="flat" numberOfEventIndicators="0">
  <ModelExchange modelIdentifier="stair_state_me"/>
  <DefaultExperiment startTime="0" stopTime="10"/>
  <ModelVariables>
    <ScalarVariable name="counter" valueReference="0" causality="output" variability="discrete"
        initial="exact"><Real start="1"/></ScalarVariable>
    <ScalarVariable name="period" valueReference="1" causality="parameter" variability="fixed"
        initial="exact"><Real start="1"/></ScalarVariable>
    <ScalarVariable name="x" valueReference="2" causality="output" variability="continuous"
        initial="exact"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="der(x)" valueReference="3" causality="local" variability="continuous"
        initial="calculated"><Real derivative="3"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="1" dependencies=""/>
      <Unknown index="3" dependencies=""/>
    </Outputs>
    <Derivatives>
      <Unknown index="4" dependencies=""/>
    </Derivatives>
    <InitialUnknowns>
      <Unknown index="4" dependencies=""/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
