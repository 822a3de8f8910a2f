<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="bouncing_ball_me"
    guid="{8c4e810f-3df3-4a00-8276-176fa3c9f002}"
    description="Bouncing ball with a state event, a time event and an input (cosim test FMU)"
    generationTool="cosim tests" variableNamingConvention="flat" numberOfEventIndicators="1">
  <ModelExchange modelIdentifier="bouncing_ball_me"/>
  <UnitDefinitions>
    <Unit name="m"><BaseUnit m="1"/></Unit>
    <Unit name="m/s"><BaseUnit m="1" s="-1"/></Unit>
    <Unit name="m/s2"><BaseUnit m="1" s="-2"/></Unit>
    <Unit name="s"><BaseUnit s="1"/></Unit>
  </UnitDefinitions>
  <DefaultExperiment startTime="0" stopTime="3" tolerance="1e-8"/>
  <ModelVariables>
    <ScalarVariable name="h" valueReference="0" causality="output" variability="continuous"
        initial="exact" description="height"><Real start="1" unit="m"/></ScalarVariable>
    <ScalarVariable name="der(h)" valueReference="1" causality="local" variability="continuous"
        initial="calculated"><Real derivative="1" unit="m/s"/></ScalarVariable>
    <ScalarVariable name="v" valueReference="2" causality="output" variability="continuous"
        initial="exact" description="velocity"><Real start="0" unit="m/s"/></ScalarVariable>
    <ScalarVariable name="der(v)" valueReference="3" causality="local" variability="continuous"
        initial="calculated"><Real derivative="3" unit="m/s2"/></ScalarVariable>
    <ScalarVariable name="g" valueReference="4" causality="parameter" variability="fixed"
        initial="exact" description="gravity"><Real start="-9.81" unit="m/s2"/></ScalarVariable>
    <ScalarVariable name="e" valueReference="5" causality="parameter" variability="tunable"
        initial="exact" description="coefficient of restitution"><Real start="0.7" min="0" max="1"/></ScalarVariable>
    <ScalarVariable name="v_min" valueReference="6" causality="parameter" variability="fixed"
        initial="exact" description="below this rebound speed the ball rests"><Real start="0.1" unit="m/s"/></ScalarVariable>
    <ScalarVariable name="t_kick" valueReference="7" causality="parameter" variability="fixed"
        initial="exact" description="time of the kick (time event)"><Real start="1e300" unit="s"/></ScalarVariable>
    <ScalarVariable name="kick" valueReference="8" causality="parameter" variability="fixed"
        initial="exact" description="velocity added at t_kick"><Real start="0" unit="m/s"/></ScalarVariable>
    <ScalarVariable name="a_ext" valueReference="9" causality="input" variability="continuous"
        description="extra acceleration"><Real start="0" unit="m/s2"/></ScalarVariable>
    <ScalarVariable name="fail_time" valueReference="10" causality="parameter" variability="fixed"
        initial="exact" description="fmi2GetDerivatives fails after this time"><Real start="1e300" unit="s"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="1" dependencies="1"/>
      <Unknown index="3" dependencies="3"/>
    </Outputs>
    <Derivatives>
      <Unknown index="2" dependencies="3"/>
      <Unknown index="4" dependencies="10"/>
    </Derivatives>
    <InitialUnknowns>
      <Unknown index="2" dependencies="3"/>
      <Unknown index="4" dependencies="5 10"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
