<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="van_der_pol_me"
    guid="{3f1d6a52-91c4-4b7e-a2c9-5d0e7b8f4a11}"
    description="Van der Pol oscillator with an input, no events (cosim test FMU)"
    generationTool="cosim tests" variableNamingConvention="flat" numberOfEventIndicators="0">
  <ModelExchange modelIdentifier="van_der_pol_me"/>
  <DefaultExperiment startTime="0" stopTime="20" tolerance="1e-6"/>
  <ModelVariables>
    <ScalarVariable name="x" valueReference="0" causality="output" variability="continuous"
        initial="exact" description="position"><Real start="2"/></ScalarVariable>
    <ScalarVariable name="der(x)" valueReference="1" causality="local" variability="continuous"
        initial="calculated"><Real derivative="1"/></ScalarVariable>
    <ScalarVariable name="v" valueReference="2" causality="output" variability="continuous"
        initial="exact" description="velocity"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="der(v)" valueReference="3" causality="local" variability="continuous"
        initial="calculated"><Real derivative="3"/></ScalarVariable>
    <ScalarVariable name="mu" valueReference="4" causality="parameter" variability="fixed"
        initial="exact" description="damping"><Real start="1"/></ScalarVariable>
    <ScalarVariable name="u" valueReference="5" causality="input" variability="continuous"
        description="forcing"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="fail_time" valueReference="6" causality="parameter" variability="fixed"
        initial="exact" description="fmi2GetDerivatives fails after this time"><Real start="1e300"/></ScalarVariable>
    <ScalarVariable name="time_event" valueReference="7" causality="parameter" variability="fixed"
        initial="exact" description="a time event at this time"><Real start="1e300"/></ScalarVariable>
    <ScalarVariable name="terminate_time" valueReference="8" causality="parameter" variability="fixed"
        initial="exact" description="completedIntegratorStep asks to terminate after this time"><Real start="1e300"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="1" dependencies="1"/>
      <Unknown index="3" dependencies="3"/>
    </Outputs>
    <Derivatives>
      <Unknown index="2" dependencies="3"/>
      <Unknown index="4" dependencies="1 3 6"/>
    </Derivatives>
    <InitialUnknowns>
      <Unknown index="2" dependencies="3"/>
      <Unknown index="4" dependencies="1 3 6"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
