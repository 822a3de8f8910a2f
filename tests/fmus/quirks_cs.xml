<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="quirks_cs"
    guid="{5a1f3c2e-8d4b-4f6a-9e21-7b3c0d9e4f55}"
    description="y = k u + x, x' = u; habits of other tools' FMUs (cosim test FMU)"
    generationTool="cosim tests" variableNamingConvention="flat" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="quirks_cs" canHandleVariableCommunicationStepSize="true"/>
  <DefaultExperiment startTime="0" stopTime="1" tolerance="1e-05" stepSize="0.01"/>
  <ModelVariables>
    <ScalarVariable name="u" valueReference="0" causality="input" variability="continuous">
      <Real start="0"/></ScalarVariable>
    <ScalarVariable name="y" valueReference="1" causality="output" variability="continuous"
        initial="calculated"><Real/></ScalarVariable>
    <ScalarVariable name="k" valueReference="2" causality="parameter" variability="fixed"
        initial="exact"><Real start="1"/></ScalarVariable>
    <ScalarVariable name="x" valueReference="3" causality="local" variability="continuous"
        initial="exact"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="der(x)" valueReference="4" causality="local" variability="continuous"
        initial="calculated"><Real derivative="4"/></ScalarVariable>
    <ScalarVariable name="tol_seen" valueReference="5" causality="local" variability="discrete"
        initial="calculated"><Real/></ScalarVariable>
    <ScalarVariable name="no_set_seen" valueReference="6" causality="local"
        variability="discrete" initial="calculated"><Real/></ScalarVariable>
    <ScalarVariable name="stop_time" valueReference="7" causality="parameter" variability="fixed"
        initial="exact"><Real start="1e300"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="2" dependencies="1 4"/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="2" dependencies="1 3"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
