<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="lag_me"
    guid="{8b2e4c1a-7d3f-4e9b-b6a0-2c5d9e1f7a34}"
    description="First-order lag with direct feedthrough, no events (cosim test FMU)"
    generationTool="cosim tests" variableNamingConvention="flat" numberOfEventIndicators="0">
  <ModelExchange modelIdentifier="lag_me"/>
  <DefaultExperiment startTime="0" stopTime="1"/>
  <ModelVariables>
    <ScalarVariable name="x" valueReference="0" causality="local" variability="continuous"
        initial="exact"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="der(x)" valueReference="1" causality="local" variability="continuous"
        initial="calculated"><Real derivative="1"/></ScalarVariable>
    <ScalarVariable name="u" valueReference="2" causality="input" variability="continuous"
        description="input"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="y" valueReference="3" causality="output" variability="continuous"
        initial="calculated" description="x + d u"><Real/></ScalarVariable>
    <ScalarVariable name="T" valueReference="4" causality="parameter" variability="fixed"
        initial="exact"><Real start="0.1"/></ScalarVariable>
    <ScalarVariable name="d" valueReference="5" causality="parameter" variability="fixed"
        initial="exact"><Real start="0.5"/></ScalarVariable>
    <ScalarVariable name="enter_time" valueReference="6" causality="parameter" variability="fixed"
        initial="exact" description="completedIntegratorStep asks for event mode after it"><Real start="1e300"/></ScalarVariable>
    <ScalarVariable name="terminate_time" valueReference="7" causality="parameter"
        variability="fixed" initial="exact" description="completedIntegratorStep asks to terminate after it"><Real start="1e300"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="4" dependencies="1 3"/>
    </Outputs>
    <Derivatives>
      <Unknown index="2" dependencies="1 3"/>
    </Derivatives>
    <InitialUnknowns>
      <Unknown index="2" dependencies="1 3"/>
      <Unknown index="4" dependencies="1 3"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
