<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="types2"
    guid="{3e9a4c1d-52b7-4f60-8c1e-7d2a9b0f6e15}"
    description="Real, Integer, Enumeration, Boolean and String variables (cosim test FMU)"
    generationTool="cosim tests" variableNamingConvention="flat" numberOfEventIndicators="0">
  <ModelExchange modelIdentifier="types2"/>
  <CoSimulation modelIdentifier="types2" canHandleVariableCommunicationStepSize="true"/>
  <TypeDefinitions>
    <SimpleType name="Mode">
      <Enumeration>
        <Item name="low" value="1"/><Item name="mid" value="2"/><Item name="high" value="3"/>
      </Enumeration>
    </SimpleType>
  </TypeDefinitions>
  <DefaultExperiment startTime="0" stopTime="1" stepSize="0.01"/>
  <ModelVariables>
    <!-- 1 --><ScalarVariable name="x" valueReference="0" causality="local" variability="continuous" initial="exact"><Real start="1"/></ScalarVariable>
    <!-- 2 --><ScalarVariable name="der(x)" valueReference="1" causality="local" variability="continuous"><Real derivative="1"/></ScalarVariable>
    <!-- 3 --><ScalarVariable name="y" valueReference="2" causality="output" variability="continuous" initial="calculated"><Real/></ScalarVariable>
    <!-- 4 --><ScalarVariable name="u" valueReference="3" causality="input" variability="continuous"><Real start="0"/></ScalarVariable>
    <!-- 5 --><ScalarVariable name="k" valueReference="4" causality="parameter" variability="fixed"><Real start="1"/></ScalarVariable>
    <!-- 6 --><ScalarVariable name="n_in" valueReference="0" causality="input" variability="discrete"><Integer start="0"/></ScalarVariable>
    <!-- 7 --><ScalarVariable name="n_out" valueReference="1" causality="output" variability="discrete" initial="calculated"><Integer/></ScalarVariable>
    <!-- 8 --><ScalarVariable name="mode_in" valueReference="2" causality="input" variability="discrete"><Enumeration declaredType="Mode" start="1"/></ScalarVariable>
    <!-- 9 --><ScalarVariable name="mode_out" valueReference="3" causality="output" variability="discrete" initial="calculated"><Enumeration declaredType="Mode"/></ScalarVariable>
    <!-- 10 --><ScalarVariable name="label_length" valueReference="4" causality="output" variability="discrete" initial="calculated"><Integer/></ScalarVariable>
    <!-- 11 --><ScalarVariable name="b_in" valueReference="0" causality="input" variability="discrete"><Boolean start="false"/></ScalarVariable>
    <!-- 12 --><ScalarVariable name="b_out" valueReference="1" causality="output" variability="discrete" initial="calculated"><Boolean/></ScalarVariable>
    <!-- 13 --><ScalarVariable name="label" valueReference="0" causality="parameter" variability="fixed"><String start="abc"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="3" dependencies=""/>
      <Unknown index="7" dependencies="6"/>
      <Unknown index="9" dependencies="8"/>
      <Unknown index="10" dependencies=""/>
      <Unknown index="12" dependencies="11"/>
    </Outputs>
    <Derivatives>
      <Unknown index="2" dependencies="1 4 6"/>
    </Derivatives>
    <InitialUnknowns>
      <Unknown index="2" dependencies="1 4 5 6"/>
      <Unknown index="3" dependencies="1"/>
      <Unknown index="7" dependencies="6"/>
      <Unknown index="9" dependencies="8"/>
      <Unknown index="10" dependencies="13"/>
      <Unknown index="12" dependencies="11"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
