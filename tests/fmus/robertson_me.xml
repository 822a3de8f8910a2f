<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="robertson_me"
    guid="{0c7d2e4b-5a6f-4b18-9e3d-1f2a3b4c5d6e}"
    description="Robertson's stiff chemical kinetics, no outputs (cosim test FMU)"
    generationTool="cosim tests" variableNamingConvention="structured"
    numberOfEventIndicators="0">
  <ModelExchange modelIdentifier="robertson_me"/>
  <DefaultExperiment startTime="0" stopTime="1"/>
  <ModelVariables>
    <ScalarVariable name="y1" valueReference="0" causality="local" variability="continuous"
        initial="exact"><Real start="1"/></ScalarVariable>
    <ScalarVariable name="y2" valueReference="1" causality="local" variability="continuous"
        initial="exact"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="y3" valueReference="2" causality="local" variability="continuous"
        initial="exact"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="der(y1)" valueReference="3" causality="local"
        variability="continuous" initial="calculated"><Real derivative="1"/></ScalarVariable>
    <ScalarVariable name="der(y2)" valueReference="4" causality="local"
        variability="continuous" initial="calculated"><Real derivative="2"/></ScalarVariable>
    <ScalarVariable name="der(y3)" valueReference="5" causality="local"
        variability="continuous" initial="calculated"><Real derivative="3"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Derivatives>
      <Unknown index="4" dependencies="1 2 3"/>
      <Unknown index="5" dependencies="1 2 3"/>
      <Unknown index="6" dependencies="1 2 3"/>
    </Derivatives>
    <InitialUnknowns>
      <Unknown index="4" dependencies="1 2 3"/>
      <Unknown index="5" dependencies="1 2 3"/>
      <Unknown index="6" dependencies="1 2 3"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
