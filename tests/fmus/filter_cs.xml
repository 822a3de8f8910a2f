<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="filter_cs"
    guid="{8c4e810f-3df3-4a00-8276-176fa3c9f001}"
    description="First-order low-pass k/(T s + 1), exact over each step (cosim test FMU)"
    generationTool="cosim tests" variableNamingConvention="flat" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="filter_cs" canHandleVariableCommunicationStepSize="true"/>
  <UnitDefinitions>
    <Unit name="s"><BaseUnit s="1"/></Unit>
    <Unit name="N.m"><BaseUnit kg="1" m="2" s="-2"/></Unit>
  </UnitDefinitions>
  <DefaultExperiment startTime="0" stopTime="1" stepSize="0.001"/>
  <ModelVariables>
    <ScalarVariable name="u" valueReference="0" causality="input" variability="continuous"
        description="filter input"><Real start="0" unit="N.m"/></ScalarVariable>
    <ScalarVariable name="y" valueReference="1" causality="output" variability="continuous"
        initial="exact" description="filter state and output"><Real start="0" unit="N.m"/></ScalarVariable>
    <ScalarVariable name="yd" valueReference="2" causality="output" variability="continuous"
        initial="calculated" description="y + d u"><Real unit="N.m"/></ScalarVariable>
    <ScalarVariable name="k" valueReference="3" causality="parameter" variability="fixed"
        initial="exact" description="DC gain"><Real start="1"/></ScalarVariable>
    <ScalarVariable name="T" valueReference="4" causality="parameter" variability="fixed"
        initial="exact" description="time constant"><Real start="0.01" unit="s"/></ScalarVariable>
    <ScalarVariable name="d" valueReference="5" causality="parameter" variability="fixed"
        initial="exact" description="feedthrough gain"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="fail_time" valueReference="6" causality="parameter" variability="fixed"
        initial="exact" description="doStep past this time returns fmi2Error"><Real start="1e300" unit="s"/></ScalarVariable>
    <ScalarVariable name="discard_time" valueReference="7" causality="parameter" variability="fixed"
        initial="exact" description="doStep past this time returns fmi2Discard"><Real start="1e300" unit="s"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="2" dependencies=""/>
      <Unknown index="3" dependencies="1 2"/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="3" dependencies="1 2 6"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
