<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="ratchet_me"
    guid="{3f1d2c4b-7a8e-4b9c-9d0e-5a6b7c8d9e01}"
    description="An event indicator left at 0 after each event (cosim test FMU)"
    generationTool="cosim tests" variableNamingConvention="flat" numberOfEventIndicators="1">
  <ModelExchange modelIdentifier="ratchet_me"/>
  <DefaultExperiment startTime="0" stopTime="3"/>
  <ModelVariables>
    <ScalarVariable name="x" valueReference="0" causality="output" variability="continuous"
        initial="exact"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="der(x)" valueReference="1" causality="local" variability="continuous"
        initial="calculated"><Real derivative="1"/></ScalarVariable>
    <ScalarVariable name="level" valueReference="2" causality="local" variability="discrete"
        initial="calculated"><Real/></ScalarVariable>
    <ScalarVariable name="events" valueReference="3" causality="output" variability="discrete"
        initial="exact"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="level0" valueReference="4" causality="parameter" variability="fixed"
        initial="exact"><Real start="0.5"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="1" dependencies=""/>
      <Unknown index="4" dependencies=""/>
    </Outputs>
    <Derivatives>
      <Unknown index="2" dependencies=""/>
    </Derivatives>
    <InitialUnknowns>
      <Unknown index="2" dependencies=""/>
      <Unknown index="3" dependencies=""/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
